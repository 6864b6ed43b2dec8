#pragma once
// Euclidean clustering (paper IV-B: 10 cm, at least 100 points) and the bounding-box prefilter
// that drops clusters "much too large, much too small, or not near the ground".
//
// The clusters are exactly pcl::EuclideanClusterExtraction's: the connected components of the
// graph linking two valid points iff their float squared distance ((dx² + dy²) + dz²) is
// strictly below float(tolerance²), kept iff min_points <= size <= max_points. They are found
// without PCL's radius search per point (whose neighbour lists are huge on dense walls): points
// are binned into cells of edge tolerance / √3, every cell is then a clique, and two cells are
// joined by a union-find as soon as one pair of their points is linked.

#include "vpod/kernels/types.hpp"

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace vpod {

struct ClusteringParams {
    /// Points closer than this (strictly) are in one cluster, in metres; must be > 0.
    float tolerance = 0.10f;
    /// Smallest cluster kept (inclusive).
    std::size_t min_points = 100;
    /// Largest cluster kept (inclusive).
    std::size_t max_points = SIZE_MAX;
};

/// The clusters of the finite points (non-finite columns belong to none; PCL aborts on them).
/// Each cluster's indices ascend; clusters are in descending size, equal sizes by ascending
/// smallest index (PCL leaves the order of equal sizes unspecified). Throws
/// std::invalid_argument for a tolerance <= 0 or not finite, or a cloud wider than 2^21 cells
/// (about 121 km at 10 cm) along an axis.
std::vector<Indices> euclidean_clusters(const Points& points, const ClusteringParams& params = {});

/// The prefilter's limits, for furniture in a z-up frame. Extents are the sides of the
/// axis-aligned bounding box of the cluster's finite points.
struct BoxPrefilterParams {
    /// Clusters whose largest side is below this are too small (metres; a chair seat is ~0.4).
    float min_extent = 0.15f;
    /// Clusters with any side above this are too large (metres; walls, whole rooms).
    float max_extent = 3.0f;
    /// z of the floor in the world frame.
    float floor_z = 0.0f;
    /// Clusters whose box bottom is higher than this above the floor are not near the ground
    /// (metres; furniture stands on the floor, ground removal leaves a few cm above it).
    float max_bottom_above_floor = 0.30f;
};

enum class PrefilterVerdict { Kept, TooLarge, TooSmall, NotNearGround };

/// "kept", "too_large", "too_small", "not_near_ground".
std::string_view prefilter_reason(PrefilterVerdict verdict);

/// The verdict for a box, tested in the order TooLarge, TooSmall, NotNearGround. An empty box
/// is TooSmall.
PrefilterVerdict prefilter_box(const Eigen::AlignedBox3f& box, const BoxPrefilterParams& params = {});

/// prefilter_box on the bounding box of the cluster's finite points.
PrefilterVerdict prefilter_cluster(const Points& points, const Indices& cluster, const BoxPrefilterParams& params = {});

}  // namespace vpod
