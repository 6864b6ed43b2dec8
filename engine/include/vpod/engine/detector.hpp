#pragma once
// The VPOD detector (paper IV): each stage a function over plain data in a header of its own,
// composed by Detector::detect in the order they run:
//   segment    segmentation.hpp   outliers, voxel grid, floor, Euclidean clusters, prefilter;
//   describe   features.hpp       each kept cluster's VFH (normals first) and ESF, by the database's recipe;
//   retrieve   retrieval.hpp      the top-k nearest database entries (full and partial models);
//   align      verification.hpp   centroids together, bearing matched, ICP, tilt and floor tests;
//   occlude    verification.hpp   the full model mapped into the scan, what the scene hides removed;
//   score      verification.hpp   one-way and two-way scores, evidence;
//   decide     decision.hpp       which candidates are verified, and which one gives the class;
//   merge      segmentation.hpp   clusters one above the other, verified together as one more
//                                 cluster beside the rest, replace their parts where they explain more.
//   split      segmentation.hpp   clusters still without a class cut at a tighter tolerance, their
//                                 pieces verified in a second round, reported where one verifies.
//   join       segmentation.hpp   two clusters without a class side by side, verified together in
//                                 that round, reported as one where they verify.
// A stage reads only what the stages before it produced, so a new one (other fragment remedies,
// other scoring) goes between two others without touching them.

