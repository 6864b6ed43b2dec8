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
)
vpod_target_defaults(vpod)
target_link_libraries(vpod PRIVATE vpod::engine vpod::scanner CLI11::CLI11 nlohmann_json::nlohmann_json)
# `vpod db build --default` reads the reference objects from the source tree unless --reference.
target_compile_definitions(vpod PRIVATE VPOD_REFERENCE_DIR="${VPOD_DATA_DIR}/reference")
install(TARGETS vpod)
