vpod_add_module(io)
target_link_libraries(vpod_io PUBLIC Eigen3::Eigen PRIVATE liblzf::liblzf tinyobjloader::tinyobjloader)
