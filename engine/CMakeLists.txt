vpod_add_module(engine)
target_link_libraries(vpod_engine PUBLIC vpod::kernels PRIVATE TBB::tbb)
