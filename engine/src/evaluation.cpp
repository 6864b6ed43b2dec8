#include "vpod/engine/evaluation.hpp"

#include "vpod/engine/retrieval.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <utility>

namespace vpod {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

/// (true positives, false positives) a cluster adds when it is given `object_class`.
std::pair<int, int> outcome(const ClusterTruth& truth, const std::optional<std::string>& object_class) {
    const ClusterOutcome o = cluster_outcome(truth, object_class);
    return {o == ClusterOutcome::true_positive, o == ClusterOutcome::false_positive};
}

/// Candidates of each record pool nearest first, as make_scan_record leaves them.
CandidateRecord nearest_candidate(const NearestModel& nearest) {
    CandidateRecord candidate;
    candidate.retrieval_distance = nearest.distance;
    candidate.object_class = nearest.object_class;
    return candidate;
}

std::vector<CandidateEvidence> evidence_of(const std::vector<CandidateRecord>& candidates) {
    return {candidates.begin(), candidates.end()};
}

void count(DetectionCounts& counts, DetectionOutcome outcome) {
    ++counts.detections;
    switch (outcome) {
        case DetectionOutcome::found: return;
        case DetectionOutcome::duplicate: ++counts.duplicates; return;
        case DetectionOutcome::not_furniture: ++counts.not_furniture; return;
        case DetectionOutcome::wrong_class: ++counts.wrong_class; return;
        case DetectionOutcome::wrong_pose: ++counts.wrong_pose; return;
    }
}

/// The query Detector::detect builds (detector.cpp) for the clusters it keeps, here for every
/// cluster, in detection order. Every retrieval of a record reads these, so a descriptor the
/// detector adds to its query is added here once, to keep the ranks its own.
std::vector<ClusterDescriptors> retrieval_queries(const DetectionResult& result) {
    std::vector<ClusterDescriptors> queries;
    for (const Detection& detection : result.detections) queries.push_back({detection.vfh, detection.esf});
    return queries;
}

void count_candidate_recall(RecallCounts& counts, const ClusterRecord& cluster) {
    ++counts.clusters;
    // nearest_full is nullopt exactly when the cluster has no VFH: every database holds full models.
    counts.no_descriptor += !cluster.nearest_full;
    for (std::size_t i = 0; i < kRecallDepths.size(); ++i)
        counts.within[i] += cluster.class_rank && *cluster.class_rank <= kRecallDepths[i];
}

void add_candidate_recall(CandidateRecall& recall, const ScanRecord& scan) {
    for (const ClusterRecord& cluster : scan.clusters) {
        if (!cluster.kept || !cluster.truth.furniture_class) continue;
        count_candidate_recall(recall.overall, cluster);
        count_candidate_recall(recall.by_type[cluster.truth.object_type], cluster);
    }
}

}  // namespace

bool is_furniture_class(std::string_view object_class) { return object_class == "chair" || object_class == "table"; }

ClusterOutcome cluster_outcome(const ClusterTruth& truth, const std::optional<std::string>& object_class) {
    if (truth.furniture_class) {
        if (!object_class) return ClusterOutcome::missed;
        return *object_class == *truth.furniture_class ? ClusterOutcome::true_positive : ClusterOutcome::wrong_class;
    }
    return object_class && is_furniture_class(*object_class) ? ClusterOutcome::false_positive : ClusterOutcome::true_negative;
}

std::string_view cluster_outcome_text(ClusterOutcome outcome) {
    switch (outcome) {
        case ClusterOutcome::true_positive: return "correct";
        case ClusterOutcome::wrong_class: return "WRONG CLASS";
        case ClusterOutcome::false_positive: return "FALSE POSITIVE";
        case ClusterOutcome::missed: return "MISSED";
        case ClusterOutcome::true_negative: return "correct (none)";
    }
    return "unknown";
}

FloorPose floor_pose(const Eigen::Isometry3f& object_to_world) {
    const Eigen::Vector3f front = object_to_world.linear().col(0);
    return {object_to_world.translation(), std::atan2(front.y(), front.x())};
}

