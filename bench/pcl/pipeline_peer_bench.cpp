// The whole detector against the pipeline a PCL user would write from the paper (IV), on the
// same office scan and default database as BM_DetectOfficeScan (support/detect_setup.hpp):
//
//   RadiusOutlierRemoval (2 others within 5 cm) -> VoxelGrid (1 cm) -> PassThrough (z >= 5 cm)
//   -> EuclideanClusterExtraction (10 cm, >= 100 points) -> the detector's bounding-box
//   prefilter -> per cluster NormalEstimation (3 cm, among the cluster's points, oriented to the
//   sensor) + VFHEstimation -> a linear chi-squared search over the database's VFH rows ->
//   per candidate IterativeClosestPoint (10 cm, 50 iterations, the detector's start pose and
//   epsilons, every model point) -> the detector's tilt and floor checks -> a brute-force cone
//   occlusion test (0.5 degrees, 3 cm gap; PCL has none) -> KdTreeFLANN radius scoring (2 cm,
//   one-way and two-way) -> the detector's thresholds and choice.
//
// Single-threaded, as PCL's classes are. PCL's ICP takes tens of milliseconds per candidate
// and the brute-force occlusion up to a second, so both sides try only the kCandidates
// nearest VFHs per cluster (the detector's top_k); BM_PipelinePeer/vpod runs vpod::Detector
// with that top_k. The PCL benchmark reports vpod's time (one thread, median of three runs in
// its setup) and the ratio as counters, and both report candidates and verified clusters so
// that the two pipelines can be seen to do the same work.

#include "vpod/engine/detector.hpp"

#include "../support/detect_setup.hpp"
#include "../support/threaded.hpp"
#include "pcl_cloud.hpp"

#include <pcl/common/centroid.h>
#include <pcl/common/common.h>
#include <pcl/common/transforms.h>
#include <pcl/features/normal_3d.h>
#include <pcl/features/vfh.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/filters/passthrough.h>
#include <pcl/filters/radius_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace {

using vpod::bench::PclCloud;
using vpod::bench::to_pcl;
using Vfh = std::array<float, vpod::kVfhBins>;

constexpr std::size_t kCandidates = 2;

vpod::DetectorConfig capped_config() {
    vpod::DetectorConfig config;
    config.retrieval.top_k = kCandidates;
    return config;
}

/// The database as the PCL pipeline holds it: a cloud per entry and per full model, a VFH each.
struct PclDatabase {
    std::vector<PclCloud::Ptr> entries, full_models;
    std::vector<Vfh> vfh;
};

struct Input {
    vpod::Detector detector{vpod::bench::default_database(), capped_config()};
    vpod::bench::OfficeScan scan = vpod::bench::office_scan();
    PclCloud::Ptr cloud = to_pcl(scan.points);
    PclDatabase database;
};

const Input& input() {
    static const Input made = [] {
        Input in;
        const vpod::ModelDatabase& db = in.detector.database();
        for (std::size_t e = 0; e < db.entries.size(); ++e) {
            in.database.entries.push_back(to_pcl(db.entry_points(e)));
            Vfh row;
            std::copy_n(db.vfh.row(e).begin(), row.size(), row.begin());
            in.database.vfh.push_back(row);
        }
        for (const vpod::FullModel& full : db.full_models) in.database.full_models.push_back(to_pcl(full.points));
        return in;
    }();
    return made;
}

/// FLANN's ChiSquareDistance, as PCL's VFH recognition tutorial searches.
float chi_squared(const Vfh& a, const Vfh& b) {
    float sum = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (a[i] + b[i] > 0) sum += (a[i] - b[i]) * (a[i] - b[i]) / (a[i] + b[i]);
    return sum;
}

