#pragma once
// The paper's evaluation (V, Fig. 7): every cluster of a scan scored against its ground truth,
// for five classifiers swept over the retrieval distance threshold (the VFH distance for the
// paper's VFH methods and with --ranking vfh).
//
// Ground truth of a cluster (cluster_truth): the object holding the most of its input points
// (the scan's label field; label 0, the floor, is an object like any other, ties go to the
// lower label). The cluster is furniture, of that object's class, when the object is a chair or
// a table and holds more than half of the cluster's points; otherwise it is non-furniture. A
// cluster that merges a chair and a table (the paper's Fig. 8a) is thus furniture of the class
// that holds most of it, or, when neither does, non-furniture: calling it a chair is then a
// false positive, and neither object has a cluster of its own (the paper's clustering error).
//
// Methods (the class a cluster gets at threshold t; a distance d is within t when d <= t),
// each a configuration of the detector's own stages (MethodConfig): which candidates retrieval
// proposes, whether the prefilter applies, and the decision rule (decision.hpp) that picks one:
//   vfh_full            every cluster: the class of the nearest full-model VFH, if within t;
//   vfh_full_prefilter  the same for the clusters the prefilter keeps (others: no class);
//   vfh_partial         kept clusters: the class of the nearest entry (full or partial model);
//   vpod                kept clusters: of the detector's candidates within t, the one decide()
//                       chooses with the one-way score alone (the paper's scoring);
//   vpod_two_way        the same with the two-way score too (the detector's default).
// A ClusterRecord holds the candidates' evidence, so the ROC of a set of scans is computed from
// their records alone (no rescan, no database), by the same decide() the detector runs.
//
// Rates: TPR = furniture clusters given their class / furniture clusters; FPR = non-furniture
// clusters given any furniture class / non-furniture clusters (0 when a denominator is 0). A
// furniture cluster given the other furniture class is neither. The sweep visits every distance
// at which some cluster's outcome changes, so the curve is exact (no grid whose resolution
// would hide a step), at O(E log E) for E changes, a few per cluster.
//
// Object level (ObjectLevel), what a user of the detector sees, for vpod and vpod_two_way at the
// detector's operating point (every candidate the detector kept, no threshold): a detection is
// a kept cluster whose decision is a chair or a table, placed by the chosen candidate's object
// pose. It matches a chair or table of its class when it is within kFoundPositionM (3-D) and
// kFoundYawDeg of yaw, modulo the object's symmetry (pose_found), and belongs to the nearest
// seen object (points in some cluster) it matches, ties to the lower label. An object is found
// when some detection belongs to it: the first in cluster order finds it, the others are
// duplicates. Every detection but those that find an object is false furniture: a duplicate, or
// one that matches no object, judged by its cluster's truth: not furniture (clutter, a wall, the
// floor, a merged chair and table), the wrong class, or the right class with the pose off.
// Recall = objects found / objects seen; the chairs and tables never seen are in the total.
//
// Candidate recall (CandidateRecall), retrieval measured on its own: a furniture cluster's
// class_rank is the 1-based place, in the detector's retrieval (its ranking, pool and distance
// limit, kRankDepth deep), of the first database entry of the cluster's class. recall@k = kept
// furniture clusters whose class_rank <= k / kept furniture clusters, overall and by the truth
// object's type. The prefilter's drops are left out (the detector retrieves for none of them); a
// kept cluster without a VFH is in the total and counted apart (no_descriptor): the fused ranking
// still ranks it by its ESF, the paper's VFH ranking misses it at every k.

#include "vpod/engine/decision.hpp"
#include "vpod/engine/detector.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vpod {

/// "chair" and "table": the classes whose clusters count as furniture.
bool is_furniture_class(std::string_view object_class);

/// An object's place on the floor: position (world, metres) and heading (the object frame's +x,
/// radians from the world's +x about z). Furniture stands upright, so this is its whole pose.
struct FloorPose {
    Eigen::Vector3f position = Eigen::Vector3f::Zero();
    float yaw_rad = 0;
};

/// The floor pose of an upright object frame -> world transform.
FloorPose floor_pose(const Eigen::Isometry3f& object_to_world);

