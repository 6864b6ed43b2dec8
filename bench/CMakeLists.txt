find_package(benchmark REQUIRED)

file(GLOB vpod_bench_sources CONFIGURE_DEPENDS *.cpp)
add_executable(vpod_bench ${vpod_bench_sources})
vpod_target_defaults(vpod_bench)
target_link_libraries(vpod_bench PRIVATE vpod::engine vpod::scanner vpod_cli_support TBB::tbb benchmark::benchmark_main)
target_compile_definitions(vpod_bench PRIVATE VPOD_DATA_DIR="${VPOD_DATA_DIR}")

# The scaling study (BENCHMARKS.md, tools/scaling-study.sh) runs for many minutes and CI never
# runs it, so it is built only on request: ninja vpod_scaling_study.
add_executable(vpod_scaling_study EXCLUDE_FROM_ALL scaling/scaling_study.cpp)
vpod_target_defaults(vpod_scaling_study)
target_link_libraries(vpod_scaling_study PRIVATE vpod::engine vpod::scanner TBB::tbb)
target_compile_definitions(vpod_scaling_study PRIVATE VPOD_DATA_DIR="${VPOD_DATA_DIR}")

if(PCL_FOUND)
  # The PCL peers live in their own executable: PCL's binaries are baseline x86-64, so these
  # files must not get -march=native, and the vpod side runs in the same binary for fair ratios.
  file(GLOB vpod_pcl_bench_sources CONFIGURE_DEPENDS pcl/*.cpp)
  add_executable(vpod_pcl_bench ${vpod_pcl_bench_sources})
  target_compile_features(vpod_pcl_bench PRIVATE cxx_std_20)
  # The warnings of vpod_target_defaults, but not its CPU flags. GCC 12 reports a false
  # -Warray-bounds inside PCL's own ICP template (TransformationEstimationSVD, inlined here).
  target_compile_options(vpod_pcl_bench PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
                                                -Wno-array-bounds)
  # vpod::engine and vpod::scanner for the pipeline peer's input (the default database and the
  # office scan); neither links PCL.
  target_link_libraries(vpod_pcl_bench PRIVATE vpod::engine vpod::scanner TBB::tbb ${PCL_LIBRARIES} benchmark::benchmark_main)
  target_include_directories(vpod_pcl_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(vpod_pcl_bench PRIVATE ${PCL_DEFINITIONS} VPOD_DATA_DIR="${VPOD_DATA_DIR}")
endif()
