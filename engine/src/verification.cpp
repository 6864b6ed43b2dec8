#include "vpod/engine/verification.hpp"

#include "vpod/kernels/normals.hpp"
#include "vpod/kernels/voxel_grid.hpp"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// The largest finite z of `points` (with `columns`, of those columns alone); -infinity for none.
float highest_z(const Points& points, const Indices* columns = nullptr) {
    float top = -std::numeric_limits<float>::infinity();
    const auto take = [&](Eigen::Index i) {
        if (std::isfinite(points(2, i))) top = std::max(top, points(2, i));
    };
    if (columns)
        for (const std::uint32_t i : *columns) take(i);
    else
        for (Eigen::Index i = 0; i < points.cols(); ++i) take(i);
    return top;
}

}  // namespace

struct ScanClusters::Impl {
    struct Cluster {
        Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
        Points points;
        float top = 0;  ///< the highest z of its points
        std::unique_ptr<PointIndex> icp_target;
    };

    Eigen::Vector3f viewpoint;
    std::vector<Cluster> clusters;

    const Cluster& verified(std::size_t c) const {
        if (c >= clusters.size() || !clusters[c].icp_target)
            throw std::invalid_argument("ScanClusters: cluster " + std::to_string(c) + " is not verified");
        return clusters[c];
    }
};

struct ScanClustersAccess {
    static const auto& of(const ScanClusters& clusters) { return *clusters.impl_; }
};

namespace {

/// Cluster radii are rounded up to this, so that a sparse scan's clusters share a few world grids.
constexpr float kRadiusStep = 0.005f;
constexpr float kMaxRadiusFactor = 3;

/// The score radius of each verified cluster (VerificationConfig::score_radius_per_spacing),
/// then of each group (from all its clusters' points; a group of one cluster takes its own);
/// score_radius for the others.
std::vector<float> cluster_score_radii(const Points& world, std::span<const Indices> clusters,
                                       std::span<const std::uint8_t> verified, std::span<const ClusterGroup> groups,
                                       const VerificationConfig& config) {
    std::vector<float> radii(clusters.size() + groups.size(), config.score_radius);
    if (config.score_radius_per_spacing == 0) return radii;
    const auto radius_of = [&](const Indices& points) {
        const float wanted = config.score_radius_per_spacing * median_spacing(world, &points);
        return wanted > config.score_radius
                   ? std::min(kMaxRadiusFactor * config.score_radius, kRadiusStep * std::ceil(wanted / kRadiusStep))
                   : config.score_radius;
    };
    // A cluster's own radius, once, for itself when verified and for every group of it alone (the
    // pieces of a wall).
    std::vector<std::uint8_t> alone(verified.begin(), verified.end());
    for (const ClusterGroup& group : groups)
        if (group.size() == 1) alone[group.front()] = 1;
    std::vector<float> own(clusters.size(), config.score_radius);
    tbb::parallel_for(std::size_t{0}, clusters.size(), [&](std::size_t c) {
        if (alone[c]) own[c] = radius_of(clusters[c]);
        if (verified[c]) radii[c] = own[c];
    });
    tbb::parallel_for(std::size_t{0}, groups.size(), [&](std::size_t j) {
        const ClusterGroup& group = groups[j];
        if (group.size() == 1) {
            radii[clusters.size() + j] = own[group.front()];
            return;
        }
        Indices joined;
        for (const std::uint32_t c : group) joined = joined_indices(joined, clusters[c]);
        radii[clusters.size() + j] = radius_of(joined);
    });
    return radii;
}

}  // namespace

struct VerificationWorld::Impl {
    VerificationConfig config;
    float floor_z;
    OcclusionScene occlusion;
    std::vector<ClusterGroup> groups;
    /// Of the clusters, then of the groups.
    std::vector<float> radius_of_cluster;
    /// One radius grid of the world per radius some cluster is scored within, ascending.
    std::vector<std::pair<float, RadiusGrid>> world_grids;

    Impl(const Points& world, std::span<const Indices> clusters, std::span<const std::uint8_t> verified,
         std::span<const ClusterGroup> unit_groups, const Eigen::Vector3f& view, float floor,
         const VerificationConfig& c)
        : config(c),
          floor_z(floor),
          occlusion(world, clusters, view, c.occlusion),
          groups(unit_groups.begin(), unit_groups.end()),
          radius_of_cluster(cluster_score_radii(world, clusters, verified, unit_groups, c)) {
        std::vector<float> radii = radius_of_cluster;
        radii.push_back(c.score_radius);
        std::sort(radii.begin(), radii.end());
        radii.erase(std::unique(radii.begin(), radii.end()), radii.end());
        for (const float radius : radii) world_grids.emplace_back(radius, RadiusGrid(world, radius));
    }

