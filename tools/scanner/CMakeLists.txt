vpod_add_module(scanner)
target_link_libraries(vpod_scanner PUBLIC vpod::io Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE TBB::tbb embree)