/// A model point is hidden when a world point outside its cluster lies within the cone about
/// the ray from the sensor to it and at least min_gap nearer (the detector's OcclusionParams).
std::vector<std::uint8_t> visible_brute_force(const PclCloud& model, const PclCloud& world,
                                              const std::vector<std::uint8_t>& in_cluster, const Eigen::Vector3f& sensor) {
    const vpod::OcclusionParams params;
    const float tan_angle = std::tan(params.cone_half_angle_deg * std::numbers::pi_v<float> / 180.0f);
    std::vector<std::uint8_t> visible(model.size(), 1);
    for (std::size_t m = 0; m < model.size(); ++m) {
        const Eigen::Vector3f p = model[m].getVector3fMap() - sensor;
        const float limit = p.norm() - params.min_gap;
        for (std::size_t w = 0; w < world.size() && visible[m]; ++w) {
            const Eigen::Vector3f q = world[w].getVector3fMap() - sensor;
            const float along = q.dot(p);
            if (!in_cluster[w] && along > 0 && q.norm() <= limit && q.cross(p).norm() <= tan_angle * along) visible[m] = 0;
        }
    }
    return visible;
}

/// Points of `cloud` with a neighbour in `tree` within the radius (one-way and two-way score).
std::size_t count_matched(const PclCloud& cloud, const pcl::KdTreeFLANN<pcl::PointXYZ>& tree, float radius) {
    pcl::Indices found;
    std::vector<float> distances;
    std::size_t matched = 0;
    for (const pcl::PointXYZ& point : cloud) matched += tree.radiusSearch(point, radius, found, distances, 1) > 0;
    return matched;
}

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// What a pipeline did, and its milliseconds per stage (the PCL side fills the detector's
/// segmentation, features, icp, occlusion and scoring times the same way).
struct PipelineCount {
    std::size_t clusters = 0, candidates = 0, verified = 0;
    vpod::DetectionTimings timing;
};

void report(benchmark::State& state, const PipelineCount& count) {
    state.counters["clusters"] = static_cast<double>(count.clusters);
    state.counters["candidates"] = static_cast<double>(count.candidates);
    state.counters["verified"] = static_cast<double>(count.verified);
    state.counters["segmentation_ms"] = count.timing.segmentation_ms;
    state.counters["features_ms"] = count.timing.features_ms;
    state.counters["icp_sum_ms"] = count.timing.icp_ms;
    state.counters["occlusion_sum_ms"] = count.timing.occlusion_ms;
    state.counters["scoring_sum_ms"] = count.timing.scoring_ms;
}