/// One object of a scan's ground truth.
struct TruthObject {
    std::uint32_t label = 0;   ///< its label in the scan (1, 2, ...; 0 is the floor)
    std::string object_class;  ///< "chair", "table", "other"
    FloorPose pose;
    /// Turning it by 360 deg / symmetry maps it onto itself: 1 (a chair), 2 (a rectangular
    /// table), 0 for any angle (a round table or stool): yaw errors are taken modulo this.
    int symmetry = 1;
    /// What it is, for the per-type counts: the builtin type ("office_chair") or the mesh file's
    /// name without its extension; "" when unknown.
    std::string type{};
};

struct ClusterTruth {
    std::uint32_t object = 0;  ///< label of the object holding the most points
    double share = 0;          ///< its fraction of the cluster's points
    /// The object's class when the cluster is furniture (rule above); nullopt: non-furniture.
    std::optional<std::string> furniture_class;
    /// The object's TruthObject::type; "" when it is not among the objects (the floor).
    std::string object_type{};
};

/// The rule above. `labels` is the scan's label field, `points` the cluster's input indices
/// (each < labels.size()), `objects` the ground truth (any order). An empty cluster, or a
/// majority label not among the objects (the floor), is non-furniture. Throws
/// std::invalid_argument for an index past `labels`.
ClusterTruth cluster_truth(std::span<const std::uint32_t> points, std::span<const std::uint32_t> labels,
                           std::span<const TruthObject> objects);

/// What giving a cluster a class (or none) amounts to against its truth.
enum class ClusterOutcome : std::uint8_t {
    true_positive,   ///< furniture given its class
    wrong_class,     ///< furniture given the other furniture class: neither TP nor FP
    false_positive,  ///< non-furniture given chair or table
    missed,          ///< furniture given no class
    true_negative,   ///< non-furniture given no furniture class
};

ClusterOutcome cluster_outcome(const ClusterTruth& truth, const std::optional<std::string>& object_class);

/// "correct", "WRONG CLASS", "FALSE POSITIVE", "MISSED", "correct (none)".
std::string_view cluster_outcome_text(ClusterOutcome outcome);

/// A database entry nearest to a cluster's VFH.
struct NearestModel {
    float distance = 0;
    std::string object_class;
};

/// One candidate of the detector: its evidence (what decide() reads), its class, and where it
/// puts the object.
struct CandidateRecord : CandidateEvidence {
    std::string object_class;
    /// The pose into the scan of the full model's object frame; nullopt when the database does
    /// not know that frame.
    std::optional<FloorPose> object_pose = std::nullopt;
};

struct ClusterRecord {
    std::uint32_t cluster = 0;  ///< Detection::cluster
    std::uint32_t points = 0;   ///< input points in the cluster
    ClusterTruth truth;
    bool kept = false;          ///< the prefilter kept it
    std::optional<NearestModel> nearest_full;  ///< nullopt: no VFH (too sparse for normals)
    std::optional<NearestModel> nearest_any;
    /// The rule above, for every furniture cluster, kept or not; nullopt: not furniture, no
    /// descriptor the ranking can use, or no entry of its class among the first kRankDepth.
    std::optional<std::uint32_t> class_rank;
    std::vector<CandidateRecord> candidates;   ///< by ascending retrieval distance, as the detector's
};

/// A chair or table of the ground truth.
struct TruthFurniture {
    TruthObject object;
    bool seen = false;         ///< it has points in some cluster
    bool own_cluster = false;  ///< it is the furniture truth of at least one cluster (so seen)
    /// The same of the plain clustering's clusters: before the detector's merge and split
    /// stages (DetectionResult::replaced).
    bool own_segmented_cluster = false;
};

struct ScanRecord {
    std::vector<ClusterRecord> clusters;
    std::vector<TruthFurniture> furniture;  ///< every chair and table of the ground truth, by label
};

/// How deep class_rank looks: the largest k of candidate recall.
inline constexpr std::uint32_t kRankDepth = 32;

/// The 1-based place in `ranking` (entries of `database`, nearest first, as retrieve() gives
/// them) of the first entry of `object_class`; nullopt when none is.
std::optional<std::uint32_t> class_rank(const ModelDatabase& database, std::span<const Match> ranking,
                                        std::string_view object_class);

/// The record of one scan: `result` must come from `detector` run with report_prefiltered on
/// the scan whose label field is `labels`. Computes the nearest full-model and nearest-entry
/// VFH and the class_rank of every cluster (the detector searches kept clusters only), the
/// latter with detector.retrieval(). Throws
/// std::invalid_argument when a detection indexes past `labels`.
ScanRecord make_scan_record(const Detector& detector, const DetectionResult& result,
                            std::span<const std::uint32_t> labels, std::span<const TruthObject> objects);

