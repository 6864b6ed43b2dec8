#include "vpod/engine/evaluation.hpp"

#include "vpod/kernels/histogram_search.hpp"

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

/// (true positives, false positives) a cluster adds when it is given `object_class`.
std::pair<int, int> outcome(const ClusterTruth& truth, const std::optional<std::string>& object_class) {
    if (!object_class) return {0, 0};
    if (truth.furniture_class) return {*object_class == *truth.furniture_class, 0};
    return {0, is_furniture_class(*object_class)};
}

bool two_way_method(Method method) { return method == Method::vpod_two_way; }

/// The candidate VPOD chooses among those within `threshold` (the detector's decision rule:
/// the highest rank, the first of equals); nullptr when none passes.
const CandidateRecord* chosen(const ClusterRecord& cluster, bool two_way, float threshold) {
    const CandidateRecord* best = nullptr;
    double best_rank = 0;
    for (const CandidateRecord& c : cluster.candidates) {
        if (!(c.vfh_distance <= threshold) || !(two_way ? c.two_way : c.one_way)) continue;
        const double rank = two_way ? c.score * c.two_way_score : c.score;
        if (!best || rank > best_rank) best = &c, best_rank = rank;
    }
    return best;
}

/// The nearest row of `database` to each query, or nothing for a query-less scan.
std::vector<std::vector<Match>> nearest(const HistogramMatrix& database, const HistogramMatrix& queries) {
    if (queries.rows() == 0 || database.rows() == 0) return std::vector<std::vector<Match>>(queries.rows());
    return top_k_batch(database.view(), queries.view(), 1);
}

}  // namespace

bool is_furniture_class(std::string_view object_class) { return object_class == "chair" || object_class == "table"; }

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
    if (object != objects.end() && is_furniture_class(object->object_class) && 2 * most > points.size())
        truth.furniture_class = object->object_class;
    return truth;
}

