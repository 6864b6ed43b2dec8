#include "vpod/engine/detector.hpp"

#include "vpod/engine/features.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::string grid_text(const std::optional<VoxelGridParams>& grid) {
    return grid ? std::to_string(grid->leaf_size) + " m voxel grid (min " + std::to_string(grid->min_points_per_voxel) +
                      " points a voxel)"
                : "no voxel grid";
}

/// The clusters a detection reports (the prefilter's survivors, or all of them), each with its
/// input points: a segmented point stands for every input point that went to it.
std::vector<Detection> reported_clusters(const SegmentedScan& segmented, bool report_prefiltered) {
    constexpr std::uint32_t kNowhere = std::numeric_limits<std::uint32_t>::max();
    std::vector<Detection> detections;
    std::vector<std::uint32_t> detection_of_point(static_cast<std::size_t>(segmented.points.cols()), kNowhere);
    for (std::size_t c = 0; c < segmented.clusters.size(); ++c) {
        const SegmentedCluster& cluster = segmented.clusters[c];
        if (!report_prefiltered && cluster.verdict != PrefilterVerdict::Kept) continue;
        for (std::uint32_t i : cluster.indices) detection_of_point[i] = static_cast<std::uint32_t>(detections.size());
        Detection& detection = detections.emplace_back();
        detection.cluster = static_cast<std::uint32_t>(c + 1);
        detection.centroid = cluster.centroid;
        detection.prefilter = cluster.verdict;
    }
    const std::vector<std::uint32_t>& destination = segmented.segmented_of_input;
    for (std::size_t i = 0; i < destination.size(); ++i)
        if (destination[i] != kNotSegmented && detection_of_point[destination[i]] != kNowhere)
            detections[detection_of_point[destination[i]]].points.push_back(static_cast<std::uint32_t>(i));
    return detections;
}

}  // namespace

struct Detector::Arena {
    explicit Arena(std::size_t threads) : arena(static_cast<int>(threads)) {}
    tbb::task_arena arena;
};

DetectorConfig detector_defaults(const ModelDatabase& database) {
    DetectorConfig config;
    config.segmentation.voxel_grid = database.config.features.voxel_grid;
    return config;
}

void validate_detector_config(const DetectorConfig& c) {
    const auto prefixed = [](const char* stage, const auto& check) {
        try {
            check();
        } catch (const std::invalid_argument& error) {
            throw std::invalid_argument(std::string("Detector: ") + stage + ": " + error.what());
        }
    };
    if (!std::isfinite(c.segmentation.ground_z)) throw std::invalid_argument("Detector: segmentation.ground_z must be finite");
    prefixed("retrieval", [&] { validate_retrieval_config(c.retrieval); });
    prefixed("verification", [&] { validate_verification_config(c.verification); });
    prefixed("decision", [&] { validate_decision_rule(c.decision); });
    if (c.threads > kMaxDetectorThreads)
        throw std::invalid_argument("Detector: threads must be at most " + std::to_string(kMaxDetectorThreads));
    if (!c.decision.verify) throw std::invalid_argument("Detector: the decision rule must verify (decision.verify)");
}

Eigen::Matrix3f camera_to_sensor_rotation() {
    Eigen::Matrix3f r;
    r << 0, 0, 1,   // sensor x (forward) = camera z
        -1, 0, 0,   // sensor y (left) = -camera x
        0, -1, 0;   // sensor z (up) = -camera y
    return r;
}

Points points_in_world(const Points& scan, const Eigen::Isometry3f& sensor_pose, CloudFrame frame) {
    if (frame == CloudFrame::world) return scan;
    return ((sensor_pose.linear() * camera_to_sensor_rotation()) * scan).colwise() + sensor_pose.translation();
}

Detector::Detector(ModelDatabase database) : database_(std::move(database)), config_(detector_defaults(database_)) {
    start();
}

Detector::Detector(ModelDatabase database, DetectorConfig config)
    : database_(std::move(database)), config_(std::move(config)) {
    start();
}

void Detector::start() {
    validate_detector_config(config_);
    if (database_.entries.empty()) throw std::invalid_argument("Detector: the model database is empty");
    for (const ModelEntry& entry : database_.entries)
        if (entry.full_model >= database_.full_models.size() || entry.class_id >= database_.classes.size())
            throw std::invalid_argument("Detector: a database entry names a missing full model or class");
    const FeatureRecipe& recipe = database_.config.features;
    validate_feature_recipe(recipe);
    if (config_.segmentation.voxel_grid != recipe.voxel_grid)
        throw std::invalid_argument("Detector: the database's features were computed on a " + grid_text(recipe.voxel_grid) +
                                    " but the segmentation uses a " + grid_text(config_.segmentation.voxel_grid) +
                                    " (start from detector_defaults(database))");
    retrieval_.emplace(database_, config_.retrieval);
    if (config_.threads > 0) arena_ = std::make_unique<Arena>(config_.threads);
    const auto prepare = [&] { verification_models_ = verification_models(database_, config_.verification); };
    if (arena_) arena_->arena.execute(prepare);
    else prepare();
}

Detector::~Detector() = default;
Detector::Detector(Detector&&) noexcept = default;
Detector& Detector::operator=(Detector&&) noexcept = default;