enum class Method : std::uint8_t { vfh_full, vfh_full_prefilter, vfh_partial, vpod, vpod_two_way };
inline constexpr std::size_t kMethods = 5;

/// "vfh_full", "vfh_full_prefilter", "vfh_partial", "vpod", "vpod_two_way".
std::string_view method_name(Method method);

/// Where a method's candidates come from in a ClusterRecord.
enum class RecordPool : std::uint8_t {
    nearest_full_model,  ///< retrieval over full models, top 1
    nearest_entry,       ///< retrieval over every entry, top 1
    detector,            ///< the detector's top-k candidates, verified
};

/// A method as a configuration of the detector's stages.
struct MethodConfig {
    RecordPool pool = RecordPool::detector;
    bool prefiltered = true;  ///< clusters the prefilter drops get no class
    DecisionRule rule;        ///< verify = false for the VFH methods
};

/// The method's configuration; the VPOD methods take `detector_rule` (the detector's
/// thresholds) with the two-way score off (vpod) or on (vpod_two_way).
MethodConfig method_config(Method method, const DecisionRule& detector_rule = {});

/// The candidates a pool holds for the cluster, by ascending retrieval distance.
std::vector<CandidateRecord> pool_candidates(const ClusterRecord& cluster, RecordPool pool);

/// The class `method` gives the cluster at threshold t; nullopt for none.
std::optional<std::string> classify(const ClusterRecord& cluster, const MethodConfig& method, float threshold);
std::optional<std::string> classify(const ClusterRecord& cluster, Method method, float threshold,
                                    const DecisionRule& detector_rule = {});

/// A vertex of the ROC: the counts at every t in [threshold, next vertex's threshold).
struct RocPoint {
    float threshold = 0;
    std::size_t true_positives = 0;
    std::size_t false_positives = 0;
    double tpr = 0;
    double fpr = 0;
};

struct MethodSummary {
    std::vector<RocPoint> roc;   ///< by ascending threshold; (0, 0) below the first is implied
    double best_tpr = 0;         ///< highest TPR at any threshold
    double fpr_at_best_tpr = 0;  ///< lowest FPR reaching it
    float threshold_at_best_tpr = 0;  ///< the smallest threshold reaching it (0: never above 0)
    double tpr_at_fpr_5 = 0;     ///< highest TPR at FPR <= 5 %
    /// Trapezoids from (0, 0) through the vertices, then the last TPR held out to FPR 1 (no
    /// threshold classifies more): 1 is perfect, 0 never right.
    double auc = 0;
};

/// Chairs and tables of the ground truth (object level, rule above).
struct ObjectCounts {
    std::size_t total = 0;
    std::size_t seen = 0;   ///< with points in some cluster
    std::size_t found = 0;  ///< seen and found by a detection
    /// found / seen; 0 when none was seen.
    double recall() const;
    bool operator==(const ObjectCounts&) const = default;
};

/// The detections at the operating point: each finds an object or is false furniture of one kind.
struct DetectionCounts {
    std::size_t detections = 0;
    std::size_t duplicates = 0;     ///< it belongs to an object another detection found
    std::size_t not_furniture = 0;  ///< it matches no object, and its cluster is non-furniture
    std::size_t wrong_class = 0;    ///< it matches no object, its cluster is of the other class
    std::size_t wrong_pose = 0;     ///< it matches no object, its cluster is of its class
    std::size_t false_furniture() const { return duplicates + not_furniture + wrong_class + wrong_pose; }
    bool operator==(const DetectionCounts&) const = default;
};

/// Object level of one method over the scans whose candidates all carry object poses (a
/// database without object frames gives none: such scans are left out, not counted as misses).
struct ObjectLevel {
    std::size_t scans = 0;  ///< scans scored
    ObjectCounts objects;
    DetectionCounts detections;
    std::map<std::string, ObjectCounts> objects_by_class;         ///< "chair", "table"
    std::map<std::string, DetectionCounts> detections_by_class;   ///< by the detection's class
    /// By (class, TruthObject::type).
    std::map<std::pair<std::string, std::string>, ObjectCounts> objects_by_type;
    /// False furniture by the type of the object holding most of its cluster (ClusterTruth::object_type).
    std::map<std::string, std::size_t> false_furniture_on;
    bool operator==(const ObjectLevel&) const = default;
};