ClusterTruth cluster_truth(std::span<const std::uint32_t> points, std::span<const std::uint32_t> labels,
                           std::span<const TruthObject> objects) {
    ClusterTruth truth;
    if (points.empty()) return truth;
    std::map<std::uint32_t, std::size_t> votes;
    for (std::uint32_t i : points) {
        if (i >= labels.size()) throw std::invalid_argument("cluster_truth: a point index is past the label field");
        ++votes[labels[i]];
    }
    std::size_t most = 0;
    for (const auto& [label, count] : votes)
        if (count > most) truth.object = label, most = count;
    truth.share = static_cast<double>(most) / static_cast<double>(points.size());
    const auto object = std::find_if(objects.begin(), objects.end(),
                                     [&](const TruthObject& o) { return o.label == truth.object; });
    if (object == objects.end()) return truth;
    truth.object_type = object->type;
    if (is_furniture_class(object->object_class) && 2 * most > points.size()) truth.furniture_class = object->object_class;
    return truth;
}

std::optional<std::uint32_t> class_rank(const ModelDatabase& database, std::span<const Match> ranking,
                                        std::string_view object_class) {
    for (std::size_t i = 0; i < ranking.size(); ++i) {
        const ModelEntry& entry = database.entries[ranking[i].index];
        if (database.classes[entry.class_id] == object_class) return static_cast<std::uint32_t>(i + 1);
    }
    return std::nullopt;
}

ScanRecord make_scan_record(const Detector& detector, const DetectionResult& result,
                            std::span<const std::uint32_t> labels, std::span<const TruthObject> objects) {
    const ModelDatabase& db = detector.database();
    const auto class_of = [&](std::uint32_t full_model) { return db.classes[db.full_models[full_model].class_id]; };

    // The VFH methods' retrieval (top 1, full models or every entry) and the detector's ranking
    // for every cluster, the prefilter's drops too: the detector retrieves for kept clusters only.
    const std::vector<ClusterDescriptors> queries = retrieval_queries(result);
    const auto nearest_vfh = [&](CandidatePool pool) {
        RetrievalConfig config;
        config.top_k = 1;
        config.pool = pool;
        config.ranking = Ranking::vfh;
        return retrieve(db, queries, config);
    };
    const std::vector<std::vector<Match>> near_full = nearest_vfh(CandidatePool::full_models);
    const std::vector<std::vector<Match>> near_any = nearest_vfh(CandidatePool::all_entries);
    const std::vector<std::vector<Match>> ranked = detector.retrieval().search(queries, kRankDepth);

    ScanRecord record;
    std::set<std::uint32_t> in_a_cluster;  // labels: a scan's label values are the file's, any size
    for (std::size_t d = 0; d < result.detections.size(); ++d) {
        const Detection& detection = result.detections[d];
        ClusterRecord cluster;
        cluster.cluster = detection.cluster;
        cluster.points = static_cast<std::uint32_t>(detection.points.size());
        cluster.truth = cluster_truth(detection.points, labels, objects);
        cluster.kept = detection.prefilter == PrefilterVerdict::Kept;
        for (std::uint32_t i : detection.points) in_a_cluster.insert(labels[i]);
        if (!near_full[d].empty()) {
            const Match& m = near_full[d].front();
            cluster.nearest_full = NearestModel{m.distance, class_of(db.entries[m.index].full_model)};
        }
        if (!near_any[d].empty()) {
            const Match& m = near_any[d].front();
            cluster.nearest_any = NearestModel{m.distance, class_of(db.entries[m.index].full_model)};
        }
        if (cluster.truth.furniture_class) cluster.class_rank = class_rank(db, ranked[d], *cluster.truth.furniture_class);
        for (const Candidate& c : detection.candidates) {
            CandidateRecord candidate;
            static_cast<CandidateEvidence&>(candidate) = c;
            candidate.object_class = class_of(c.full_model);
            if (const std::optional<Eigen::Isometry3f>& object = db.full_models[c.full_model].object_pose)
                candidate.object_pose = floor_pose(Eigen::Isometry3f(c.pose) * *object);
            cluster.candidates.push_back(std::move(candidate));
        }
        record.clusters.push_back(std::move(cluster));
    }

    // The plain clustering: the clusters the detector reports as segmented, and those its stages replaced.
    std::vector<ClusterTruth> segmented_truths;
    for (std::size_t d = 0; d < result.detections.size(); ++d)
        if (result.detections[d].merged_clusters.empty() && !result.detections[d].split_from)
            segmented_truths.push_back(record.clusters[d].truth);
    for (const Detection& detection : result.replaced) {
        segmented_truths.push_back(cluster_truth(detection.points, labels, objects));
        for (std::uint32_t i : detection.points) in_a_cluster.insert(labels[i]);
    }
    const auto owns = [](const ClusterTruth& truth, const TruthObject& object) {
        return truth.furniture_class && truth.object == object.label;
    };
    for (const TruthObject& object : objects) {
        if (!is_furniture_class(object.object_class)) continue;
        TruthFurniture furniture{object, in_a_cluster.contains(object.label), false, false};
        for (const ClusterRecord& cluster : record.clusters) furniture.own_cluster = furniture.own_cluster || owns(cluster.truth, object);
        for (const ClusterTruth& truth : segmented_truths)
            furniture.own_segmented_cluster = furniture.own_segmented_cluster || owns(truth, object);
        record.furniture.push_back(std::move(furniture));
    }
    std::sort(record.furniture.begin(), record.furniture.end(),
              [](const TruthFurniture& a, const TruthFurniture& b) { return a.object.label < b.object.label; });
    return record;
}