PipelineCount pcl_detect(const Input& in) {
    const vpod::DetectorConfig& config = in.detector.config();
    const Eigen::Vector3f sensor = in.scan.sensor_pose.translation();
    PipelineCount count;
    Clock::time_point start = Clock::now();

    // Segmentation (IV-B).
    PclCloud inliers, downsampled;
    PclCloud::Ptr world(new PclCloud);
    pcl::RadiusOutlierRemoval<pcl::PointXYZ> strays;
    strays.setInputCloud(in.cloud);
    strays.setRadiusSearch(config.segmentation.radius_outliers->radius);
    strays.setMinNeighborsInRadius(static_cast<int>(config.segmentation.radius_outliers->min_neighbors));
    strays.filter(inliers);
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(inliers.makeShared());
    const float leaf = config.segmentation.voxel_grid->leaf_size;
    grid.setLeafSize(leaf, leaf, leaf);
    grid.filter(downsampled);
    pcl::PassThrough<pcl::PointXYZ> floor;
    floor.setInputCloud(downsampled.makeShared());
    floor.setFilterFieldName("z");
    floor.setFilterLimits(config.segmentation.ground_z, std::numeric_limits<float>::max());
    floor.filter(*world);
    pcl::search::KdTree<pcl::PointXYZ>::Ptr search(new pcl::search::KdTree<pcl::PointXYZ>);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
    extraction.setClusterTolerance(config.segmentation.clustering.tolerance);
    extraction.setMinClusterSize(static_cast<pcl::uindex_t>(config.segmentation.clustering.min_points));
    extraction.setSearchMethod(search);
    extraction.setInputCloud(world);
    std::vector<pcl::PointIndices> found;
    extraction.extract(found);
    std::vector<PclCloud::Ptr> clusters;
    std::vector<std::vector<std::uint8_t>> members;
    for (const pcl::PointIndices& indices : found) {
        PclCloud::Ptr cluster(new PclCloud(*world, indices.indices));
        pcl::PointXYZ lo, hi;
        pcl::getMinMax3D(*cluster, lo, hi);
        if (vpod::prefilter_box({lo.getVector3fMap(), hi.getVector3fMap()}, config.segmentation.prefilter) !=
            vpod::PrefilterVerdict::Kept)
            continue;
        clusters.push_back(cluster);
        members.emplace_back(world->size(), 0);
        for (const pcl::index_t i : indices.indices) members.back()[static_cast<std::size_t>(i)] = 1;
    }
    count.clusters = clusters.size();
    pcl::KdTreeFLANN<pcl::PointXYZ> world_tree;
    world_tree.setInputCloud(world);
    count.timing.segmentation_ms = ms_since(start);

    for (std::size_t c = 0; c < clusters.size(); ++c) {
        // Features (IV-B): normals among the cluster's own points, its VFH, the nearest models.
        start = Clock::now();
        pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
        pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimation;
        estimation.setInputCloud(clusters[c]);
        estimation.setRadiusSearch(in.detector.database().config.features.normal_radius_m);
        estimation.setViewPoint(sensor.x(), sensor.y(), sensor.z());
        estimation.compute(*normals);
        pcl::PointIndices::Ptr valid(new pcl::PointIndices);
        for (std::size_t i = 0; i < normals->size(); ++i)
            if (std::isfinite((*normals)[i].normal_x)) valid->indices.push_back(static_cast<pcl::index_t>(i));
        if (valid->indices.size() < in.detector.database().config.features.min_points) continue;
        pcl::VFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308> vfh;
        vfh.setInputCloud(clusters[c]);
        vfh.setInputNormals(normals);
        vfh.setIndices(valid);
        vfh.setViewPoint(sensor.x(), sensor.y(), sensor.z());
        pcl::PointCloud<pcl::VFHSignature308> signature;
        vfh.compute(signature);
        Vfh query;
        std::copy_n(signature[0].histogram, query.size(), query.begin());
        std::vector<std::pair<float, std::size_t>> ranked;
        for (std::size_t e = 0; e < in.database.vfh.size(); ++e) ranked.emplace_back(chi_squared(query, in.database.vfh[e]), e);
        const std::size_t k = std::min(config.retrieval.top_k, ranked.size());
        std::partial_sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(k), ranked.end());

        Eigen::Vector4f centroid;
        pcl::compute3DCentroid(*clusters[c], centroid);
        pcl::KdTreeFLANN<pcl::PointXYZ> cluster_tree;
        cluster_tree.setInputCloud(clusters[c]);
        count.timing.features_ms += ms_since(start);
        bool verified = false;
        for (std::size_t r = 0; r < k; ++r) {
            ++count.candidates;
            start = Clock::now();
            // Alignment (IV-C), from the detector's start: seen from the same side, centroids together.
            const vpod::ModelEntry& entry = in.detector.database().entries[ranked[r].second];
            const vpod::FullModel& full = in.detector.database().full_models[entry.full_model];
            const Eigen::Vector3f model_ray = entry.centroid - full.viewpoint, cluster_ray = centroid.head<3>() - sensor;
            const float yaw = std::atan2(cluster_ray.y(), cluster_ray.x()) - std::atan2(model_ray.y(), model_ray.x());
            const Eigen::Affine3f initial = Eigen::Translation3f(centroid.head<3>()) *
                                            Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()) *
                                            Eigen::Translation3f(-entry.centroid);
            pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
            icp.setInputSource(in.database.entries[ranked[r].second]);
            icp.setInputTarget(clusters[c]);
            icp.setMaxCorrespondenceDistance(config.verification.alignment.icp.max_correspondence_distance);
            icp.setMaximumIterations(static_cast<int>(config.verification.alignment.icp.max_iterations));
            icp.setTransformationEpsilon(config.verification.alignment.icp.translation_epsilon * config.verification.alignment.icp.translation_epsilon);
            icp.setTransformationRotationEpsilon(std::cos(config.verification.alignment.icp.rotation_epsilon_deg * std::numbers::pi / 180.0));
            PclCloud aligned;
            icp.align(aligned, initial.matrix());
            const Eigen::Matrix4f pose = icp.getFinalTransformation();
            count.timing.icp_ms += ms_since(start);
            const float offset = (pose.topLeftCorner<3, 3>() * entry.centroid).z() + pose(2, 3) - entry.centroid.z();
            if (vpod::tilt_from_upright_deg(pose.topLeftCorner<3, 3>()) > config.verification.alignment.max_tilt_deg ||
                std::abs(offset) > config.verification.alignment.max_floor_offset)
                continue;

            // Occlusion (IV-D) of the full model in place, less what the floor cut would drop.
            start = Clock::now();
            PclCloud moved, mapped, seen;
            pcl::transformPointCloud(*in.database.full_models[entry.full_model], moved, pose);
            for (const pcl::PointXYZ& point : moved)
                if (point.z >= config.segmentation.ground_z) mapped.push_back(point);
            const std::vector<std::uint8_t> visible = visible_brute_force(mapped, *world, members[c], sensor);
            for (std::size_t i = 0; i < mapped.size(); ++i)
                if (visible[i]) seen.push_back(mapped[i]);
            count.timing.occlusion_ms += ms_since(start);
            if (seen.size() < config.decision.min_evidence) continue;

            // Scoring (IV-E).
            start = Clock::now();
            pcl::KdTreeFLANN<pcl::PointXYZ> seen_tree;
            seen_tree.setInputCloud(seen.makeShared());
            const double score = static_cast<double>(count_matched(seen, world_tree, config.verification.score_radius)) /
                                 static_cast<double>(seen.size());
            const double two_way = static_cast<double>(count_matched(*clusters[c], seen_tree, config.verification.score_radius)) /
                                   static_cast<double>(clusters[c]->size());
            count.timing.scoring_ms += ms_since(start);
            verified = verified || (score >= config.decision.min_score && two_way >= config.decision.min_two_way_score);
        }
        count.verified += verified;
    }
    return count;
}

