#pragma once
// The verify stages (paper IV-C to IV-E), one candidate at a time: align the matched model to
// its cluster, map the full model into the scan, remove what the scene hides from the sensor,
// and measure how well the rest agrees with what the sensor saw. What a candidate gets here is
// evidence; whether that is enough is the decision's (decision.hpp).
//
// The world is the segmented scan (outliers removed, downsampled, floor removed), and the mapped
// model loses its points below the segmentation's floor height likewise, so that the model is
// compared with what the segmentation would have left of it.

#include "vpod/engine/decision.hpp"
#include "vpod/engine/model_database.hpp"
#include "vpod/engine/segmentation.hpp"
#include "vpod/kernels/icp.hpp"
#include "vpod/kernels/occlusion.hpp"
#include "vpod/kernels/scoring.hpp"
#include "vpod/kernels/types.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace vpod {

inline constexpr std::uint32_t kMaxTurnStarts = 8;

struct AlignmentConfig {
    /// ICP from the centroid alignment, point to plane (the cluster's normals within
    /// target_normal_radius, turns about the pairs' centroid): on point-to-point pairs a partial
    /// view creeps, and 153 of office_05's 202 alignments still moved at the 20th update; along
    /// the normals 8 settle it, and ICP's summed time on office_05 falls from 42-46 to 22-27 ms
    /// (2 threads). Objects found / false furniture against point to point at 20 updates: 56 / 10
    /// against 51 / 9 on office30-tune, 262 / 91 against 253 / 85 over the robustness table's nine
    /// rows on the tuning scenes (6 updates 259 / 92, 10 updates 259 / 95; a point-to-point
    /// weight of 0.02 or 0.1 beside the planes 253 / 95, 251 / 97; point to point at 12 updates
    /// 45 / 12 on office30-tune alone). Turned about the origin, as PCL's step is, 356 of the
    /// 2,676 candidates of office30-tune lost their pairs (icp_failed; 2 point to point).
    /// 400 source points, 100 in the coarse phase (IcpParams: 1,000 and 250): ICP is most of the
    /// verification time of an office scan, and office30's verified pieces are the same as with
    /// 1,000 points. Upright motion (a turn about z and a shift): with free rotations 325 of the
    /// 727 right-class candidates on office30-tune came out tilted past max_tilt_deg, pulled over
    /// by a partial view's one-sided pairs; upright, none can tilt, and 33 objects are found
    /// instead of 30 at the same false furniture. Planar motion (no vertical shift either) found
    /// 18: the library's furniture is not the scenes' height, and the shift lets a model's top
    /// meet the scan's.
    IcpParams icp = [] {
        IcpParams params;
        params.max_source_points = 400;
        params.coarse_source_points = 100;
        params.max_iterations = 8;
        params.motion = IcpMotion::upright;
        params.metric = IcpMetric::point_to_plane;
        return params;
    }();
    /// The cluster's normals for point-to-plane ICP, from its own points within this radius
    /// (metres, > 0; unused point to point). 5 cm, not the descriptors' 3 cm: ICP wants the
    /// surface's direction over a correspondence's reach, not its detail. Over the nine tuning
    /// rows 4 cm found 255 objects with 92 false furniture, 6 cm 251 / 96.
    float target_normal_radius = 0.05f;
    /// ICP starts from this many turns of the bearing-matched model about its vertical, evenly
    /// spaced (1: the bearing alone; 2: also turned by 180 deg), in [1, kMaxTurnStarts]; every
    /// start runs ICP's coarse phase and the one that pairs most points is refined (align_icp's
    /// starts). A chair seen from the front and one seen from behind give like descriptors, and
    /// so do a desk's two long sides: the retrieved view may be the far side's, which the bearing
    /// turns the wrong way round.
    std::uint32_t turn_starts = 1;
    /// Each turn also starts from the model's own height (its floor on the scan's) when the
    /// centroids' heights differ by more than max_floor_offset, which the floor test would reject:
    /// a view of a whole chair matched to a cluster whose lower part is hidden, or the reverse.
    ///
    /// One turn (the default): over the robustness table's nine rows 2 turns find 280 objects
    /// with 88 false furniture against 272 / 93 on the tuning scenes (3 turns 281 / 89, 4 turns
    /// 274 / 89), but held out (office30) only 256 / 72 against 254 / 71, and the second start
    /// costs office_05's detection 13 ms of ICP (2 threads), which merging stacked clusters
    /// (DetectorConfig::merge_stacked) spends better. With point-to-point ICP at 20 updates
    /// (office30-tune: 53 / 7 against 51 / 9) 2 turns took detect 1.1 x as long. Before that
    /// (library without variants, top 8), objects found / false furniture: 1 start
    /// 44 / 10; 2 turns 46 / 8; 2 turns with floor starts 47 / 8; 4 turns 48 / 10
    /// at 4 x ICP's time; 8 turns 47 / 11. Floor starts at every height instead of only past the
    /// floor test: the same 47 / 8 at 1.2 x the time. A race cut to 1-3 coarse updates per
    /// start before the best goes on: 46-47 / 5-8 on the tuning set, 7-14 objects fewer held out.
    bool floor_starts = true;
    /// A result whose rotation tips the model's up axis further than this is rejected
    /// (degrees, in [0, 180]): furniture stands upright.
    double max_tilt_deg = 10;
    /// Models are acquired standing on the floor, and so is furniture in a scan: a result that
    /// moves the model up or down by more than this (metres, >= 0; measured at the matched
    /// model's centroid) is rejected. Without it a chair-back model fits a board standing on
    /// the floor with the rest of the chair sunk below it, out of sight.
    float max_floor_offset = 0.10f;
    /// A candidate whose entry's top and the cluster's top differ by more than this (metres,
    /// >= 0; infinity: never) is rejected as off_floor before ICP, its floor_offset the tops'
    /// difference: standing on the floor the model cannot meet the cluster. Furniture is seen
    /// from above, so a cluster keeps its object's top, and every cut keeps its view's. Such
    /// candidates are most of those ICP would reject: on office30-tune objects found / false
    /// furniture stay 47 / 8 (and the same over the threshold grid) at 0.3 m, against 45 / 7
    /// at 0.2 m, while ICP's time on office_05 falls from 76 to 43 ms (summed, 2 threads).
    float max_top_difference = 0.30f;
};