std::string_view method_name(Method method) {
    switch (method) {
        case Method::vfh_full: return "vfh_full";
        case Method::vfh_full_prefilter: return "vfh_full_prefilter";
        case Method::vfh_partial: return "vfh_partial";
        case Method::vpod: return "vpod";
        case Method::vpod_two_way: return "vpod_two_way";
    }
    return "unknown";
}

MethodConfig method_config(Method method, const DecisionRule& detector_rule) {
    DecisionRule plain_vfh;
    plain_vfh.verify = false;
    DecisionRule one_way = detector_rule, two_way = detector_rule;
    one_way.use_two_way_score = false;
    two_way.use_two_way_score = true;
    switch (method) {
        case Method::vfh_full: return {RecordPool::nearest_full_model, false, plain_vfh};
        case Method::vfh_full_prefilter: return {RecordPool::nearest_full_model, true, plain_vfh};
        case Method::vfh_partial: return {RecordPool::nearest_entry, true, plain_vfh};
        case Method::vpod: return {RecordPool::detector, true, one_way};
        case Method::vpod_two_way: return {RecordPool::detector, true, two_way};
    }
    throw std::invalid_argument("method_config: unknown method");
}

std::vector<CandidateRecord> pool_candidates(const ClusterRecord& cluster, RecordPool pool) {
    switch (pool) {
        case RecordPool::nearest_full_model:
            return cluster.nearest_full ? std::vector{nearest_candidate(*cluster.nearest_full)} : std::vector<CandidateRecord>{};
        case RecordPool::nearest_entry:
            return cluster.nearest_any ? std::vector{nearest_candidate(*cluster.nearest_any)} : std::vector<CandidateRecord>{};
        case RecordPool::detector: return cluster.candidates;
    }
    return {};
}

std::optional<std::string> classify(const ClusterRecord& cluster, const MethodConfig& method, float threshold) {
    if (method.prefiltered && !cluster.kept) return std::nullopt;
    const std::vector<CandidateRecord> candidates = pool_candidates(cluster, method.pool);
    const Decision decision = decide(evidence_of(candidates), method.rule, threshold);
    return decision.chosen ? std::optional<std::string>(candidates[*decision.chosen].object_class) : std::nullopt;
}

std::optional<std::string> classify(const ClusterRecord& cluster, Method method, float threshold,
                                    const DecisionRule& detector_rule) {
    return classify(cluster, method_config(method, detector_rule), threshold);
}

double yaw_error_deg(const FloorPose& estimate, const TruthObject& truth) {
    if (truth.symmetry == 0) return 0;
    const double period = 2 * std::numbers::pi / truth.symmetry;
    const double difference = std::fmod(std::abs(static_cast<double>(estimate.yaw_rad - truth.pose.yaw_rad)), period);
    return std::min(difference, period - difference) * 180 / std::numbers::pi;
}

bool pose_found(const FloorPose& estimate, const TruthObject& truth) {
    return (estimate.position - truth.pose.position).norm() <= kFoundPositionM && yaw_error_deg(estimate, truth) <= kFoundYawDeg;
}

