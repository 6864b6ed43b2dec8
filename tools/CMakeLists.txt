add_subdirectory(scanner)

add_executable(vpod
  vpod/main.cpp
  vpod/info_command.cpp
  vpod/convert_command.cpp
  vpod/segment_command.cpp
  vpod/vfh_command.cpp
  vpod/scan_command.cpp
  vpod/synth_command.cpp
  vpod/acquire_command.cpp
  vpod/db_command.cpp
  vpod/detect_command.cpp
  vpod/eval_command.cpp
  vpod/output_paths.cpp
)
vpod_target_defaults(vpod)
target_link_libraries(vpod PRIVATE vpod::engine vpod::scanner CLI11::CLI11 nlohmann_json::nlohmann_json)
# `vpod db build --default` reads the furniture library and its variants (or, with --reference,
# the paper's two reference objects) from the source tree unless --objects names other folders.
target_compile_definitions(vpod PRIVATE VPOD_REFERENCE_DIR="${VPOD_DATA_DIR}/reference"
                                         VPOD_LIBRARY_DIR="${VPOD_DATA_DIR}/library"
                                         VPOD_LIBRARY_VARIANTS_DIR="${VPOD_DATA_DIR}/library-variants")
# CLI11 and nlohmann/json are header-only and every command includes them: parsing them once per
# target instead of once per file takes minutes off a clean build (CI builds twice).
target_precompile_headers(vpod PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <Eigen/Core>)
install(TARGETS vpod)

# The vpod program's pieces that have tests (and a fuzzer) of their own: batch runs over many
# files, the detector and sensor options the commands share, detections as JSON, the evaluation's results
# lines and the ROC figure. Cairo draws the figure (SVG and PNG from one drawing).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
add_library(vpod_cli_support STATIC vpod/batch.cpp vpod/detection_json.cpp vpod/detector_options.cpp vpod/eval_record.cpp
  vpod/input_options.cpp vpod/roc_plot.cpp vpod/sensor_options.cpp)
vpod_target_defaults(vpod_cli_support)
target_precompile_headers(vpod_cli_support PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <Eigen/Core>)
target_include_directories(vpod_cli_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vpod_cli_support PUBLIC vpod::engine vpod::scanner nlohmann_json::nlohmann_json CLI11::CLI11
  PRIVATE TBB::tbb PkgConfig::CAIRO)
target_link_libraries(vpod PRIVATE vpod_cli_support)