    /// The clusters a candidate of cluster (or group) c leaves out of the occluders; `own` holds
    /// a cluster's.
    std::span<const std::uint32_t> excluded(std::size_t c, std::uint32_t& own) const {
        const std::size_t clusters = occlusion.cluster_count();
        if (c >= clusters) return groups.at(c - clusters);
        own = static_cast<std::uint32_t>(c);
        return {&own, 1};
    }

    const RadiusGrid& world_grid(std::size_t c) const {
        return std::lower_bound(world_grids.begin(), world_grids.end(), radius_of_cluster.at(c),
                                [](const auto& grid, float radius) { return grid.first < radius; })
            ->second;
    }
};

struct VerificationWorldAccess {
    static const auto& of(const VerificationWorld& world) { return *world.impl_; }
};

void validate_verification_config(const VerificationConfig& c) {
    const auto fail = [](const std::string& what) { throw std::invalid_argument("verification: " + what); };
    if (!(c.alignment.max_tilt_deg >= 0 && c.alignment.max_tilt_deg <= 180)) fail("max_tilt_deg must be in [0, 180]");
    if (!(c.alignment.max_floor_offset >= 0)) fail("max_floor_offset must be >= 0");
    if (!(c.alignment.max_top_difference >= 0)) fail("max_top_difference must be >= 0");
    if (!(c.alignment.icp.max_correspondence_distance > 0) || !std::isfinite(c.alignment.icp.max_correspondence_distance))
        fail("the ICP correspondence distance must be finite and > 0");
    if (c.alignment.icp.coarse_source_points < 3) fail("the ICP coarse phase needs at least 3 points");
    if (!(c.alignment.target_normal_radius > 0) || !std::isfinite(c.alignment.target_normal_radius))
        fail("target_normal_radius must be finite and > 0");
    if (!(c.alignment.icp.point_to_point_weight >= 0) || !std::isfinite(c.alignment.icp.point_to_point_weight))
        fail("the ICP point_to_point_weight must be finite and >= 0");
    if (c.alignment.turn_starts < 1 || c.alignment.turn_starts > kMaxTurnStarts)
        fail("turn_starts must be in [1, " + std::to_string(kMaxTurnStarts) + "]");
    if (!(c.score_radius > 0) || !std::isfinite(c.score_radius)) fail("score_radius must be finite and > 0");
    if (!(c.score_radius_per_spacing >= 0) || !std::isfinite(c.score_radius_per_spacing))
        fail("score_radius_per_spacing must be finite and >= 0");
    if (!(c.model_leaf >= 0) || !std::isfinite(c.model_leaf)) fail("model_leaf must be finite and >= 0");
    if (!(c.occlusion.cone_half_angle_deg > 0 && c.occlusion.cone_half_angle_deg <= 10))
        fail("the occlusion cone half-angle must be in (0, 10] degrees");
    if (!(c.occlusion.min_gap >= 0) || !std::isfinite(c.occlusion.min_gap)) fail("the occlusion gap must be finite and >= 0");
}

ScanClusters::ScanClusters(const Points& world, std::span<const Indices> clusters,
                           std::span<const Eigen::Vector3f> centroids, std::span<const std::uint8_t> verified,
                           const Eigen::Vector3f& viewpoint, const AlignmentConfig& alignment)
    : impl_(std::make_unique<Impl>()) {
    if (verified.size() != clusters.size() || centroids.size() != clusters.size())
        throw std::invalid_argument("ScanClusters: one centroid and one verified flag per cluster are needed");
    for (std::size_t c = 0; c < clusters.size(); ++c)
        for (const std::uint32_t i : clusters[c])
            if (i >= world.cols())
                throw std::invalid_argument("ScanClusters: cluster " + std::to_string(c) + " has index " +
                                            std::to_string(i) + " out of range");
    const bool normals = alignment.icp.metric == IcpMetric::point_to_plane;
    if (normals && !(alignment.target_normal_radius > 0 && std::isfinite(alignment.target_normal_radius)))
        throw std::invalid_argument("ScanClusters: target_normal_radius must be finite and > 0");
    impl_->viewpoint = viewpoint;
    impl_->clusters.resize(clusters.size());
    tbb::parallel_for(std::size_t{0}, clusters.size(), [&](std::size_t c) {
        Impl::Cluster& cluster = impl_->clusters[c];
        cluster.centroid = centroids[c];
        if (!verified[c]) return;
        cluster.points = select_points(world, clusters[c]);
        cluster.top = highest_z(cluster.points);
        cluster.icp_target =
            normals ? std::make_unique<PointIndex>(
                          cluster.points,
                          estimate_normals(cluster.points, NormalParams{0, alignment.target_normal_radius, viewpoint}).normals)
                    : std::make_unique<PointIndex>(cluster.points);
    });
}

