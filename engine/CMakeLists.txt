# The model database, detector and evaluation arrive with the detector issue; until then the
# target only forwards its dependencies, so that consumers can already link vpod::engine.
add_library(vpod_engine INTERFACE)
add_library(vpod::engine ALIAS vpod_engine)
set_target_properties(vpod_engine PROPERTIES EXPORT_NAME engine)
target_link_libraries(vpod_engine INTERFACE vpod::kernels nlohmann_json::nlohmann_json)
install(TARGETS vpod_engine EXPORT vpodTargets)