struct VerificationConfig {
    AlignmentConfig alignment;
    /// The cone and gap of the line-of-sight test (IV-D).
    OcclusionParams occlusion;
    /// A model point matches when a scan point lies within this radius (metres, > 0), and a
    /// cluster point is explained when an unoccluded model point does (IV-E). 4 cm, not the
    /// sensor's 1-2 cm of noise: furniture is not its model, and a chair 3 cm wider or lower
    /// than the library's matched nowhere near as well as it is; with the decision's thresholds
    /// raised to match (decision.hpp) office30-tune finds 44 objects with 10 false furniture
    /// instead of 41 and 10, and the held-out office30 35 with 6 instead of 30 with 10.
    float score_radius = 0.04f;
    /// A cluster whose points lie far apart is scored within a wider radius: max(score_radius,
    /// this x the cluster's median_spacing), rounded up to 5 mm and at most 3 x score_radius
    /// (>= 0, finite; 0: score_radius for every cluster). A laser of 1 deg steps samples a seat
    /// 3 m away in rows 5 cm apart, and more along a surface seen at a slant, so a dense
    /// model's points between the rows have no scan point within 4 cm and the right model
    /// scores low (the sparse-360 row with the default database: one-way scores 0.40-0.67 at
    /// the right pose). A dense scan's clusters lie about 1 cm apart on the 1 cm voxel grid and
    /// keep 4 cm. Objects found / false furniture over the robustness table's nine rows on the
    /// tuning scenes: 1.5 272 / 93, 0 262 / 91, 1.0 263 / 91, 2.0 274 / 98; every gain on the
    /// sparse laser's two rows (default database 6 / 5 -> 12 / 5, its own 20 / 11 -> 24 / 13);
    /// held out (office30) 254 / 71 against 251 / 70, again only there (4 / 6 -> 6 / 6, 15 / 9 ->
    /// 16 / 10).
    float score_radius_per_spacing = 1.5f;
    /// Occlusion and scoring see each full model on a voxel grid of this edge (metres, >= 0; 0:
    /// the points as stored), built once per detector (verification_models). Their cost follows
    /// the model's points, and a grid finer than score_radius leaves every surface point of the
    /// model within reach of one kept. On office30-tune, objects found / false furniture at 3 cm
    /// against the stored 1 cm: 51 / 9 against 53 / 8 (the defaults), 61 / 6 against 61 / 8 (top
    /// 32, repeated models), 44 / 8 against 47 / 8 (library without variants, top 8); at top 32
    /// occlusion and scoring take 54 ms instead of 99 (summed, office_05, 2 threads). 2 cm:
    /// 60 / 8 there, 4 cm 53 / 8.
    /// The evidence count (DecisionRule::min_evidence) counts these points.
    float model_leaf = 0.03f;
};

