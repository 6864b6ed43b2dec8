vpod_add_module(kernels)
target_link_libraries(vpod_kernels PUBLIC vpod::io Eigen3::Eigen PRIVATE TBB::tbb embree nanoflann::nanoflann)