ScanClusters::~ScanClusters() = default;
ScanClusters::ScanClusters(ScanClusters&&) noexcept = default;
ScanClusters& ScanClusters::operator=(ScanClusters&&) noexcept = default;

VerificationWorld::VerificationWorld(const Points& world, std::span<const Indices> clusters,
                                     std::span<const std::uint8_t> verified, std::span<const ClusterGroup> groups,
                                     const Eigen::Vector3f& viewpoint, float floor_z, const VerificationConfig& config) {
    validate_verification_config(config);
    if (verified.size() != clusters.size())
        throw std::invalid_argument("VerificationWorld: one verified flag per cluster is needed");
    for (const ClusterGroup& group : groups) {
        ClusterGroup sorted = group;
        std::sort(sorted.begin(), sorted.end());
        if (sorted.empty() || sorted.back() >= clusters.size() ||
            std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
            throw std::invalid_argument("VerificationWorld: a group must name one or more different clusters");
    }
    impl_ = std::make_unique<Impl>(world, clusters, verified, groups, viewpoint, floor_z, config);
}

float VerificationWorld::score_radius(std::size_t c) const { return impl_->radius_of_cluster.at(c); }

VerificationWorld::~VerificationWorld() = default;
VerificationWorld::VerificationWorld(VerificationWorld&&) noexcept = default;
VerificationWorld& VerificationWorld::operator=(VerificationWorld&&) noexcept = default;

Alignment align_candidate(const ModelDatabase& database, std::uint32_t entry_index, const ScanClusters& clusters,
                          std::size_t c, const AlignmentConfig& config) {
    const auto& scan = ScanClustersAccess::of(clusters);
    const auto& cluster = scan.verified(c);
    const ModelEntry& entry = database.entries.at(entry_index);
    const FullModel& full = database.full_models.at(entry.full_model);
    const Indices entry_points = entry.points.indices();

    // Tops too far apart to meet with the model on the floor: rejected without an ICP, and without
    // copying the entry's points (most candidates of a scan end here).
    Alignment alignment;
    const float top_difference = cluster.top - highest_z(full.points, &entry_points);
    if (std::abs(top_difference) > config.max_top_difference) {
        alignment.floor_offset = top_difference;
        alignment.verdict = AlignmentVerdict::off_floor;
        return alignment;
    }
    const Points source = select_points(full.points, entry_points);

    const Eigen::Vector3f model_ray = entry.centroid - full.viewpoint;
    const Eigen::Vector3f cluster_ray = cluster.centroid - scan.viewpoint;
    const float yaw = std::atan2(cluster_ray.y(), cluster_ray.x()) - std::atan2(model_ray.y(), model_ray.x());
    const std::uint32_t turns = config.turn_starts;
    if (turns < 1 || turns > kMaxTurnStarts)
        throw std::invalid_argument("align_candidate: turn_starts must be in [1, " + std::to_string(kMaxTurnStarts) + "]");
    std::array<Eigen::Matrix4f, 2 * kMaxTurnStarts> starts;
    std::uint32_t start_count = 0;
    for (std::uint32_t s = 0; s < turns; ++s) {
        const float turn = yaw + 2 * std::numbers::pi_v<float> * static_cast<float>(s) / static_cast<float>(turns);
        Eigen::Affine3f initial = Eigen::Translation3f(cluster.centroid) *
                                  Eigen::AngleAxisf(turn, Eigen::Vector3f::UnitZ()) * Eigen::Translation3f(-entry.centroid);
        // Planar ICP never changes the height: the model's floor goes on the scan's (both z = 0).
        if (config.icp.motion == IcpMotion::planar) initial.translation().z() = 0;
        starts[start_count++] = initial.matrix();
    }
    // A turn is also tried from the model's own height (its floor on the scan's) where the centroids'
    // heights differ by more than the floor test allows.
    if (config.floor_starts)
        for (std::uint32_t s = 0; s < turns; ++s)
            if (std::abs(starts[s](2, 3)) > config.max_floor_offset) {
                starts[start_count] = starts[s];
                starts[start_count++](2, 3) = 0;
            }
    const IcpResult icp =
        align_icp(source, *cluster.icp_target, std::span<const Eigen::Matrix4f>(starts.data(), start_count), config.icp);

    alignment.pose = icp.transform;
    alignment.tilt_deg = tilt_from_upright_deg(icp.transform.topLeftCorner<3, 3>());
    if (icp.correspondences < 3) return alignment;  // icp_failed
    alignment.floor_offset =
        (icp.transform.topLeftCorner<3, 3>() * entry.centroid).z() + icp.transform(2, 3) - entry.centroid.z();
    if (alignment.tilt_deg > config.max_tilt_deg) alignment.verdict = AlignmentVerdict::tilted;
    else if (std::abs(alignment.floor_offset) > config.max_floor_offset) alignment.verdict = AlignmentVerdict::off_floor;
    else alignment.verdict = AlignmentVerdict::aligned;
    return alignment;
}

VisibleModel occlude_model(const Points& full_model, const Eigen::Matrix4f& pose, const VerificationWorld& world,
                           std::size_t c) {
    const auto& w = VerificationWorldAccess::of(world);
    const Points moved = (pose.topLeftCorner<3, 3>() * full_model).colwise() + pose.topRightCorner<3, 1>();
    Indices above;
    above.reserve(static_cast<std::size_t>(moved.cols()));
    for (Eigen::Index i = 0; i < moved.cols(); ++i)
        if (moved(2, i) >= w.floor_z) above.push_back(static_cast<std::uint32_t>(i));
    VisibleModel model;
    model.points = select_points(moved, above);
    model.visible.resize(static_cast<std::size_t>(model.points.cols()));
    std::uint32_t own = 0;
    w.occlusion.visible(model.points, w.excluded(c, own), model.visible);
    model.visible_count = static_cast<std::uint32_t>(std::count(model.visible.begin(), model.visible.end(), 1));
    return model;
}

Scores score_model(const VisibleModel& model, const VerificationWorld& world, const ScanClusters& clusters,
                   std::size_t c) {
    const auto& w = VerificationWorldAccess::of(world);
    const auto& cluster = ScanClustersAccess::of(clusters).verified(c);
    return {score_one_way(w.world_grid(c), model.points, model.visible).fraction(),
            score_two_way(cluster.points, w.radius_of_cluster.at(c), model.points, model.visible).fraction(),
            model.visible_count};
}

Candidate align_match(const ModelDatabase& database, const Match& match, const ScanClusters& clusters, std::size_t c,
                      const AlignmentConfig& config, VerificationTimes* times) {
    Candidate candidate;
    candidate.entry = match.index;
    candidate.full_model = database.entries.at(match.index).full_model;
    candidate.retrieval_distance = match.distance;

    const Clock::time_point t = Clock::now();
    const Alignment alignment = align_candidate(database, match.index, clusters, c, config);
    if (times) times->alignment_ms = ms_since(t);
    candidate.pose = alignment.pose;
    candidate.tilt_deg = alignment.tilt_deg;
    candidate.floor_offset = alignment.floor_offset;
    candidate.alignment = alignment.verdict;
    return candidate;
}

std::vector<Points> verification_models(const ModelDatabase& database, const VerificationConfig& config) {
    validate_verification_config(config);
    std::vector<Points> models(database.full_models.size());
    tbb::parallel_for(std::size_t{0}, models.size(), [&](std::size_t m) {
        const Points& stored = database.full_models[m].points;
        models[m] = config.model_leaf > 0 ? voxel_grid(stored, VoxelGridParams{config.model_leaf, 1}) : stored;
    });
    return models;
}

void gather_evidence(Candidate& candidate, std::span<const Points> models, const VerificationWorld& world,
                     const ScanClusters& clusters, std::size_t c, VerificationTimes* times) {
    if (candidate.alignment != AlignmentVerdict::aligned) return;
    if (candidate.full_model >= models.size())
        throw std::out_of_range("gather_evidence: no verification model " + std::to_string(candidate.full_model));
    Clock::time_point t = Clock::now();
    const VisibleModel model = occlude_model(models[candidate.full_model], candidate.pose, world, c);
    if (times) times->occlusion_ms = ms_since(t);

    t = Clock::now();
    const Scores scores = score_model(model, world, clusters, c);
    if (times) times->scoring_ms = ms_since(t);
    candidate.score = scores.score;
    candidate.two_way_score = scores.two_way_score;
    candidate.unoccluded_points = scores.unoccluded_points;
}

}  // namespace vpod
