find_package(benchmark REQUIRED)

file(GLOB vpod_bench_sources CONFIGURE_DEPENDS *.cpp)
add_executable(vpod_bench ${vpod_bench_sources})
vpod_target_defaults(vpod_bench)
target_link_libraries(vpod_bench PRIVATE vpod::engine vpod::scanner TBB::tbb benchmark::benchmark_main)
target_compile_definitions(vpod_bench PRIVATE VPOD_DATA_DIR="${VPOD_DATA_DIR}")

if(PCL_FOUND)
  # The PCL peers live in their own executable: PCL's binaries are baseline x86-64, so these
  # files must not get -march=native, and the vpod side runs in the same binary for fair ratios.
  file(GLOB vpod_pcl_bench_sources CONFIGURE_DEPENDS pcl/*.cpp)
  add_executable(vpod_pcl_bench ${vpod_pcl_bench_sources})
  target_compile_features(vpod_pcl_bench PRIVATE cxx_std_20)
  target_link_libraries(vpod_pcl_bench PRIVATE vpod::kernels TBB::tbb ${PCL_LIBRARIES} benchmark::benchmark_main)
  target_include_directories(vpod_pcl_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(vpod_pcl_bench PRIVATE ${PCL_DEFINITIONS} VPOD_DATA_DIR="${VPOD_DATA_DIR}")
endif()