/// Methods with an object level: the others have no pose.
inline constexpr std::array<Method, 2> kObjectLevelMethods{Method::vpod_two_way, Method::vpod};

/// The k of candidate recall, ascending; the last is kRankDepth.
inline constexpr std::array<std::uint32_t, 5> kRecallDepths{1, 4, 8, 16, kRankDepth};

/// Candidate recall of a set of kept furniture clusters (rule above).
struct RecallCounts {
    std::size_t clusters = 0;
    std::size_t no_descriptor = 0;  ///< of them, without a VFH
    std::array<std::size_t, kRecallDepths.size()> within{};  ///< of them, class_rank <= kRecallDepths[i]
    /// within[i] / clusters; 0 when there are none.
    double recall(std::size_t i) const;
    bool operator==(const RecallCounts&) const = default;
};

struct CandidateRecall {
    RecallCounts overall;
    std::map<std::string, RecallCounts> by_type;  ///< by ClusterTruth::object_type
    bool operator==(const CandidateRecall&) const = default;
};

/// The candidate recall of the scans' kept furniture clusters (rule above).
CandidateRecall candidate_recall(std::span<const ScanRecord> scans);

struct EvaluationSummary {
    std::array<MethodSummary, kMethods> methods;  ///< indexed by Method
    std::array<ObjectLevel, kMethods> objects;    ///< indexed by Method: kObjectLevelMethods only
    CandidateRecall candidate_recall;
    std::size_t scans = 0;
    std::size_t furniture_clusters = 0;
    std::size_t other_clusters = 0;
    std::size_t furniture_total = 0;  ///< chairs and tables of the ground truth
    std::size_t furniture_seen = 0;
    std::size_t furniture_with_own_cluster = 0;
    std::size_t furniture_with_own_segmented_cluster = 0;
    /// The paper's dashed line: furniture_with_own_cluster / furniture_seen (0 when none seen),
    /// over the clusters the detector reports.
    double max_possible_tpr = 0;
    /// The same line for the plain clustering, before the detector's merge and split stages.
    double max_possible_tpr_segmented = 0;
};

inline constexpr float kFoundPositionM = 0.15f;
inline constexpr float kFoundYawDeg = 20.0f;

/// How far `estimate`'s yaw is from `truth`'s, modulo its symmetry (degrees, in [0, 180 /
/// symmetry]; 0 for an object symmetric at any angle).
double yaw_error_deg(const FloorPose& estimate, const TruthObject& truth);

/// Whether `estimate` is within kFoundPositionM and kFoundYawDeg of `truth`, yaw modulo its
/// symmetry.
bool pose_found(const FloorPose& estimate, const TruthObject& truth);

/// What a detection amounts to against the ground truth (the rule above).
enum class DetectionOutcome : std::uint8_t { found, duplicate, not_furniture, wrong_class, wrong_pose };

/// A detection at the operating point.
struct ObjectDetection {
    std::size_t cluster = 0;  ///< index into ScanRecord::clusters
    std::string object_class;
    FloorPose pose;
    DetectionOutcome outcome = DetectionOutcome::found;
    /// The object it belongs to (found and duplicate): an index into ScanRecord::furniture.
    std::optional<std::size_t> object;
};

/// The detections `method` makes in `scan`, in cluster order, each judged by the rule above;
/// nullopt when a candidate of a cluster it classifies carries no object pose (a database
/// without object frames; the VFH methods' nearest models never carry one).
std::optional<std::vector<ObjectDetection>> object_detections(const ScanRecord& scan, const MethodConfig& method);

/// Collects scan records one at a time (merge streams them from the results files) and keeps
/// only counters and each cluster's outcome changes, a few bytes each. The summary depends on
/// the set of records added, not on their order. `detector_rule` is the rule of the detector
/// that made the records (its thresholds set the VPOD methods').
class RocAccumulator {
public:
    explicit RocAccumulator(const DecisionRule& detector_rule = {});
    void add(const ScanRecord& scan);
    EvaluationSummary summary() const;

private:
    struct Change {
        float threshold;
        std::int8_t true_positives;
        std::int8_t false_positives;
    };
    std::array<MethodConfig, kMethods> methods_;
    std::array<std::vector<Change>, kMethods> changes_;
    EvaluationSummary counts_;
};

}  // namespace vpod
