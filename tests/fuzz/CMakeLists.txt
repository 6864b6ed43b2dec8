# libFuzzer targets for the cloud parsers. Configure a separate build with clang, e.g.
#   CXX=clang++-14 cmake -B build-fuzz -DVPOD_BUILD_FUZZERS=ON -DVPOD_SANITIZE=ON
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "VPOD_BUILD_FUZZERS needs clang (libFuzzer)")
endif()
foreach(format pcd ply)
  add_executable(fuzz_${format} fuzz_${format}.cpp)
  vpod_target_defaults(fuzz_${format})
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${format} PRIVATE vpod::io)
endforeach()
