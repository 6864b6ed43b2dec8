#include "vpod/engine/segmentation.hpp"

namespace vpod {

SegmentedScan segment_scan(const Points& scan, const SegmentationConfig& config) {
    Points points = scan;
    // The paper's order: filter strays first (they are sparse in the raw scan), then downsample.
    if (config.statistical_outliers)
        points = select_points(points, statistical_outlier_removal(points, *config.statistical_outliers));
    if (config.radius_outliers) points = select_points(points, radius_outlier_removal(points, *config.radius_outliers));
    if (config.voxel_grid) points = voxel_grid(points, *config.voxel_grid);
    if (config.ground_plane) points = select_points(points, fit_ground_plane(points, *config.ground_plane).off_plane);
    else points = select_points(points, above_ground(points, config.ground_z));

    SegmentedScan result;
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
