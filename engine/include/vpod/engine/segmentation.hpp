#pragma once
// The paper's clustering stage (IV-B) composed from the kernels: outlier removal, 1 cm voxel
// grid, ground removal, 10 cm Euclidean clustering, and the bounding-box prefilter.

#include "vpod/kernels/clustering.hpp"
#include "vpod/kernels/ground_removal.hpp"
#include "vpod/kernels/outlier_removal.hpp"
#include "vpod/kernels/types.hpp"
#include "vpod/kernels/voxel_grid.hpp"

#include <Eigen/Geometry>

#include <limits>
#include <optional>
#include <span>
#include <vector>

namespace vpod {

/// Points with a coordinate beyond this many metres from the origin are not physical (no laser
/// reaches 10 km; drivers write FLT_MAX or wild values for "no return"): segment_scan drops them
/// like NaN points. The bound also keeps every later grid within its limits (1 cm voxels and
/// 10 cm cluster cells across the 20 km cube).
inline constexpr float kMaxCoordinate = 1e4f;

struct SegmentationConfig {
    /// Drops the strays a laser leaves at occlusion boundaries; nullopt skips it.
    std::optional<StatisticalOutlierParams> statistical_outliers = StatisticalOutlierParams{20, 2.0};
    /// A second, radius-based outlier filter; off unless set.
    std::optional<RadiusOutlierParams> radius_outliers;
    /// Downsampling; nullopt keeps every point.
    std::optional<VoxelGridParams> voxel_grid = VoxelGridParams{};
    /// Points with z below this are floor (world frame z up, floor at z = 0, 1 cm range noise).
    float ground_z = 0.05f;
    /// When set, the floor is a RANSAC plane instead of a height (a floor that is not level).
    std::optional<GroundPlaneParams> ground_plane;
    ClusteringParams clustering;
    BoxPrefilterParams prefilter;
};

struct SegmentedCluster {
    Indices indices;  ///< columns of SegmentedScan::points, ascending
    Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
    Eigen::AlignedBox3f box;
    PrefilterVerdict verdict = PrefilterVerdict::Kept;
};

/// segmented_of_input value of an input point that no longer exists after segmentation.
inline constexpr std::uint32_t kNotSegmented = std::numeric_limits<std::uint32_t>::max();

struct SegmentedScan {
    /// The scan after outlier removal, downsampling and ground removal: what clusters index.
    Points points;
    /// Every cluster clustering found, largest first, with the prefilter's verdict on it.
    std::vector<SegmentedCluster> clusters;
    /// For every input column, the column of `points` it went to (its voxel's centroid), or
    /// kNotSegmented once a step dropped it: how results on `points` name input points.
    std::vector<std::uint32_t> segmented_of_input;
    /// Input points dropped for a coordinate beyond kMaxCoordinate (NaN points not counted).
    std::size_t far_points = 0;
};

/// Segments a scan. Deterministic for any thread count. Throws std::invalid_argument for
/// invalid parameters (e.g. a non-finite ground_z).
SegmentedScan segment_scan(const Points& scan, const SegmentationConfig& config = {});

/// The pieces a cluster falls into when clustered again with `clustering` (a tolerance tighter
/// than the one that made it: a chair and the table it stands against, joined where they nearly
/// touch), those the prefilter keeps, largest first: columns of `points`, ascending. Empty when
/// the cluster does not fall into at least two pieces of clustering.min_points. Throws as
/// euclidean_clusters.
std::vector<SegmentedCluster> split_cluster(const Points& points, const SegmentedCluster& cluster,
                                            const ClusteringParams& clustering, const BoxPrefilterParams& prefilter);

/// Two clusters by their places in a list of clusters.
struct ClusterPair {
    std::uint32_t first = 0;
    std::uint32_t second = 0;
    friend bool operator==(const ClusterPair&, const ClusterPair&) = default;
};

/// When two clusters may be one object cut apart by what hides its middle, one above the other
/// (the paper's VI: project them to the ground plane and merge those whose hulls overlap): a
/// round table's top and foot, a desk's top and its legs under it.
struct StackingParams {
    /// The upper cluster's lowest point may lie this far below the lower's highest (metres, >= 0):
    /// the two are apart in height, not side by side.
    float max_height_overlap = 0.05f;
    /// At least this share (in (0, 1]) of one cluster's points lies within the other's footprint
    /// (convex_footprint), grown by footprint_margin metres (>= 0).
    double min_share_within = 0.5;
    float footprint_margin = 0.05f;
};

/// Throws std::invalid_argument naming the bad value.
void validate_stacking_params(const StackingParams& params);

/// The pairs of `clusters` (of `points`) that StackingParams allows, whose joint bounding box the
/// prefilter keeps, and of which neither is too large alone: the candidates for one object.
/// first < second, ascending by first, then second. Throws as validate_stacking_params.
std::vector<ClusterPair> stacked_cluster_pairs(const Points& points, std::span<const SegmentedCluster> clusters,
                                               const StackingParams& params, const BoxPrefilterParams& prefilter);

/// The pairs of `clusters` whose bounding boxes lie at most `max_gap` apart (metres, >= 0;
/// overlapping boxes are 0 apart), of which at least one is kept by the prefilter alone and
/// neither is too large, whose joint bounding box the prefilter keeps and reaches no higher than
/// `max_top` (z): an object that an occlusion cuts side by side (a chair's back and its seat, a
/// desk's two ends either side of the chair in front of it). first < second, ascending by first,
/// then second. Throws std::invalid_argument for a bad max_gap or a NaN max_top.
std::vector<ClusterPair> neighbouring_cluster_pairs(std::span<const SegmentedCluster> clusters, float max_gap,
                                                    const BoxPrefilterParams& prefilter,
                                                    float max_top = std::numeric_limits<float>::infinity());

/// The indices of two ascending index lists in one ascending list: a pair's points.
Indices joined_indices(const Indices& a, const Indices& b);

}  // namespace vpod
