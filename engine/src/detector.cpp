#include "vpod/engine/detector.hpp"

#include "vpod/kernels/histogram_search.hpp"
#include "vpod/kernels/normals.hpp"
#include "vpod/kernels/scoring.hpp"
#include "vpod/kernels/vfh.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

constexpr std::uint32_t kNowhere = std::numeric_limits<std::uint32_t>::max();

/// The per-cluster structures every candidate of that cluster shares.
struct ClusterWorld {
    Points points;
    std::unique_ptr<PointIndex> icp_target;
    std::unique_ptr<RadiusGrid> grid;  ///< for the two-way score
};

struct CandidateWork {
    std::uint32_t slot = 0;  ///< kept cluster index, also its OcclusionScene cluster
    Match match{};
    Candidate result;
    double icp_ms = 0, occlusion_ms = 0, scoring_ms = 0;
};

void check_config(const DetectorConfig& c) {
    const auto fail = [](const std::string& what) { throw std::invalid_argument("Detector: " + what); };
    if (c.top_k == 0) fail("top_k must be >= 1");
    if (std::isnan(c.max_vfh_distance) || c.max_vfh_distance < 0) fail("max_vfh_distance must be >= 0");
    if (!(c.max_tilt_deg >= 0 && c.max_tilt_deg <= 180)) fail("max_tilt_deg must be in [0, 180]");
    if (!(c.max_floor_offset >= 0)) fail("max_floor_offset must be >= 0");
    if (!(c.score_radius > 0) || !std::isfinite(c.score_radius)) fail("score_radius must be finite and > 0");
    if (!(c.min_score >= 0 && c.min_score <= 1)) fail("min_score must be in [0, 1]");
    if (!(c.min_two_way_score >= 0 && c.min_two_way_score <= 1)) fail("min_two_way_score must be in [0, 1]");
    if (!std::isfinite(c.segmentation.ground_z)) fail("segmentation.ground_z must be finite");
}

/// Ranking of candidates: verified first, then by score (one-way x two-way when the two-way
/// score is in use), the earlier (nearer VFH) winning ties.
double rank_score(const Candidate& c, bool two_way) { return two_way ? c.score * c.two_way_score : c.score; }

}  // namespace

std::string_view candidate_verdict_name(CandidateVerdict verdict) {
    switch (verdict) {
        case CandidateVerdict::verified: return "verified";
        case CandidateVerdict::icp_failed: return "icp_failed";
        case CandidateVerdict::tilted: return "tilted";
        case CandidateVerdict::off_floor: return "off_floor";
        case CandidateVerdict::little_evidence: return "little_evidence";
        case CandidateVerdict::low_score: return "low_score";
        case CandidateVerdict::low_two_way_score: return "low_two_way_score";
    }
    return "unknown";
}

Eigen::Matrix3f camera_to_sensor_rotation() {
    Eigen::Matrix3f r;
    r << 0, 0, 1,   // sensor x (forward) = camera z
        -1, 0, 0,   // sensor y (left) = -camera x
        0, -1, 0;   // sensor z (up) = -camera y
    return r;
}

Detector::Detector(ModelDatabase database, DetectorConfig config)
    : database_(std::move(database)), config_(std::move(config)) {
    check_config(config_);
    if (database_.entries.empty()) throw std::invalid_argument("Detector: the model database is empty");
    if (database_.vfh.rows() != database_.entries.size())
        throw std::invalid_argument("Detector: the database has " + std::to_string(database_.vfh.rows()) +
                                    " VFH rows for " + std::to_string(database_.entries.size()) + " entries");
    for (const ModelEntry& entry : database_.entries)
        if (entry.full_model >= database_.full_models.size() || entry.class_id >= database_.classes.size())
            throw std::invalid_argument("Detector: a database entry names a missing full model or class");
}

