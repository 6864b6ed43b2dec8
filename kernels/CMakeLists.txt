file(GLOB vpod_kernels_sources CONFIGURE_DEPENDS src/*.cpp)
add_library(vpod_kernels ${vpod_kernels_sources})
add_library(vpod::kernels ALIAS vpod_kernels)
set_target_properties(vpod_kernels PROPERTIES EXPORT_NAME kernels OUTPUT_NAME vpod_kernels)
vpod_target_defaults(vpod_kernels)
target_include_directories(vpod_kernels PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vpod_kernels PUBLIC vpod::io Eigen3::Eigen PRIVATE TBB::tbb embree nanoflann::nanoflann)

install(TARGETS vpod_kernels EXPORT vpodTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
