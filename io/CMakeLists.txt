file(GLOB vpod_io_sources CONFIGURE_DEPENDS src/*.cpp)
add_library(vpod_io ${vpod_io_sources})
add_library(vpod::io ALIAS vpod_io)
set_target_properties(vpod_io PROPERTIES EXPORT_NAME io OUTPUT_NAME vpod_io)
vpod_target_defaults(vpod_io)
target_include_directories(vpod_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vpod_io PUBLIC Eigen3::Eigen PRIVATE liblzf::liblzf tinyobjloader::tinyobjloader)

install(TARGETS vpod_io EXPORT vpodTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
