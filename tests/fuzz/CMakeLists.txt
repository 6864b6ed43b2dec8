# libFuzzer targets for every parser: clouds, scene files, the .vpod database and the evaluation's
# results lines. Configure a separate build with clang, e.g.
#   CXX=clang++-14 cmake -B build-fuzz -DVPOD_BUILD_FUZZERS=ON -DVPOD_SANITIZE=ON
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "VPOD_BUILD_FUZZERS needs clang (libFuzzer)")
endif()
set(fuzz_pcd_library vpod::io)
set(fuzz_ply_library vpod::io)
set(fuzz_scene_library vpod::scanner)
set(fuzz_database_library vpod::engine)
set(fuzz_results_library vpod_cli_support)
foreach(format pcd ply scene database results)
  add_executable(fuzz_${format} fuzz_${format}.cpp)
  vpod_target_defaults(fuzz_${format})
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${format} PRIVATE ${fuzz_${format}_library})
endforeach()
