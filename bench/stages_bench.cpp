// The detector's segmentation and feature stages one by one, on its own input: the office scan
// of bench/support/detect_setup.hpp (data/office30/office_05, about 165,000 points), each stage
// fed what the one before it left, with the detector's default parameters (DetectorConfig):
// radius outlier removal (2 others within 5 cm) on the raw scan, the 1 cm voxel grid, the floor
// cut at 5 cm, 10 cm Euclidean clustering, and for the clusters the prefilter keeps, normals
// (3 cm radius, oriented to the sensor) and VFH. BM_SegmentScan is the first four composed as
// the engine runs them. 1 and 2 threads (support/threaded.hpp). The matching, ICP, occlusion,
// scoring, scanner and I/O stages have their own files. BM_StatisticalOutlierRemoval is the
// filter `vpod segment` uses by default (k 20, 2 sigma), on the same raw scan, for comparison.

#include "vpod/engine/detector.hpp"
#include "vpod/engine/segmentation.hpp"
#include "vpod/kernels/normals.hpp"
#include "vpod/kernels/vfh.hpp"

#include "support/detect_setup.hpp"
#include "support/threaded.hpp"

#include <benchmark/benchmark.h>

#include <vector>

namespace {

using vpod::Indices;
using vpod::Points;

/// Every stage's input, made once by running the stages before it.
struct OfficeStages {
    vpod::SegmentationConfig config = vpod::DetectorConfig{}.segmentation;
    Points raw, inliers, downsampled, above_floor;
    Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();
    std::vector<Indices> clusters, kept;  ///< clusters of above_floor; those the prefilter keeps
    /// The kept clusters' normals scattered into above_floor's columns (zero elsewhere).
    Eigen::Matrix3Xf normals;

    vpod::NormalParams normal_params() const { return {0, vpod::FeatureRecipe{}.normal_radius_m, viewpoint}; }
    vpod::VfhParams vfh_params() const {
        vpod::VfhParams params;
        params.viewpoint = viewpoint;
        return params;
    }
};

const OfficeStages& office() {
    static const OfficeStages stages = [] {
        OfficeStages s;
        const vpod::bench::OfficeScan scan = vpod::bench::office_scan();
        s.raw = scan.points;
        s.viewpoint = scan.sensor_pose.translation();
        s.inliers = vpod::select_points(s.raw, vpod::radius_outlier_removal(s.raw, *s.config.radius_outliers));
        s.downsampled = vpod::voxel_grid(s.inliers, *s.config.voxel_grid);
        s.above_floor = vpod::select_points(s.downsampled, vpod::above_ground(s.downsampled, s.config.ground_z));
        s.clusters = vpod::euclidean_clusters(s.above_floor, s.config.clustering);
        s.normals = Eigen::Matrix3Xf::Zero(3, s.above_floor.cols());
        for (const Indices& cluster : s.clusters) {
            if (vpod::prefilter_cluster(s.above_floor, cluster, s.config.prefilter) != vpod::PrefilterVerdict::Kept)
                continue;
            s.kept.push_back(cluster);
            const vpod::SurfaceNormals normals = vpod::estimate_cluster_normals(s.above_floor, cluster, s.normal_params());
            for (std::size_t i = 0; i < cluster.size(); ++i)
                s.normals.col(cluster[i]) = normals.normals.col(static_cast<Eigen::Index>(i));
        }
        return s;
    }();
    return stages;
}

void count_points(benchmark::State& state, const Points& input) {
    state.counters["points"] = static_cast<double>(input.cols());
    state.SetItemsProcessed(state.iterations() * input.cols());
}

void radius_outliers(benchmark::State& state) {
    const OfficeStages& s = office();
    for (auto _ : state) benchmark::DoNotOptimize(vpod::radius_outlier_removal(s.raw, *s.config.radius_outliers));
    count_points(state, s.raw);
}

void statistical_outliers(benchmark::State& state) {
    const OfficeStages& s = office();
    const vpod::StatisticalOutlierParams params = *vpod::SegmentationConfig{}.statistical_outliers;
    for (auto _ : state) benchmark::DoNotOptimize(vpod::statistical_outlier_removal(s.raw, params));
    count_points(state, s.raw);
}

void voxel_grid(benchmark::State& state) {
    const OfficeStages& s = office();
    for (auto _ : state) benchmark::DoNotOptimize(vpod::voxel_grid(s.inliers, *s.config.voxel_grid));
    count_points(state, s.inliers);
}

void euclidean_clusters(benchmark::State& state) {
    const OfficeStages& s = office();
    for (auto _ : state) benchmark::DoNotOptimize(vpod::euclidean_clusters(s.above_floor, s.config.clustering));
    count_points(state, s.above_floor);
    state.counters["clusters"] = static_cast<double>(s.clusters.size());
}

void segment_scan(benchmark::State& state) {
    const OfficeStages& s = office();
    for (auto _ : state) benchmark::DoNotOptimize(vpod::segment_scan(s.raw, s.config));
    count_points(state, s.raw);
}

/// The detector's call: each kept cluster's normals among its own points.
void cluster_normals(benchmark::State& state) {
    const OfficeStages& s = office();
    std::size_t points = 0;
    for (const Indices& cluster : s.kept) points += cluster.size();
    for (auto _ : state)
        for (const Indices& cluster : s.kept)
            benchmark::DoNotOptimize(vpod::estimate_cluster_normals(s.above_floor, cluster, s.normal_params()));
    state.counters["clusters"] = static_cast<double>(s.kept.size());
    state.counters["points"] = static_cast<double>(points);
}

void cluster_vfhs(benchmark::State& state) {
    const OfficeStages& s = office();
    for (auto _ : state) benchmark::DoNotOptimize(vpod::compute_vfhs(s.above_floor, s.normals, s.kept, s.vfh_params()));
    state.counters["clusters"] = static_cast<double>(s.kept.size());
}

const bool registered = [] {
    using vpod::bench::register_threaded;
    register_threaded("BM_RadiusOutlierRemoval/vpod/office_05", radius_outliers);
    register_threaded("BM_StatisticalOutlierRemoval/vpod/office_05", statistical_outliers);
    register_threaded("BM_VoxelGrid/vpod/office_05_inliers", voxel_grid);
    register_threaded("BM_EuclideanClusters/vpod/office_05_segmented", euclidean_clusters);
    register_threaded("BM_SegmentScan/vpod/office_05", segment_scan);
    register_threaded("BM_ClusterNormals/vpod/office_05_kept", cluster_normals);
    register_threaded("BM_Vfhs/vpod/office_05_kept", cluster_vfhs);
    return true;
}();

}  // namespace