ScanRecord make_scan_record(const Detector& detector, const DetectionResult& result,
                            std::span<const std::uint32_t> labels, std::span<const TruthObject> objects) {
    const ModelDatabase& db = detector.database();
    const DetectorConfig& config = detector.config();
    const auto class_of = [&](std::uint32_t full_model) { return db.classes[db.full_models[full_model].class_id]; };

    // Nearest full model and nearest entry of every cluster with a VFH, the prefilter's drops too.
    HistogramMatrix full_rows(kVfhBins);
    std::vector<std::uint32_t> full_row_entry;
    for (std::size_t e = 0; e < db.entries.size(); ++e)
        if (db.entries[e].kind == CutKind::full) {
            full_rows.append(db.vfh.row(e));
            full_row_entry.push_back(static_cast<std::uint32_t>(e));
        }
    HistogramMatrix queries(kVfhBins);
    for (const Detection& detection : result.detections)
        if (detection.vfh) queries.append(*detection.vfh);
    const std::vector<std::vector<Match>> near_full = nearest(full_rows, queries);
    const std::vector<std::vector<Match>> near_any = nearest(db.vfh, queries);

    ScanRecord record;
    std::set<std::uint32_t> in_a_cluster;  // labels: a scan's label values are the file's, any size
    std::size_t query = 0;
    for (const Detection& detection : result.detections) {
        ClusterRecord cluster;
        cluster.cluster = detection.cluster;
        cluster.points = static_cast<std::uint32_t>(detection.points.size());
        cluster.truth = cluster_truth(detection.points, labels, objects);
        cluster.kept = detection.prefilter == PrefilterVerdict::Kept;
        for (std::uint32_t i : detection.points) in_a_cluster.insert(labels[i]);
        if (detection.vfh) {
            if (!near_full[query].empty()) {
                const Match& m = near_full[query].front();
                cluster.nearest_full = NearestModel{m.distance, class_of(db.entries[full_row_entry[m.index]].full_model)};
            }
            if (!near_any[query].empty()) {
                const Match& m = near_any[query].front();
                cluster.nearest_any = NearestModel{m.distance, class_of(db.entries[m.index].full_model)};
            }
            ++query;
        }
        for (const Candidate& c : detection.candidates) {
            CandidateRecord candidate;
            candidate.vfh_distance = c.vfh_distance;
            candidate.object_class = class_of(c.full_model);
            // The verdicts run in order, the two-way test last, so a candidate the two-way score
            // alone refused passes the one-way verification (whichever way the detector scored).
            candidate.one_way = c.verdict == CandidateVerdict::verified || c.verdict == CandidateVerdict::low_two_way_score;
            candidate.two_way = candidate.one_way && c.two_way_score >= config.min_two_way_score;
            candidate.score = c.score;
            candidate.two_way_score = c.two_way_score;
            if (const std::optional<Eigen::Isometry3f>& object = db.full_models[c.full_model].object_pose)
                candidate.object_pose = floor_pose(Eigen::Isometry3f(c.pose) * *object);
            cluster.candidates.push_back(std::move(candidate));
        }
        record.clusters.push_back(std::move(cluster));
    }

    for (const TruthObject& object : objects) {
        if (!is_furniture_class(object.object_class) || !in_a_cluster.contains(object.label)) continue;
        SeenFurniture seen{object, false};
        for (const ClusterRecord& cluster : record.clusters)
            seen.own_cluster = seen.own_cluster || (cluster.truth.furniture_class && cluster.truth.object == object.label);
        record.furniture.push_back(std::move(seen));
    }
    std::sort(record.furniture.begin(), record.furniture.end(),
              [](const SeenFurniture& a, const SeenFurniture& b) { return a.object.label < b.object.label; });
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

std::optional<std::string> classify(const ClusterRecord& cluster, Method method, float threshold) {
    if (method != Method::vfh_full && !cluster.kept) return std::nullopt;
    if (method == Method::vpod || method == Method::vpod_two_way) {
        const CandidateRecord* best = chosen(cluster, two_way_method(method), threshold);
        return best ? std::optional<std::string>(best->object_class) : std::nullopt;
    }
    const std::optional<NearestModel>& nearest = method == Method::vfh_partial ? cluster.nearest_any : cluster.nearest_full;
    if (!nearest || !(nearest->distance <= threshold)) return std::nullopt;
    return nearest->object_class;
}

bool pose_found(const FloorPose& estimate, const TruthObject& truth) {
    if (!((estimate.position - truth.pose.position).norm() <= kFoundPositionM)) return false;
    if (truth.symmetry == 0) return true;
    const double period = 2 * std::numbers::pi / truth.symmetry;
    const double difference = std::fmod(std::abs(static_cast<double>(estimate.yaw_rad - truth.pose.yaw_rad)), period);
    return std::min(difference, period - difference) <= kFoundYawDeg * std::numbers::pi / 180;
}

void RocAccumulator::add(const ScanRecord& scan) {
    ++counts_.scans;
    for (const ClusterRecord& cluster : scan.clusters) {
        ++(cluster.truth.furniture_class ? counts_.furniture_clusters : counts_.other_clusters);
        for (std::size_t m = 0; m < kMethods; ++m) {
            const auto method = static_cast<Method>(m);
            std::vector<Change>& changes = changes_[m];
            if (method == Method::vpod || method == Method::vpod_two_way) {
                if (!cluster.kept) continue;
                // The chosen class changes only where a candidate comes within the threshold:
                // candidates by distance, keeping chosen()'s pick among those seen so far (the
                // highest rank, the earlier of equals), in O(n log n) for any number of them.
                const bool two_way = two_way_method(method);
                std::vector<std::size_t> order(cluster.candidates.size());
                for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
                std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
                    return cluster.candidates[a].vfh_distance < cluster.candidates[b].vfh_distance;
                });
                std::optional<std::size_t> best;
                std::pair<int, int> before{0, 0};
                for (std::size_t k = 0; k < order.size(); ++k) {
                    const CandidateRecord& c = cluster.candidates[order[k]];
                    if (two_way ? c.two_way : c.one_way) {
                        const CandidateRecord* current = best ? &cluster.candidates[*best] : nullptr;
                        const double rank = two_way ? c.score * c.two_way_score : c.score;
                        const double current_rank = current ? (two_way ? current->score * current->two_way_score : current->score) : 0;
                        if (!current || rank > current_rank || (rank == current_rank && order[k] < *best)) best = order[k];
                    }
                    if (k + 1 < order.size() && cluster.candidates[order[k + 1]].vfh_distance == c.vfh_distance) continue;
                    const std::pair<int, int> now =
                        outcome(cluster.truth, best ? std::optional<std::string>(cluster.candidates[*best].object_class)
                                                    : std::nullopt);
                    if (now != before)
                        changes.push_back({c.vfh_distance, static_cast<std::int8_t>(now.first - before.first),
                                           static_cast<std::int8_t>(now.second - before.second)});
                    before = now;
                }
                continue;
            }
            const std::optional<NearestModel>& nearest =
                method == Method::vfh_partial ? cluster.nearest_any : cluster.nearest_full;
            if (!nearest) continue;
            const std::pair<int, int> now = outcome(cluster.truth, classify(cluster, method, nearest->distance));
            if (now != std::pair<int, int>{0, 0})
                changes.push_back({nearest->distance, static_cast<std::int8_t>(now.first), static_cast<std::int8_t>(now.second)});
        }
    }

    // Object level at the detector's operating point (every candidate within reach).
    bool poses = true;
    for (const ClusterRecord& cluster : scan.clusters)
        for (const CandidateRecord& c : cluster.candidates) poses = poses && c.object_pose.has_value();
    for (const SeenFurniture& seen : scan.furniture) {
        ++counts_.furniture_seen;
        counts_.furniture_with_own_cluster += seen.own_cluster;
        if (!poses) continue;
        for (const Method method : {Method::vpod, Method::vpod_two_way}) {
            ObjectLevel& level = counts_.objects[static_cast<std::size_t>(method)];
            ++level.with_pose;
            const bool found = std::any_of(scan.clusters.begin(), scan.clusters.end(), [&](const ClusterRecord& cluster) {
                if (!cluster.kept) return false;
                const CandidateRecord* best =
                    chosen(cluster, two_way_method(method), std::numeric_limits<float>::infinity());
                return best && best->object_class == seen.object.object_class && pose_found(*best->object_pose, seen.object);
            });
            level.found += found;
        }
    }
}

EvaluationSummary RocAccumulator::summary() const {
    EvaluationSummary summary = counts_;
    const auto rate = [](std::size_t count, std::size_t total) {
        return total == 0 ? 0.0 : static_cast<double>(count) / static_cast<double>(total);
    };
    summary.max_possible_tpr = rate(summary.furniture_with_own_cluster, summary.furniture_seen);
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
