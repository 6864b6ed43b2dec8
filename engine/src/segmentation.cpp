#include "vpod/engine/segmentation.hpp"

#include "vpod/kernels/footprint.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

/// A cluster of `points` with its box, centroid and the prefilter's verdict.
SegmentedCluster segmented_cluster(const Points& points, Indices indices, const BoxPrefilterParams& prefilter) {
    SegmentedCluster cluster;
    for (std::uint32_t i : indices) {
        cluster.box.extend(points.col(i));
        cluster.centroid += points.col(i);
    }
    cluster.centroid /= static_cast<float>(indices.size());
    cluster.verdict = prefilter_box(cluster.box, prefilter);
    cluster.indices = std::move(indices);
    return cluster;
}

/// The pairs a < b of `clusters` of which neither is too large alone, whose joint bounding box the
/// prefilter keeps, and that `accept(a, b)` takes: ascending by a, then b.
template <class Accept>
std::vector<ClusterPair> pairs_kept_together(std::span<const SegmentedCluster> clusters,
                                             const BoxPrefilterParams& prefilter, Accept accept) {
    std::vector<ClusterPair> pairs;
    for (std::size_t a = 0; a < clusters.size(); ++a) {
        if (clusters[a].verdict == PrefilterVerdict::TooLarge) continue;
        for (std::size_t b = a + 1; b < clusters.size(); ++b) {
            if (clusters[b].verdict == PrefilterVerdict::TooLarge) continue;
            if (prefilter_box(clusters[a].box.merged(clusters[b].box), prefilter) != PrefilterVerdict::Kept) continue;
            if (accept(a, b)) pairs.push_back({static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b)});
        }
    }
    return pairs;
}

}  // namespace

SegmentedScan segment_scan(const Points& scan, const SegmentationConfig& config) {
    SegmentedScan result;
    std::vector<std::uint32_t>& segmented_of_input = result.segmented_of_input;
    segmented_of_input.resize(static_cast<std::size_t>(scan.cols()));
    std::iota(segmented_of_input.begin(), segmented_of_input.end(), 0u);
    Points points = scan;
    // Far points become NaN points, which every step below skips.
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (points.col(i).allFinite() && !(points.col(i).cwiseAbs().maxCoeff() <= kMaxCoordinate)) {
            points.col(i).setConstant(std::numeric_limits<float>::quiet_NaN());
            ++result.far_points;
        }
    const auto keep = [&](const Indices& kept) {
        std::vector<std::uint32_t> position(static_cast<std::size_t>(points.cols()), kNotSegmented);
        for (std::size_t k = 0; k < kept.size(); ++k) position[kept[k]] = static_cast<std::uint32_t>(k);
        for (std::uint32_t& d : segmented_of_input)
            if (d != kNotSegmented) d = position[d];
        points = select_points(points, kept);
    };
    // The paper's order: filter strays first (they are sparse in the raw scan), then downsample.
    if (config.statistical_outliers) keep(statistical_outlier_removal(points, *config.statistical_outliers));
    if (config.radius_outliers) keep(radius_outlier_removal(points, *config.radius_outliers));
    if (config.voxel_grid) {
        VoxelGridResult grid = voxel_grid_labeled(points, *config.voxel_grid);
        static_assert(kNoVoxel == kNotSegmented);
        for (std::uint32_t& d : segmented_of_input)
            if (d != kNotSegmented) d = grid.voxel_of_point[d];
        points = std::move(grid.centroids);
    }
    if (config.ground_plane) keep(fit_ground_plane(points, *config.ground_plane).off_plane);
    else keep(above_ground(points, config.ground_z));

    result.points = std::move(points);
    for (Indices& indices : euclidean_clusters(result.points, config.clustering))
        result.clusters.push_back(segmented_cluster(result.points, std::move(indices), config.prefilter));
    return result;
}