DetectionResult Detector::detect(const Points& scan, const Eigen::Isometry3f& sensor_pose, CloudFrame frame) const {
    const Eigen::Matrix3f rotation = sensor_pose.linear();
    if (!sensor_pose.matrix().allFinite())
        throw std::invalid_argument("Detector::detect: the sensor pose is not finite");
    if (!(rotation.transpose() * rotation).isIdentity(1e-3f) || rotation.determinant() < 0)
        throw std::invalid_argument("Detector::detect: the sensor pose is not a rigid transform");
    DetectionResult result;
    const auto run = [&] { result = detect_in_arena(scan, sensor_pose, frame); };
    if (arena_) arena_->arena.execute(run);
    else run();
    return result;
}

DetectionResult Detector::detect_in_arena(const Points& scan, const Eigen::Isometry3f& sensor_pose,
                                          CloudFrame frame) const {
    const Clock::time_point start = Clock::now();
    const Eigen::Vector3f viewpoint = sensor_pose.translation();
    const Points transformed = frame == CloudFrame::camera ? points_in_world(scan, sensor_pose, frame) : Points();
    const Points& input = frame == CloudFrame::camera ? transformed : scan;

    // Segment.
    DetectionResult result;
    const SegmentedScan segmented = segment_scan(input, config_.segmentation);
    result.clusters_found = segmented.clusters.size();
    result.segmented_points = static_cast<std::size_t>(segmented.points.cols());
    result.far_points = segmented.far_points;
    result.detections = reported_clusters(segmented, config_.report_prefiltered);
    result.timing.segmentation_ms = ms_since(start);
    const std::size_t n = result.detections.size();
    if (n == 0) {
        result.timing.total_ms = ms_since(start);
        return result;
    }
    std::vector<Indices> cluster_points(n);
    std::vector<Eigen::Vector3f> centroids(n);
    std::vector<std::uint8_t> kept(n);
    for (std::size_t s = 0; s < n; ++s) {
        const Detection& detection = result.detections[s];
        cluster_points[s] = segmented.clusters[detection.cluster - 1].indices;
        centroids[s] = detection.centroid;
        kept[s] = detection.prefilter == PrefilterVerdict::Kept;
    }

    // Describe, retrieve and align, beside the occlusion world: they need none of it, and its
    // BVH is the costliest single structure of a scan.
    struct Work {
        std::size_t detection;
        Match match;
        Candidate candidate;
        VerificationTimes times;
    };
    std::vector<Work> work;
    std::optional<ScanClusters> scan_clusters;
    std::unique_ptr<VerificationWorld> world;
    Clock::time_point verification_start;
    tbb::parallel_invoke(
        [&] {
            const Clock::time_point t = Clock::now();
            const FeatureRecipe& recipe = database_.config.features;
            tbb::parallel_for(std::size_t{0}, n, [&](std::size_t s) {
                Detection& detection = result.detections[s];
                detection.vfh = describe_points(segmented.points, cluster_points[s], viewpoint, recipe);
                detection.esf = describe_shape(segmented.points, cluster_points[s], recipe);
            });
            std::vector<ClusterDescriptors> queries;
            std::vector<std::size_t> query_detection;
            for (std::size_t s = 0; s < n; ++s)
                if (kept[s]) {
                    queries.push_back({result.detections[s].vfh, result.detections[s].esf});
                    query_detection.push_back(s);
                }
            const std::vector<std::vector<Match>> found = retrieval_->search(queries);
            for (std::size_t q = 0; q < found.size(); ++q)
                for (const Match& match : found[q]) work.push_back({query_detection[q], match, {}, {}});
            result.timing.features_ms = ms_since(t);

            verification_start = Clock::now();
            scan_clusters.emplace(segmented.points, cluster_points, centroids, kept, viewpoint,
                                  config_.verification.alignment);
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work.size(), 1), [&](const auto& r) {
                for (std::size_t w = r.begin(); w != r.end(); ++w)
                    work[w].candidate = align_match(database_, work[w].match, *scan_clusters, work[w].detection,
                                                    config_.verification.alignment, &work[w].times);
            });
        },
        [&] {
            const Clock::time_point t = Clock::now();
            world = std::make_unique<VerificationWorld>(segmented.points, cluster_points, kept, viewpoint,
                                                        config_.segmentation.ground_z, config_.verification);
            result.timing.world_ms = ms_since(t);
        });

    // Occlude and score every aligned candidate in parallel, each in its own slot.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t w = r.begin(); w != r.end(); ++w)
            gather_evidence(work[w].candidate, verification_models_, *world, *scan_clusters, work[w].detection,
                            &work[w].times);
    });
    result.timing.verification_ms = ms_since(verification_start);

    // Decide.
    for (Work& item : work) {
        result.timing.icp_ms += item.times.alignment_ms;
        result.timing.occlusion_ms += item.times.occlusion_ms;
        result.timing.scoring_ms += item.times.scoring_ms;
        item.candidate.verdict = judge(item.candidate, config_.decision);
        result.detections[item.detection].candidates.push_back(item.candidate);
    }
    for (Detection& detection : result.detections) {
        const std::vector<CandidateEvidence> evidence(detection.candidates.begin(), detection.candidates.end());
        const Decision decision = decide(evidence, config_.decision);
        detection.best = decision.best;
        if (decision.chosen)
            detection.object_class =
                database_.classes[database_.full_models[detection.candidates[*decision.chosen].full_model].class_id];
    }
    result.timing.total_ms = ms_since(start);
    return result;
}

}  // namespace vpod
