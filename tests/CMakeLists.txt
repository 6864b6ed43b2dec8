find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB vpod_test_sources CONFIGURE_DEPENDS io/*.cpp kernels/*.cpp engine/*.cpp scanner/*.cpp tools/*.cpp)
add_executable(vpod_tests ${vpod_test_sources})
vpod_target_defaults(vpod_tests)
# The headers nearly every test includes, parsed once (tools/CMakeLists.txt says why).
target_precompile_headers(vpod_tests PRIVATE <gtest/gtest.h> <nlohmann/json.hpp> <Eigen/Core> <Eigen/Geometry>)
target_link_libraries(vpod_tests PRIVATE vpod::engine vpod::scanner vpod_cli_support liblzf::liblzf nlohmann_json::nlohmann_json
  GTest::gtest_main)
# Internal pieces with a test of their own (the LZF decoder against liblzf).
target_include_directories(vpod_tests PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
target_compile_definitions(vpod_tests PRIVATE
  VPOD_DATA_DIR="${VPOD_DATA_DIR}"
  VPOD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  VPOD_EXE="$<TARGET_FILE:vpod>")
add_dependencies(vpod_tests vpod)
gtest_discover_tests(vpod_tests DISCOVERY_TIMEOUT 60)

if(PCL_FOUND)
  # PCL's binaries are built for baseline x86-64: no -march=native here (Eigen layouts must match).
  file(GLOB vpod_oracle_sources CONFIGURE_DEPENDS oracle/*.cpp)
  add_executable(vpod_pcl_oracle_tests ${vpod_oracle_sources})
  target_compile_features(vpod_pcl_oracle_tests PRIVATE cxx_std_20)
  target_link_libraries(vpod_pcl_oracle_tests PRIVATE vpod::kernels ${PCL_LIBRARIES} GTest::gtest_main)
  target_include_directories(vpod_pcl_oracle_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(vpod_pcl_oracle_tests PRIVATE ${PCL_DEFINITIONS} VPOD_DATA_DIR="${VPOD_DATA_DIR}")
  gtest_discover_tests(vpod_pcl_oracle_tests DISCOVERY_TIMEOUT 60)
endif()

# Sanitized libraries need the sanitizer runtime at link time, which the package does not export.
if(NOT VPOD_SANITIZE)
  # An outside project builds against the installed tree with find_package(vpod).
  add_test(NAME install_and_consume
    COMMAND ${CMAKE_COMMAND}
      -DVPOD_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
      -DVPOD_DATA_DIR=${VPOD_DATA_DIR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
endif()

# tools/bench-compare (Python 3, standard library only) on hand-written benchmark JSON files.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME bench_compare
    COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/tools/bench_compare_test.py
            ${PROJECT_SOURCE_DIR}/tools/bench-compare)
endif()

# PCL's real Kinect frames through vpod detect and segment with --frame camera --floor auto.
if(Python3_Interpreter_FOUND)
  add_test(NAME tools_real_scans
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/real_scans_test.sh $<TARGET_FILE:vpod> ${VPOD_DATA_DIR})
  # The demo's default database (build/demo), built here when the demo has not run yet.
  add_test(NAME tools_real_scans_default_db
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/real_scans_default_db_test.sh $<TARGET_FILE:vpod>
            ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/demo)
  set_tests_properties(tools_real_scans_default_db PROPERTIES TIMEOUT 1200)
endif()

add_test(NAME tools_default_db
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/default_db_test.sh $<TARGET_FILE:vpod> ${PROJECT_SOURCE_DIR})