std::vector<SegmentedCluster> split_cluster(const Points& points, const SegmentedCluster& cluster,
                                            const ClusteringParams& clustering, const BoxPrefilterParams& prefilter) {
    std::vector<Indices> pieces = euclidean_clusters(select_points(points, cluster.indices), clustering);
    if (pieces.size() < 2) return {};
    std::vector<SegmentedCluster> kept;
    for (Indices& piece : pieces) {
        for (std::uint32_t& i : piece) i = cluster.indices[i];
        SegmentedCluster made = segmented_cluster(points, std::move(piece), prefilter);
        if (made.verdict == PrefilterVerdict::Kept) kept.push_back(std::move(made));
    }
    return kept;
}

Indices joined_indices(const Indices& a, const Indices& b) {
    Indices joined;
    joined.reserve(a.size() + b.size());
    std::merge(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(joined));
    return joined;
}

void validate_stacking_params(const StackingParams& params) {
    const auto fail = [](const std::string& what) { throw std::invalid_argument("stacking: " + what); };
    if (!(params.max_height_overlap >= 0) || !std::isfinite(params.max_height_overlap))
        fail("max_height_overlap must be finite and >= 0");
    if (!(params.min_share_within > 0 && params.min_share_within <= 1)) fail("min_share_within must be in (0, 1]");
    if (!(params.footprint_margin >= 0) || !std::isfinite(params.footprint_margin))
        fail("footprint_margin must be finite and >= 0");
}

std::vector<ClusterPair> stacked_cluster_pairs(const Points& points, std::span<const SegmentedCluster> clusters,
                                               const StackingParams& params, const BoxPrefilterParams& prefilter) {
    validate_stacking_params(params);
    // Hulls only of the clusters that pass the box tests with some other.
    std::vector<std::optional<std::vector<Eigen::Vector2f>>> footprints(clusters.size());
    const auto footprint = [&](std::size_t c) -> const std::vector<Eigen::Vector2f>& {
        if (!footprints[c]) footprints[c] = convex_footprint(points, &clusters[c].indices);
        return *footprints[c];
    };
    return pairs_kept_together(clusters, prefilter, [&](std::size_t a, std::size_t b) {
        const Eigen::AlignedBox3f& box_a = clusters[a].box;
        const Eigen::AlignedBox3f& box_b = clusters[b].box;
        const bool a_above = box_a.min().z() > box_b.min().z();
        const Eigen::AlignedBox3f& upper = a_above ? box_a : box_b;
        const Eigen::AlignedBox3f& lower = a_above ? box_b : box_a;
        if (upper.min().z() < lower.max().z() - params.max_height_overlap) return false;
        const Eigen::AlignedBox2f flat_a(box_a.min().head<2>(), box_a.max().head<2>());
        const Eigen::AlignedBox2f flat_b(box_b.min().head<2>(), box_b.max().head<2>());
        const Eigen::Vector2f grow = Eigen::Vector2f::Constant(params.footprint_margin);
        if (!Eigen::AlignedBox2f(flat_a.min() - grow, flat_a.max() + grow).intersects(flat_b)) return false;
        return share_within_footprint(points, clusters[a].indices, footprint(b), params.footprint_margin) >=
                   params.min_share_within ||
               share_within_footprint(points, clusters[b].indices, footprint(a), params.footprint_margin) >=
                   params.min_share_within;
    });
}

std::vector<ClusterPair> neighbouring_cluster_pairs(std::span<const SegmentedCluster> clusters, float max_gap,
                                                    const BoxPrefilterParams& prefilter, float max_top) {
    if (!(max_gap >= 0) || !std::isfinite(max_gap))
        throw std::invalid_argument("neighbouring_cluster_pairs: max_gap must be finite and >= 0");
    if (std::isnan(max_top)) throw std::invalid_argument("neighbouring_cluster_pairs: max_top must not be NaN");
    return pairs_kept_together(clusters, prefilter, [&](std::size_t a, std::size_t b) {
        const Eigen::AlignedBox3f& box_a = clusters[a].box;
        const Eigen::AlignedBox3f& box_b = clusters[b].box;
        return (clusters[a].verdict == PrefilterVerdict::Kept || clusters[b].verdict == PrefilterVerdict::Kept) &&
               box_a.exteriorDistance(box_b) <= max_gap && std::max(box_a.max().z(), box_b.max().z()) <= max_top;
    });
}

}  // namespace vpod