double RecallCounts::recall(std::size_t i) const {
    return clusters == 0 ? 0.0 : static_cast<double>(within[i]) / static_cast<double>(clusters);
}

CandidateRecall candidate_recall(std::span<const ScanRecord> scans) {
    CandidateRecall recall;
    for (const ScanRecord& scan : scans) add_candidate_recall(recall, scan);
    return recall;
}

double ObjectCounts::recall() const {
    return seen == 0 ? 0.0 : static_cast<double>(found) / static_cast<double>(seen);
}

std::optional<std::vector<ObjectDetection>> object_detections(const ScanRecord& scan, const MethodConfig& method) {
    std::vector<ObjectDetection> detections;
    std::vector<bool> found(scan.furniture.size(), false);
    for (std::size_t i = 0; i < scan.clusters.size(); ++i) {
        const ClusterRecord& cluster = scan.clusters[i];
        if (method.prefiltered && !cluster.kept) continue;
        const std::vector<CandidateRecord> candidates = pool_candidates(cluster, method.pool);
        if (!std::all_of(candidates.begin(), candidates.end(), [](const CandidateRecord& c) { return c.object_pose.has_value(); }))
            return std::nullopt;
        const Decision decision = decide(evidence_of(candidates), method.rule);
        if (!decision.chosen) continue;
        const CandidateRecord& chosen = candidates[*decision.chosen];
        if (!is_furniture_class(chosen.object_class)) continue;
        ObjectDetection detection;
        detection.cluster = i;
        detection.object_class = chosen.object_class;
        detection.pose = *chosen.object_pose;
        float nearest = kInfinity;
        for (std::size_t o = 0; o < scan.furniture.size(); ++o) {
            const TruthFurniture& furniture = scan.furniture[o];
            if (!furniture.seen || furniture.object.object_class != chosen.object_class ||
                !pose_found(detection.pose, furniture.object))
                continue;
            const float distance = (detection.pose.position - furniture.object.pose.position).norm();
            const bool nearer = !detection.object || distance < nearest ||
                                (distance == nearest && furniture.object.label < scan.furniture[*detection.object].object.label);
            if (nearer) detection.object = o, nearest = distance;
        }
        if (detection.object) {
            detection.outcome = found[*detection.object] ? DetectionOutcome::duplicate : DetectionOutcome::found;
            found[*detection.object] = true;
        } else if (!cluster.truth.furniture_class) {
            detection.outcome = DetectionOutcome::not_furniture;
        } else {
            detection.outcome = *cluster.truth.furniture_class == detection.object_class ? DetectionOutcome::wrong_pose
                                                                                        : DetectionOutcome::wrong_class;
        }
        detections.push_back(std::move(detection));
    }
    return detections;
}

RocAccumulator::RocAccumulator(const DecisionRule& detector_rule) {
    for (std::size_t m = 0; m < kMethods; ++m) methods_[m] = method_config(static_cast<Method>(m), detector_rule);
}