void pipeline_pcl(benchmark::State& state) {
    const Input& in = input();
    const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    std::array<double, 3> vpod_ms{};
    for (double& ms : vpod_ms) {
        const Clock::time_point start = Clock::now();
        benchmark::DoNotOptimize(in.detector.detect(in.scan.points, in.scan.sensor_pose));
        ms = ms_since(start);
    }
    std::sort(vpod_ms.begin(), vpod_ms.end());
    PipelineCount count;
    double pcl_ms = 0;
    for (auto _ : state) {
        const Clock::time_point start = Clock::now();
        count = pcl_detect(in);
        pcl_ms += ms_since(start);
    }
    pcl_ms /= static_cast<double>(state.iterations());
    report(state, count);
    state.counters["vpod_ms"] = vpod_ms[1];
    state.counters["pcl_over_vpod"] = pcl_ms / vpod_ms[1];
}

void pipeline_vpod(benchmark::State& state) {
    const Input& in = input();
    vpod::DetectionResult result;
    for (auto _ : state) result = in.detector.detect(in.scan.points, in.scan.sensor_pose);
    PipelineCount count{.clusters = result.detections.size(), .timing = result.timing};
    for (const vpod::Detection& detection : result.detections) {
        count.candidates += detection.candidates.size();
        count.verified += detection.object_class.has_value();
    }
    report(state, count);
}

const bool registered = [] {
    vpod::bench::register_threaded("BM_PipelinePeer/vpod/office_05", pipeline_vpod);
    benchmark::RegisterBenchmark("BM_PipelinePeer/pcl/office_05", pipeline_pcl)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(1);
    return true;
}();

}  // namespace