#include "vpod/engine/decision.hpp"
#include "vpod/engine/model_database.hpp"
#include "vpod/engine/retrieval.hpp"
#include "vpod/engine/segmentation.hpp"
#include "vpod/engine/verification.hpp"
#include "vpod/kernels/types.hpp"
#include "vpod/kernels/vfh.hpp"

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vpod {

/// The merge stage (DetectorConfig::merge_stacked). A pair replaces its parts when it has a
/// verified candidate that explains more of the scan than each part's own choice does (its
/// two-way score x its points; a part without a verified candidate always yields). A part goes
/// into one merge at most, the best-ranked pair (ranks_before) first.
///
/// Objects found / false furniture over the robustness table's nine rows: 259 / 71 against
/// 254 / 71 held out (office30), the two-way score's cluster TPR at 1.5 m from 45 to 49 % at
/// the same 2.0 % FPR; 273 / 93 against 272 / 93 on the tuning scenes (cluster TPR 47 -> 50 %).
/// Most merges join a round table's foot to a top that is found alone: the object was found
/// already, but its foot is no longer a furniture cluster left unclassified. Requiring the pair
/// to rank before its parts instead (score x two-way score) accepted 3 of office30-tune's 28
/// pairs and changed nothing: a found top alone scores near 1.
struct MergeConfig {
    StackingParams stacking;
    /// Candidates a pair is verified with (>= 1), the nearest of the retrieval's: its parts were
    /// already tried with theirs. With all 12 and two ICP turns (AlignmentConfig::turn_starts)
    /// the nine rows found 263 / 72 held out, but office_05 (4 pairs) takes 148 ms to detect
    /// with all 12 and one turn, 147 ms with 4 and two turns, against 137 ms so (2 threads; 103
    /// without merging; the budget is 150).
    std::uint32_t top_k = 4;
};

/// The split stage (DetectorConfig::split_unclassified): a reported cluster that no candidate
/// verifies, nor any pair it is part of, is clustered again at a tighter tolerance
/// (split_cluster), and its pieces the prefilter keeps are described, retrieved, aligned and
/// scored in a second round, each with the whole cluster left out of the world (its other
/// pieces hide nothing). Where a piece verifies, the pieces are reported instead of the cluster
/// (DetectionResult::replaced keeps it).
///
/// Objects found / false furniture over the robustness table's nine rows: 301 / 82 against
/// 259 / 71 without the stage held out (office30; 1.5 m 59 / 9 against 50 / 9), 327 / 126
/// against 273 / 93 on the tuning scenes. The new false furniture is furniture placed wrong (a
/// desk's piece turned half round or shifted), not clutter: office30's clutter called furniture
/// stays 26.
struct SplitConfig {
    /// The pieces' clustering tolerance (metres), in (0, the segmentation's tolerance). On the
    /// tuning scenes' nine rows: 7 cm 309 / 112, 6 cm 316 / 119, 5 cm 327 / 126, 4 cm 323 / 130.
    float tolerance = 0.05f;
    /// Candidates a piece is verified with (>= 1), the nearest of the retrieval's: 4 found 310 /
    /// 118 there, 8 322 / 122, 12 (all) 327 / 126, at the same time within the runs' noise.
    std::uint32_t top_k = 12;
    /// Also cut the clusters the prefilter finds too large (walls, with furniture standing
    /// against them) and verify the pieces it keeps. Off: on the tuning scenes 328 / 135 against
    /// 327 / 126, and 27 ms more a scan (mean of ten, 2 threads): the scenes' walls stand apart.
    bool too_large = false;
};

/// The join stage (DetectorConfig::join_unclassified): two clusters side by side
/// (neighbouring_cluster_pairs) of which neither has a verified candidate, nor merged, are
/// verified together as one more cluster in the split stage's second round; a pair that
/// verifies is reported as one detection (Detection::merged_clusters), where neither part was
/// split, the best-ranked pair first and each cluster in one pair at most.
///
/// Objects found / false furniture over the robustness table's nine rows: 312 / 85 against
/// 301 / 82 without it held out (office30; most on the Kinect with its own database, 25 -> 31),
/// 343 / 128 against 327 / 126 on the tuning scenes. It costs about 11 ms a scan (mean of ten
/// office30-tune scans, 2 threads), five_people.pcd 335 against 311 ms.
struct JoinConfig {
    /// The largest gap between the two clusters' bounding boxes (metres, >= 0). On the tuning
    /// scenes 0.1 found 332 / 126, 0.2 336 / 127, 0.35 339 / 127, 0.5 343 / 128, 0.8 344 / 131.
    /// Two clusters whose joint box is taller than the database's tallest model (with
    /// AlignmentConfig::max_top_difference) are never joined, as no candidate could meet them:
    /// without that test five_people.pcd's people paired up and its detection took 548 ms.
    float max_gap = 0.5f;
    /// Candidates a pair is verified with (>= 1), the nearest of the retrieval's: 4 found 331 /
    /// 127 at gap 0.2, for 4 ms.
    std::uint32_t top_k = 12;
};

struct DetectorConfig {
    /// Clustering stage (IV-B). Its voxel grid must be the database's (features.hpp): the
    /// Detector refuses another; detector_defaults(database) starts from the right one. The
    /// prefilter lets clusters start up to 0.75 m above the floor (segment_scan's default:
    /// 0.3 m): bottom-cut partial models stand for furniture whose lower part is hidden (a chair
    /// pushed under a table, a table behind a chair shows only its top), and the alignment's
    /// floor-offset test still holds the verified model to the floor.
    ///
    /// Strays are removed by the radius filter (at least 2 other points within 5 cm), not the
    /// statistical one: the paper asks for points "not near any surface", which is the radius
    /// test's definition; on data/office30 it verifies as many pieces (14 vs 13 of 120, no
    /// false positives either way) and costs a tenth (32 vs 300 ms on office_05's 165k points,
    /// one core), where the statistical filter was over half of a whole detect.
    SegmentationConfig segmentation = [] {
        SegmentationConfig config;
        config.statistical_outliers.reset();
        config.radius_outliers = RadiusOutlierParams{0.05f, 2};
        config.prefilter.max_bottom_above_floor = 0.75f;
        return config;
    }();
    RetrievalConfig retrieval;
    VerificationConfig verification;
    /// Tuned on data/office30-tune (library database with its variants, fused retrieval of 12
    /// models, upright ICP from one turn and floor starts, 4 cm score radius, models on a 3 cm
    /// grid), objects found / false furniture over its 30 scans, one-way / two-way thresholds:
    /// 0.6 / 0.75 51 / 9 (the default), 0.5-0.6 / 0.75 the same, 0.6 / 0.7 52 / 10, 0.7 / 0.75
    /// 48 / 8, 0.6 / 0.8 42 / 10, 0.4 / 0.5 58 / 24. (The library without variants, top 8: 0.6 /
    /// 0.7 47 / 8.) Most false furniture there is real furniture of the right class placed more
    /// than 15 cm or 20 deg off.
    DecisionRule decision;
    /// Clusters one above the other (stacked_cluster_pairs: a round table's top and foot cut
    /// apart by the top's shadow) are also described, retrieved, aligned and scored together, as
    /// one more cluster, as the paper (VI) proposes (MergeConfig); nullopt: no merging.
    std::optional<MergeConfig> merge_stacked = MergeConfig{};
    /// Clusters left without a class are cut at a tighter tolerance and their pieces verified
    /// (SplitConfig): a chair standing against a table or a box, joined where they nearly touch.
    /// nullopt: no splitting.
    std::optional<SplitConfig> split_unclassified = SplitConfig{};
    /// Clusters left without a class side by side are verified together (JoinConfig): an object
    /// an occlusion cut apart sideways. nullopt: no joining.
    std::optional<JoinConfig> join_unclassified = JoinConfig{};
    /// Also report the clusters the prefilter drops, with their verdict and VFH but no
    /// candidates: what an evaluation of VFH without the prefilter needs.
    bool report_prefiltered = false;
    /// Worker threads of one detect call: 0 runs in the caller's oneTBB arena (all cores, unless
    /// the caller runs it inside an arena of its own); N > 0 in an arena of N threads (at most
    /// kMaxDetectorThreads), so that a perception stack can leave cores to its other nodes. The
    /// result is the same for any N.
    std::size_t threads = 0;
};

inline constexpr std::size_t kMaxDetectorThreads = 1024;

/// The defaults, with the segmentation's voxel grid set to the database's feature recipe.
DetectorConfig detector_defaults(const ModelDatabase& database);

/// Throws std::invalid_argument naming the first bad value (top_k 0, negative or NaN
/// thresholds, radius <= 0, ...).
void validate_detector_config(const DetectorConfig& config);

/// The frame the scan's points are in. world: z up, floor at z = 0 (vpod's scanner, `vpod
/// acquire`). camera: the sensor's optical frame (z forward, y down, x right), as PCL's real
/// scans are; sensor_pose then places the camera in the world.
enum class CloudFrame { world, camera };

/// One cluster that passed the prefilter (or any cluster, with report_prefiltered), or a pair of
/// clusters verified as one object (merged_clusters).
struct Detection {
    /// 1 + the cluster's place in the segmentation's list (largest first), as `vpod segment`
    /// numbers them; clusters the prefilter drops take their ids too, so ids may skip.
    std::uint32_t cluster = 0;
    /// Columns of the input scan that ended up in the cluster, ascending (a 1 cm voxel's
    /// centroid in the cluster brings every input point of that voxel).
    Indices points;
    Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  ///< of the segmented points, world frame
    /// Kept, unless report_prefiltered reports a dropped cluster (which has no candidates).
    PrefilterVerdict prefilter = PrefilterVerdict::Kept;
    /// The cluster's VFH; nullopt for a cluster too sparse for normals (fewer valid normals than
    /// the database's min_points).
    std::optional<VfhHistogram> vfh;
    /// Its ESF; nullopt for fewer points than min_points. With the VFH, the retrieval's query.
    std::optional<EsfHistogram> esf;
    /// The class of the chosen candidate; nullopt when no candidate was verified.
    std::optional<std::string> object_class;
    /// Index into `candidates` of the chosen verified candidate, or when none was verified the
    /// best rejected one; nullopt when the cluster had no candidate (no VFH within the distance
    /// threshold, or a cluster too sparse for normals).
    std::optional<std::size_t> best;
    /// Every candidate tried, by ascending retrieval distance.
    std::vector<Candidate> candidates;
    /// The ids of the other clusters this detection took in (DetectorConfig::merge_stacked):
    /// its points, centroid, descriptors and candidates are then those of all of them together,
    /// and they are not reported on their own. Empty for a cluster alone.
    std::vector<std::uint32_t> merged_clusters;
    /// For a piece of a split cluster (DetectorConfig::split_unclassified), the id of the cluster
    /// it was cut from, which is then not reported; a piece's own id follows every cluster's of
    /// the segmentation. nullopt for a cluster as segmented.
    std::optional<std::uint32_t> split_from;

    const Candidate* best_candidate() const { return best ? &candidates[*best] : nullptr; }
};

/// Wall-clock milliseconds per stage of one detect call. The world (occlusion BVH and radius
/// grid) is built while features (describe and retrieve) are computed and then the candidates
/// aligned, so its time overlaps both; verification runs from the end of retrieval to the last
/// score (alignment, any wait for the world, occlusion and scoring). icp/occlusion/scoring are
/// summed over all candidates and threads. The split stage's second round adds to features and
/// verification; split_ms is its own wall clock.
struct DetectionTimings {
    double segmentation_ms = 0;
    double features_ms = 0;
    double world_ms = 0;
    double verification_ms = 0;
    double icp_ms = 0;
    double occlusion_ms = 0;
    double scoring_ms = 0;
    double split_ms = 0;
    double total_ms = 0;
};

struct DetectionResult {
    /// One per reported cluster (or merged pair, Detection::merged_clusters), ascending cluster id.
    std::vector<Detection> detections;
    /// What the merge and split stages replaced, as it would be reported without them: the
    /// reported parts of each merged pair and each split cluster, with their candidates,
    /// ascending cluster id. An evaluation's plain clustering is these and the detections that
    /// neither merged nor were cut.
    std::vector<Detection> replaced;
    std::size_t clusters_found = 0;     ///< before the prefilter
    std::size_t segmented_points = 0;   ///< points left after outlier, voxel and floor removal
    std::size_t far_points = 0;         ///< input points beyond kMaxCoordinate, dropped as invalid
    DetectionTimings timing;
};

/// A detector over one database. detect() is const and keeps no state between calls: one
/// Detector serves any number of threads at once. The database is owned (moved in).
class Detector {
public:
    /// Throws std::invalid_argument for an empty database, one whose VFH rows are not its
    /// entries, a bad config value (validate_detector_config), or a config whose segmentation
    /// does not downsample on the database's voxel grid (cluster VFHs would not compare with
    /// the models').
    Detector(ModelDatabase database, DetectorConfig config);
    /// With detector_defaults(database).
    explicit Detector(ModelDatabase database);
    ~Detector();
    Detector(Detector&&) noexcept;
    Detector& operator=(Detector&&) noexcept;

    /// Detects in one scan (NaN columns are skipped). sensor_pose maps the sensor frame to the
    /// world; in CloudFrame::world only its translation (the viewpoint) is used, in
    /// CloudFrame::camera the points are first mapped to the world by it and the camera axes.
    /// An empty or all-NaN scan, or one without clusters, gives no detections. Candidates are
    /// verified in parallel (oneTBB); the result, timings aside, is the same on any thread
    /// count. Throws std::invalid_argument for a non-finite or non-rigid sensor pose.
    DetectionResult detect(const Points& scan, const Eigen::Isometry3f& sensor_pose,
                           CloudFrame frame = CloudFrame::world) const;

    const ModelDatabase& database() const noexcept { return database_; }
    const DetectorConfig& config() const noexcept { return config_; }
    /// The retrieve stage's index over the database (config().retrieval).
    const RetrievalIndex& retrieval() const noexcept { return *retrieval_; }

private:
    void start();  ///< the constructors' checks
    DetectionResult detect_in_arena(const Points& scan, const Eigen::Isometry3f& sensor_pose, CloudFrame frame) const;

    ModelDatabase database_;
    DetectorConfig config_;
    std::optional<RetrievalIndex> retrieval_;  ///< built once the config has been checked
    std::vector<Points> verification_models_;  ///< verification_models(database_, config_.verification)
    /// The tallest full model's height above the floor: two clusters side by side whose joint box
    /// is taller (with the alignment's max_top_difference) are not joined.
    float tallest_model_ = 0;
    struct Arena;
    std::unique_ptr<Arena> arena_;  ///< a oneTBB arena of config_.threads, when that is > 0
};

/// The rotation from the camera's optical axes (z forward, y down, x right) to a z-up sensor
/// frame looking along +x: camera x -> -y, y -> -z, z -> +x.
Eigen::Matrix3f camera_to_sensor_rotation();

/// The scan's points in the world frame, as detect() sees them: camera-frame points mapped by
/// the sensor pose and the camera axes (NaN columns stay NaN), world-frame points as they are.
Points points_in_world(const Points& scan, const Eigen::Isometry3f& sensor_pose, CloudFrame frame);

}  // namespace vpod