/// Throws std::invalid_argument naming the bad value.
void validate_verification_config(const VerificationConfig& config);

/// What alignment and the two-way score need of one scan, built once per scan and cheap (a
/// few milliseconds): for each cluster that will be verified its points (the two-way score's
/// queries), centroid and ICP index. Const members are thread-safe.
class ScanClusters {
public:
    /// `world`: the segmented scan; `clusters`: index lists into it, with their `centroids`
    /// (SegmentedCluster's); `verified[c]`: whether cluster c will have candidates (others get no
    /// per-cluster structures); `alignment`: the ICP the clusters will be aligned with (point to
    /// plane needs their normals, estimated here). Throws std::invalid_argument for spans of
    /// different sizes, an index out of range or a bad normal radius.
    ScanClusters(const Points& world, std::span<const Indices> clusters, std::span<const Eigen::Vector3f> centroids,
                 std::span<const std::uint8_t> verified, const Eigen::Vector3f& viewpoint,
                 const AlignmentConfig& alignment);
    ~ScanClusters();
    ScanClusters(ScanClusters&&) noexcept;
    ScanClusters& operator=(ScanClusters&&) noexcept;

private:
    friend struct ScanClustersAccess;
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// The clusters (places in the world's list) that one more unit of verification leaves out of the
/// occluders: both parts of a merged pair, or the cluster a piece was cut from (split_cluster),
/// whose other pieces then hide nothing of the piece's models.
using ClusterGroup = std::vector<std::uint32_t>;

/// What occlusion and the one-way score need of one scan: the occlusion scene of the world and a
/// radius grid of it. The scene is an Embree BVH over every segmented point, about 60 ms on one
/// core for an office scan: the detector builds it while it retrieves and aligns, which need
/// none of it. Const members are thread-safe.
class VerificationWorld {
public:
    /// `world`: the segmented scan; `clusters`: index lists into it (disjoint), each left out of
    /// the world when one of its own candidates is tested, as the paper does; `verified[c]`:
    /// whether cluster c will have candidates (only those get a score radius of their own);
    /// `groups[j]`: the clusters left out for cluster clusters.size() + j, verified beside them
    /// (ClusterGroup), scored within a radius from all their points; `floor_z`: mapped model
    /// points below it are dropped. Throws std::invalid_argument as OcclusionScene, RadiusGrid
    /// and validate_verification_config do, for a `verified` of another size than `clusters`,
    /// and for a group that is empty, repeats a cluster or names one out of range.
    VerificationWorld(const Points& world, std::span<const Indices> clusters, std::span<const std::uint8_t> verified,
                      std::span<const ClusterGroup> groups, const Eigen::Vector3f& viewpoint, float floor_z,
                      const VerificationConfig& config);
    /// The radius cluster (or group) c's candidates are scored within
    /// (VerificationConfig::score_radius_per_spacing).
    float score_radius(std::size_t c) const;
    ~VerificationWorld();
    VerificationWorld(VerificationWorld&&) noexcept;
    VerificationWorld& operator=(VerificationWorld&&) noexcept;

private:
    friend struct VerificationWorldAccess;
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// The alignment of one candidate (IV-C).
struct Alignment {
    /// Full model points (as stored in the database) -> world.
    Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();
    double tilt_deg = 0;
    /// Vertical move of the matched model's centroid (metres); for a candidate rejected before
    /// ICP (max_top_difference), the cluster's top less the entry's, and the pose is identity.
    float floor_offset = 0;
    AlignmentVerdict verdict = AlignmentVerdict::icp_failed;
};

/// The matched entry is turned about the vertical through its centroid by the difference of
/// the bearings under which the model and the cluster were seen (so the cluster is seen from
/// the side the model was), its centroid moved onto the cluster's, and refined by ICP onto the
/// cluster's points from that turn and config.turn_starts - 1 more about the same vertical;
/// then the tilt and floor-offset limits are applied. Tops further apart than
/// config.max_top_difference are rejected first, without ICP. Cluster c must be one `clusters`
/// verifies, and turn_starts in [1, kMaxTurnStarts] (std::invalid_argument otherwise).
Alignment align_candidate(const ModelDatabase& database, std::uint32_t entry, const ScanClusters& clusters,
                          std::size_t c, const AlignmentConfig& config);

/// The full model mapped into the scan, less its points below the floor height, and which of
/// them the sensor could see (IV-D) with cluster c (all of a group's) left out of
/// the world.
struct VisibleModel {
    Points points;
    std::vector<std::uint8_t> visible;
    std::uint32_t visible_count = 0;
};

VisibleModel occlude_model(const Points& full_model, const Eigen::Matrix4f& pose, const VerificationWorld& world,
                           std::size_t c);

/// The one-way score, the two-way score against cluster c (one `clusters` verifies), and the
/// evidence count (IV-E).
struct Scores {
    double score = 0;
    double two_way_score = 0;
    std::uint32_t unoccluded_points = 0;
};

Scores score_model(const VisibleModel& model, const VerificationWorld& world, const ScanClusters& clusters,
                   std::size_t c);

/// Wall-clock milliseconds of one candidate's stages.
struct VerificationTimes {
    double alignment_ms = 0;
    double occlusion_ms = 0;
    double scoring_ms = 0;
};

/// A candidate as verification leaves it: the entry it came from, its alignment and evidence.
struct Candidate : CandidateEvidence {
    std::uint32_t entry = 0;       ///< ModelDatabase::entries index (full or partial model)
    std::uint32_t full_model = 0;  ///< ModelDatabase::full_models index
    /// Full model points (as stored in the database) -> world: the rigid alignment.
    Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();
    double tilt_deg = 0;
    float floor_offset = 0;
    /// judge() under the detector's rule.
    CandidateVerdict verdict = CandidateVerdict::icp_failed;
};

/// The retrieved `match` on cluster c as align_candidate leaves it: its pose and alignment
/// verdict, no evidence yet.
Candidate align_match(const ModelDatabase& database, const Match& match, const ScanClusters& clusters, std::size_t c,
                      const AlignmentConfig& config, VerificationTimes* times = nullptr);

/// The database's full models as occlusion and scoring see them: each on a voxel grid of
/// config.model_leaf (as stored when 0), in full-model order. Parallel; the same on any threads.
std::vector<Points> verification_models(const ModelDatabase& database, const VerificationConfig& config);

/// When `candidate` (of cluster c) is aligned, occlude_model and score_model give it its
/// evidence, from models[candidate.full_model] (verification_models); otherwise it is left as it
/// is. The verdict is left to the caller's rule. Throws std::out_of_range for a full model that
/// `models` lacks.
void gather_evidence(Candidate& candidate, std::span<const Points> models, const VerificationWorld& world,
                     const ScanClusters& clusters, std::size_t c, VerificationTimes* times = nullptr);

}  // namespace vpod
