#pragma once
// Voxel-grid downsampling (paper IV-B: 1 cm), computed as pcl::VoxelGrid<PointXYZ> does: one
// centroid per occupied cubic voxel, voxel of a point = floor(p * inverse_leaf) with PCL's float
// inverse leaf, voxels emitted in ascending linear index relative to the grid's min corner (x
// fastest, then y, then z). Unlike PCL, the linear index is 64-bit, so clouds spanning
// kilometres at 1 cm are fine; PCL silently returns its input once the grid passes 2^31 voxels.

#include "vpod/kernels/types.hpp"

#include <cstdint>
#include <limits>
#include <vector>

namespace vpod {

struct VoxelGridParams {
    /// Edge of the cubic voxel in metres; must be > 0.
    float leaf_size = 0.01f;
    /// Voxels with fewer points are dropped (PCL's setMinimumPointsNumberPerVoxel; 0 acts as 1).
    std::uint32_t min_points_per_voxel = 1;

    bool operator==(const VoxelGridParams&) const = default;
};

/// voxel_of_point value for a point that is in no emitted voxel (non-finite, or its voxel had
/// fewer than min_points_per_voxel points).
inline constexpr std::uint32_t kNoVoxel = std::numeric_limits<std::uint32_t>::max();

struct VoxelGridResult {
    /// One centroid per emitted voxel, in PCL's order: the float sum of the voxel's points in
    /// ascending point index, divided by the float count.
    Points centroids;
    /// For every input column, the centroid column its voxel became, or kNoVoxel.
    std::vector<std::uint32_t> voxel_of_point;
};

/// The voxel centroids of the finite points (columns with NaN or infinity are skipped). Empty
/// in, empty out. Throws std::invalid_argument for leaf_size <= 0 or not finite, and when the
/// grid would need more than 2^64 voxels or a coordinate / leaf is out of the int64 range.
Points voxel_grid(const Points& points, const VoxelGridParams& params = {});

/// voxel_grid, plus which centroid each input point went to (for labelling the input by
/// results computed on the centroids).
VoxelGridResult voxel_grid_labeled(const Points& points, const VoxelGridParams& params = {});

}  // namespace vpod
