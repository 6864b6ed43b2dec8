# The stateless data-parallel kernels (voxel grid, clustering, normals, VFH, search, ICP,
# occlusion, scoring) arrive with the kernels issue; until then the target only forwards
# its dependencies, so that consumers can already link vpod::kernels.
add_library(vpod_kernels INTERFACE)
add_library(vpod::kernels ALIAS vpod_kernels)
set_target_properties(vpod_kernels PROPERTIES EXPORT_NAME kernels)
target_link_libraries(vpod_kernels INTERFACE vpod::io TBB::tbb embree nanoflann::nanoflann)
install(TARGETS vpod_kernels EXPORT vpodTargets)
