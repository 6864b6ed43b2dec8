cmake_minimum_required(VERSION 3.25)
project(vpod VERSION 0.1.0 DESCRIPTION "Verified Partial Object Detector" LANGUAGES CXX)

option(VPOD_NATIVE "Compile the library for this machine's CPU (-march=native)" OFF)
option(VPOD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VPOD_BUILD_TESTS "Build the GoogleTest suites" ON)
option(VPOD_BUILD_BENCH "Build the Google Benchmark suites" ON)
option(VPOD_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(VPOD_WITH_PCL "Build PCL oracle tests and peer benchmarks when PCL is found" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(liblzf REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

if(VPOD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VPOD_BUILD_FUZZERS)
  # Coverage instrumentation for everything the fuzz targets link.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Every vpod target calls this: one place for the language level, warnings and CPU flags.
function(vpod_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
  # No fused multiply-adds: the kernels reproduce PCL's float arithmetic operation for operation,
  # and GCC would otherwise contract a * b + c under -march=native.
  target_compile_options(${target} PRIVATE -ffp-contract=off)
  if(VPOD_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
endfunction()

# One library per module folder: src/*.cpp built as vpod::<module>, include/ as its public
# headers, both installed and exported.
function(vpod_add_module module)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(vpod_${module} ${sources})
  add_library(vpod::${module} ALIAS vpod_${module})
  set_target_properties(vpod_${module} PROPERTIES EXPORT_NAME ${module})
  vpod_target_defaults(vpod_${module})
  target_include_directories(vpod_${module} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS vpod_${module} EXPORT vpodTargets)
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

set(VPOD_DATA_DIR "${PROJECT_SOURCE_DIR}/data")

add_subdirectory(io)
add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(tools)

if(VPOD_WITH_PCL AND (VPOD_BUILD_TESTS OR VPOD_BUILD_BENCH))
  # Debian's PCLConfig loads VTK, whose VTK::mpi target needs MPI::MPI_C (hence the C language).
  enable_language(C)
  find_package(MPI QUIET COMPONENTS C)
  find_package(PCL 1.13 QUIET COMPONENTS common io kdtree search filters features segmentation sample_consensus registration)
  if(PCL_FOUND)
    message(STATUS "PCL ${PCL_VERSION} found: building oracle tests and peer benchmarks")
  else()
    message(STATUS "PCL not found: oracle tests and peer benchmarks are skipped")
  endif()
endif()

if(VPOD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VPOD_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(VPOD_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Package config so that an outside project can find_package(vpod) and link vpod::engine.
include(CMakePackageConfigHelpers)
install(EXPORT vpodTargets NAMESPACE vpod:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vpod)
configure_package_config_file(tools/cmake/vpodConfig.cmake.in
  ${PROJECT_BINARY_DIR}/vpodConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vpod)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/vpodConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/vpodConfig.cmake ${PROJECT_BINARY_DIR}/vpodConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vpod)