DetectionResult Detector::detect(const Points& scan, const Eigen::Isometry3f& sensor_pose, CloudFrame frame) const {
    const Clock::time_point start = Clock::now();
    const Eigen::Matrix3f rotation = sensor_pose.linear();
    if (!sensor_pose.matrix().allFinite())
        throw std::invalid_argument("Detector::detect: the sensor pose is not finite");
    if (!(rotation.transpose() * rotation).isIdentity(1e-3f) || rotation.determinant() < 0)
        throw std::invalid_argument("Detector::detect: the sensor pose is not a rigid transform");
    const Eigen::Vector3f viewpoint = sensor_pose.translation();

    // Camera-frame points go to the world first (NaN columns stay NaN).
    Points transformed;
    if (frame == CloudFrame::camera)
        transformed = ((rotation * camera_to_sensor_rotation()) * scan).colwise() + viewpoint;
    const Points& input = frame == CloudFrame::camera ? transformed : scan;

    DetectionResult result;
    const SegmentedScan segmented = segment_scan(input, config_.segmentation);
    const std::vector<std::uint32_t>& destination = segmented.segmented_of_input;
    result.clusters_found = segmented.clusters.size();
    result.segmented_points = static_cast<std::size_t>(segmented.points.cols());
    result.timing.segmentation_ms = ms_since(start);

    std::vector<std::uint32_t> reported;  // cluster numbers of the prefilter's survivors (or all)
    std::vector<Indices> reported_indices;
    for (std::size_t c = 0; c < segmented.clusters.size(); ++c)
        if (config_.report_prefiltered || segmented.clusters[c].verdict == PrefilterVerdict::Kept) {
            reported.push_back(static_cast<std::uint32_t>(c));
            reported_indices.push_back(segmented.clusters[c].indices);
        }
    const std::size_t n = reported.size();
    result.detections.resize(n);
    {
        std::vector<std::uint32_t> slot_of_point(static_cast<std::size_t>(segmented.points.cols()), kNowhere);
        for (std::size_t s = 0; s < n; ++s) {
            Detection& detection = result.detections[s];
            const SegmentedCluster& cluster = segmented.clusters[reported[s]];
            detection.cluster = reported[s] + 1;
            detection.centroid = cluster.centroid;
            detection.prefilter = cluster.verdict;
            for (std::uint32_t i : reported_indices[s]) slot_of_point[i] = static_cast<std::uint32_t>(s);
        }
        for (std::size_t i = 0; i < destination.size(); ++i)
            if (destination[i] != kNotSegmented && slot_of_point[destination[i]] != kNowhere)
                result.detections[slot_of_point[destination[i]]].points.push_back(static_cast<std::uint32_t>(i));
    }
    if (n == 0) {
        result.timing.total_ms = ms_since(start);
        return result;
    }

    // Features (normals, VFH, top-k) and the world's structures do not depend on each other.
    std::vector<std::vector<Match>> matches(n);
    std::vector<ClusterWorld> clusters(n);
    std::unique_ptr<OcclusionScene> scene;
    std::unique_ptr<RadiusGrid> world_grid;
    tbb::parallel_invoke(
        [&] {
            const Clock::time_point t = Clock::now();
            tbb::parallel_for(std::size_t{0}, n, [&](std::size_t s) {
                const SurfaceNormals normals = estimate_cluster_normals(
                    segmented.points, reported_indices[s], {0, database_.config.normal_radius_m, viewpoint});
                // The database leaves out models with fewer normals than this; so do clusters.
                const auto valid = static_cast<std::size_t>(std::count(normals.valid.begin(), normals.valid.end(), 1));
                if (valid < std::max<std::size_t>(database_.config.min_points, 2)) return;
                VfhParams params;
                params.viewpoint = viewpoint;
                result.detections[s].vfh =
                    compute_vfh(select_points(segmented.points, reported_indices[s]), normals.normals, params);
            });
            HistogramMatrix queries(kVfhBins);
            std::vector<std::size_t> query_slot;
            for (std::size_t s = 0; s < n; ++s)
                if (const Detection& detection = result.detections[s];
                    detection.vfh && detection.prefilter == PrefilterVerdict::Kept) {
                    queries.append(*detection.vfh);
                    query_slot.push_back(s);
                }
            if (queries.rows() > 0) {
                std::vector<std::vector<Match>> found =
                    top_k_batch(database_.vfh.view(), queries.view(), config_.top_k, config_.max_vfh_distance);
                for (std::size_t q = 0; q < found.size(); ++q) matches[query_slot[q]] = std::move(found[q]);
            }
            result.timing.features_ms = ms_since(t);
        },
        [&] {
            const Clock::time_point t = Clock::now();
            scene = std::make_unique<OcclusionScene>(segmented.points, reported_indices, viewpoint, config_.occlusion);
            world_grid = std::make_unique<RadiusGrid>(segmented.points, config_.score_radius);
            tbb::parallel_for(std::size_t{0}, n, [&](std::size_t s) {
                if (result.detections[s].prefilter != PrefilterVerdict::Kept) return;
                clusters[s].points = select_points(segmented.points, reported_indices[s]);
                clusters[s].icp_target = std::make_unique<PointIndex>(clusters[s].points);
                clusters[s].grid = std::make_unique<RadiusGrid>(clusters[s].points, config_.score_radius);
            });
            result.timing.world_ms = ms_since(t);
        });

    // Every candidate of every cluster, verified in parallel, each into its own slot.
    const Clock::time_point verification_start = Clock::now();
    std::vector<CandidateWork> work;
    for (std::size_t s = 0; s < n; ++s)
        for (const Match& match : matches[s]) work.push_back({static_cast<std::uint32_t>(s), match, {}, 0, 0, 0});
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t w = r.begin(); w != r.end(); ++w) {
            CandidateWork& item = work[w];
            const ModelEntry& entry = database_.entries[item.match.index];
            const FullModel& full = database_.full_models[entry.full_model];
            const Eigen::Vector3f& cluster_centroid = result.detections[item.slot].centroid;
            Candidate& candidate = item.result;
            candidate.entry = item.match.index;
            candidate.full_model = entry.full_model;
            candidate.vfh_distance = item.match.distance;

            // Alignment (IV-C): seen from the same side, centroids together, then ICP.
            Clock::time_point t = Clock::now();
            const Eigen::Vector3f model_ray = entry.centroid - full.viewpoint;
            const Eigen::Vector3f cluster_ray = cluster_centroid - viewpoint;
            const float yaw = std::atan2(cluster_ray.y(), cluster_ray.x()) - std::atan2(model_ray.y(), model_ray.x());
            const Eigen::Affine3f initial = Eigen::Translation3f(cluster_centroid) *
                                            Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()) *
                                            Eigen::Translation3f(-entry.centroid);
            const IcpResult icp =
                align_icp(database_.entry_points(item.match.index), *clusters[item.slot].icp_target, initial.matrix(), config_.icp);
            item.icp_ms = ms_since(t);
            candidate.pose = icp.transform;
            candidate.tilt_deg = tilt_from_upright_deg(icp.transform.topLeftCorner<3, 3>());
            if (icp.correspondences < 3) {
                candidate.verdict = CandidateVerdict::icp_failed;
                continue;
            }
            candidate.floor_offset = (icp.transform.topLeftCorner<3, 3>() * entry.centroid).z() + icp.transform(2, 3) -
                                     entry.centroid.z();
            if (candidate.tilt_deg > config_.max_tilt_deg) {
                candidate.verdict = CandidateVerdict::tilted;
                continue;
            }
            if (std::abs(candidate.floor_offset) > config_.max_floor_offset) {
                candidate.verdict = CandidateVerdict::off_floor;
                continue;
            }

            // Occlusion (IV-D) of the mapped full model, less what the floor removal would drop.
            t = Clock::now();
            const Points moved = (icp.transform.topLeftCorner<3, 3>() * full.points).colwise() +
                                 icp.transform.topRightCorner<3, 1>();
            Indices above;
            above.reserve(static_cast<std::size_t>(moved.cols()));
            for (Eigen::Index i = 0; i < moved.cols(); ++i)
                if (moved(2, i) >= config_.segmentation.ground_z) above.push_back(static_cast<std::uint32_t>(i));
            const Points mapped = select_points(moved, above);
            std::vector<std::uint8_t> visible(static_cast<std::size_t>(mapped.cols()));
            scene->visible(mapped, item.slot, visible);
            item.occlusion_ms = ms_since(t);
            candidate.unoccluded_points = static_cast<std::uint32_t>(std::count(visible.begin(), visible.end(), 1));

            // Scoring (IV-E).
            t = Clock::now();
            candidate.score = score_one_way(*world_grid, mapped, visible).fraction(config_.min_evidence);
            candidate.two_way_score = score_two_way(*clusters[item.slot].grid, mapped, visible).fraction(config_.min_evidence);
            item.scoring_ms = ms_since(t);
            if (candidate.unoccluded_points < config_.min_evidence) candidate.verdict = CandidateVerdict::little_evidence;
            else if (candidate.score < config_.min_score) candidate.verdict = CandidateVerdict::low_score;
            else if (config_.use_two_way_score && candidate.two_way_score < config_.min_two_way_score)
                candidate.verdict = CandidateVerdict::low_two_way_score;
            else candidate.verdict = CandidateVerdict::verified;
        }
    });
    result.timing.verification_ms = ms_since(verification_start);

    // Decision (IV-E): the best verified candidate, else the best rejected one for the record.
    for (CandidateWork& item : work) {
        result.timing.icp_ms += item.icp_ms;
        result.timing.occlusion_ms += item.occlusion_ms;
        result.timing.scoring_ms += item.scoring_ms;
        result.detections[item.slot].candidates.push_back(item.result);
    }
    for (Detection& detection : result.detections) {
        for (std::size_t c = 0; c < detection.candidates.size(); ++c) {
            const Candidate& candidate = detection.candidates[c];
            if (!detection.best) {
                detection.best = c;
                continue;
            }
            const Candidate& best = detection.candidates[*detection.best];
            const bool verified = candidate.verdict == CandidateVerdict::verified;
            const bool best_verified = best.verdict == CandidateVerdict::verified;
            if (verified != best_verified ? verified
                                          : rank_score(candidate, config_.use_two_way_score) >
                                                rank_score(best, config_.use_two_way_score))
                detection.best = c;
        }
        if (const Candidate* best = detection.best_candidate(); best && best->verdict == CandidateVerdict::verified)
            detection.object_class = database_.classes[database_.full_models[best->full_model].class_id];
    }
    result.timing.total_ms = ms_since(start);
    return result;
}

}  // namespace vpod
