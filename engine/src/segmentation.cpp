#include "vpod/engine/segmentation.hpp"

#include <limits>
#include <numeric>

namespace vpod {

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
    for (Indices& indices : euclidean_clusters(result.points, config.clustering)) {
        SegmentedCluster cluster;
        for (std::uint32_t i : indices) {
            cluster.box.extend(result.points.col(i));
            cluster.centroid += result.points.col(i);
        }
        cluster.centroid /= static_cast<float>(indices.size());
        cluster.verdict = prefilter_box(cluster.box, config.prefilter);
        cluster.indices = std::move(indices);
        result.clusters.push_back(std::move(cluster));
    }
    return result;
}

}  // namespace vpod