void RocAccumulator::add(const ScanRecord& scan) {
    ++counts_.scans;
    add_candidate_recall(counts_.candidate_recall, scan);
    for (const ClusterRecord& cluster : scan.clusters) {
        ++(cluster.truth.furniture_class ? counts_.furniture_clusters : counts_.other_clusters);
        for (std::size_t m = 0; m < kMethods; ++m) {
            const MethodConfig& method = methods_[m];
            if (method.prefiltered && !cluster.kept) continue;
            // The chosen class changes only where a candidate comes within the threshold: take
            // the candidates by distance, keeping decide()'s best among those seen so far (the
            // first in ranks_before's order, by their indices in the pool), in O(n log n).
            const std::vector<CandidateRecord> candidates = pool_candidates(cluster, method.pool);
            std::vector<std::size_t> order(candidates.size());
            for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
            std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
                return candidates[a].retrieval_distance < candidates[b].retrieval_distance;
            });
            std::optional<std::size_t> best;
            std::pair<int, int> before{0, 0};
            for (std::size_t k = 0; k < order.size(); ++k) {
                const std::size_t i = order[k];
                if (!best || ranks_before(candidates[i], i, candidates[*best], *best, method.rule)) best = i;
                const float distance = candidates[i].retrieval_distance;
                if (k + 1 < order.size() && candidates[order[k + 1]].retrieval_distance == distance) continue;
                const bool chosen = judge(candidates[*best], method.rule) == CandidateVerdict::verified;
                const std::pair<int, int> now =
                    outcome(cluster.truth, chosen ? std::optional<std::string>(candidates[*best].object_class) : std::nullopt);
                if (now != before)
                    changes_[m].push_back({distance, static_cast<std::int8_t>(now.first - before.first),
                                           static_cast<std::int8_t>(now.second - before.second)});
                before = now;
            }
        }
    }

    for (const TruthFurniture& furniture : scan.furniture) {
        ++counts_.furniture_total;
        counts_.furniture_seen += furniture.seen;
        counts_.furniture_with_own_cluster += furniture.own_cluster;
        counts_.furniture_with_own_segmented_cluster += furniture.own_segmented_cluster;
    }
    for (const Method m : kObjectLevelMethods) {
        const std::optional<std::vector<ObjectDetection>> detections =
            object_detections(scan, methods_[static_cast<std::size_t>(m)]);
        if (!detections) continue;
        ObjectLevel& level = counts_.objects[static_cast<std::size_t>(m)];
        ++level.scans;
        std::vector<bool> found(scan.furniture.size(), false);
        for (const ObjectDetection& detection : *detections) {
            for (DetectionCounts* counts : {&level.detections, &level.detections_by_class[detection.object_class]})
                count(*counts, detection.outcome);
            if (detection.outcome == DetectionOutcome::found)
                found[*detection.object] = true;
            else
                ++level.false_furniture_on[scan.clusters[detection.cluster].truth.object_type];
        }
        for (std::size_t o = 0; o < scan.furniture.size(); ++o) {
            const TruthObject& object = scan.furniture[o].object;
            for (ObjectCounts* counts : {&level.objects, &level.objects_by_class[object.object_class],
                                         &level.objects_by_type[{object.object_class, object.type}]}) {
                ++counts->total;
                counts->seen += scan.furniture[o].seen;
                counts->found += found[o];
            }
        }
    }
}

EvaluationSummary RocAccumulator::summary() const {
    EvaluationSummary summary = counts_;
    const auto rate = [](std::size_t count, std::size_t total) {
        return total == 0 ? 0.0 : static_cast<double>(count) / static_cast<double>(total);
    };
    summary.max_possible_tpr = rate(summary.furniture_with_own_cluster, summary.furniture_seen);
    summary.max_possible_tpr_segmented = rate(summary.furniture_with_own_segmented_cluster, summary.furniture_seen);
    for (std::size_t m = 0; m < kMethods; ++m) {
        std::vector<Change> changes = changes_[m];
        std::sort(changes.begin(), changes.end(), [](const Change& a, const Change& b) { return a.threshold < b.threshold; });
        MethodSummary& method = summary.methods[m];
        long long tp = 0, fp = 0;
        for (std::size_t i = 0; i < changes.size();) {
            const float threshold = changes[i].threshold;
            const long long tp_before = tp, fp_before = fp;
            for (; i < changes.size() && changes[i].threshold == threshold; ++i)
                tp += changes[i].true_positives, fp += changes[i].false_positives;
            if (tp == tp_before && fp == fp_before) continue;
            RocPoint point;
            point.threshold = threshold;
            point.true_positives = static_cast<std::size_t>(tp);
            point.false_positives = static_cast<std::size_t>(fp);
            point.tpr = rate(point.true_positives, summary.furniture_clusters);
            point.fpr = rate(point.false_positives, summary.other_clusters);
            method.roc.push_back(point);
        }
        double x = 0, y = 0;
        for (const RocPoint& point : method.roc) {
            if (point.tpr > method.best_tpr)
                method.best_tpr = point.tpr, method.fpr_at_best_tpr = point.fpr, method.threshold_at_best_tpr = point.threshold;
            if (point.fpr <= 0.05) method.tpr_at_fpr_5 = std::max(method.tpr_at_fpr_5, point.tpr);
            method.auc += (point.fpr - x) * (point.tpr + y) / 2;
            x = point.fpr, y = point.tpr;
        }
        method.auc += (1 - x) * y;
    }
    return summary;
}

}  // namespace vpod
