#include "vpod/engine/evaluation.hpp"

#include "../support/chair_scenes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vpod {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kRadPerDeg = static_cast<float>(std::numbers::pi / 180);

// ---- the ground-truth rule ----

TEST(ClusterTruth, TheObjectHoldingMostPointsDecidesAndMustHoldMoreThanHalf) {
    const std::vector<TruthObject> objects{{1, "chair", {}, 1}, {2, "table", {}, 2}, {3, "other", {}, 1}};
    const std::vector<std::uint32_t> labels{1, 1, 1, 2, 2, 3, 3, 3, 0, 0};
    const std::vector<std::uint32_t> chair_and_table{0, 1, 2, 3, 4};  // 3 chair, 2 table points
    ClusterTruth truth = cluster_truth(chair_and_table, labels, objects);
    EXPECT_EQ(truth.object, 1u);
    EXPECT_DOUBLE_EQ(truth.share, 0.6);
    EXPECT_EQ(truth.furniture_class, std::optional<std::string>("chair"));

    // A merged chair and table with neither above half: non-furniture, and no cluster of their own.
    const std::vector<std::uint32_t> mixed{0, 1, 3, 4, 5};  // 2 chair, 2 table, 1 box
    truth = cluster_truth(mixed, labels, objects);
    EXPECT_EQ(truth.object, 1u);  // ties go to the lower label
    EXPECT_FALSE(truth.furniture_class.has_value());

    EXPECT_FALSE(cluster_truth(std::vector<std::uint32_t>{5, 6, 7, 0}, labels, objects).furniture_class);  // clutter
    EXPECT_FALSE(cluster_truth(std::vector<std::uint32_t>{8, 9, 0}, labels, objects).furniture_class);     // floor
    EXPECT_FALSE(cluster_truth(std::vector<std::uint32_t>{}, labels, objects).furniture_class);
    EXPECT_THROW(cluster_truth(std::vector<std::uint32_t>{10}, labels, objects), std::invalid_argument);
}

// ---- methods, ROC and metrics on hand-made records ----

ClusterRecord make_cluster(std::optional<std::string> truth, bool kept, std::optional<NearestModel> full,
                           std::optional<NearestModel> any, std::vector<CandidateRecord> candidates = {}) {
    ClusterRecord cluster;
    cluster.truth.furniture_class = std::move(truth);
    cluster.kept = kept;
    cluster.nearest_full = std::move(full);
    cluster.nearest_any = std::move(any);
    cluster.candidates = std::move(candidates);
    return cluster;
}

/// A candidate that passes the one-way (and two-way) verification of the default rule as asked:
/// one that should not is left unaligned; the scores must agree with the two-way flag.
CandidateRecord candidate(float distance, const char* object_class, bool one_way, bool two_way, double score,
                          double two_way_score) {
    CandidateRecord c;
    c.retrieval_distance = distance;
    c.object_class = object_class;
    c.alignment = one_way ? AlignmentVerdict::aligned : AlignmentVerdict::tilted;
    c.score = score;
    c.two_way_score = two_way_score;
    c.unoccluded_points = 500;
    DecisionRule rule;
    rule.use_two_way_score = false;
    EXPECT_EQ(judge(c, rule) == CandidateVerdict::verified, one_way) << "score " << score;
    EXPECT_EQ(judge(c, DecisionRule{}) == CandidateVerdict::verified, two_way) << "two-way score " << two_way_score;
    return c;
}

TEST(Classify, EachMethodReadsItsPartOfTheRecord) {
    const ClusterRecord dropped = make_cluster(std::nullopt, false, NearestModel{20, "chair"}, NearestModel{5, "chair"});
    EXPECT_EQ(classify(dropped, Method::vfh_full, 20), std::optional<std::string>("chair"));
    EXPECT_FALSE(classify(dropped, Method::vfh_full, 19.9f));
    for (const Method m : {Method::vfh_full_prefilter, Method::vfh_partial, Method::vpod, Method::vpod_two_way})
        EXPECT_FALSE(classify(dropped, m, kInf)) << method_name(m);

    const ClusterRecord kept = make_cluster("table", true, NearestModel{30, "chair"}, NearestModel{10, "table"},
                                            {candidate(10, "table", true, false, 0.9, 0.4),
                                             candidate(12, "chair", true, true, 0.7, 0.75),
                                             candidate(15, "table", true, true, 0.8, 0.9)});
    EXPECT_EQ(classify(kept, Method::vfh_full_prefilter, 30), std::optional<std::string>("chair"));
    EXPECT_EQ(classify(kept, Method::vfh_partial, 10), std::optional<std::string>("table"));
    EXPECT_EQ(classify(kept, Method::vpod, 10), std::optional<std::string>("table"));   // one-way: 0.9 best
    EXPECT_FALSE(classify(kept, Method::vpod_two_way, 11));                           // two-way refused it
    EXPECT_EQ(classify(kept, Method::vpod_two_way, 12), std::optional<std::string>("chair"));
    EXPECT_EQ(classify(kept, Method::vpod_two_way, 15), std::optional<std::string>("table"));  // 0.72 > 0.525
}

TEST(RocAccumulator, VfhCurvesStepAtEachClustersNearestDistance) {
    ScanRecord scan;
    scan.clusters = {make_cluster("chair", true, NearestModel{10, "chair"}, NearestModel{5, "chair"}),
                     make_cluster("table", true, NearestModel{30, "chair"}, NearestModel{8, "table"}),  // wrong class
                     make_cluster(std::nullopt, false, NearestModel{20, "chair"}, NearestModel{20, "chair"}),
                     make_cluster(std::nullopt, true, NearestModel{40, "table"}, NearestModel{6, "chair"})};
    RocAccumulator accumulator;
    accumulator.add(scan);
    const EvaluationSummary summary = accumulator.summary();
    EXPECT_EQ(summary.furniture_clusters, 2u);
    EXPECT_EQ(summary.other_clusters, 2u);

    const MethodSummary& full = summary.methods[static_cast<std::size_t>(Method::vfh_full)];
    ASSERT_EQ(full.roc.size(), 3u);  // 10: TP, 20: FP, 30: wrong class (no change), 40: FP
    EXPECT_EQ(full.roc[0].threshold, 10);
    EXPECT_EQ(full.roc[0].true_positives, 1u);
    EXPECT_EQ(full.roc[1].false_positives, 1u);
    EXPECT_EQ(full.roc[2].threshold, 40);
    EXPECT_DOUBLE_EQ(full.roc[2].fpr, 1.0);
    EXPECT_DOUBLE_EQ(full.best_tpr, 0.5);
    EXPECT_DOUBLE_EQ(full.fpr_at_best_tpr, 0.0);
    EXPECT_EQ(full.threshold_at_best_tpr, 10);
    EXPECT_DOUBLE_EQ(full.tpr_at_fpr_5, 0.5);
    EXPECT_DOUBLE_EQ(full.auc, 0.5);  // 0.5 TPR from FPR 0 to 1

    const MethodSummary& prefiltered = summary.methods[static_cast<std::size_t>(Method::vfh_full_prefilter)];
    ASSERT_EQ(prefiltered.roc.size(), 2u);  // the dropped cluster's FP is gone
    EXPECT_DOUBLE_EQ(prefiltered.roc[1].fpr, 0.5);

    const MethodSummary& partial = summary.methods[static_cast<std::size_t>(Method::vfh_partial)];
    ASSERT_EQ(partial.roc.size(), 3u);  // 5: TP, 6: FP, 8: TP
    EXPECT_DOUBLE_EQ(partial.best_tpr, 1.0);
    EXPECT_DOUBLE_EQ(partial.fpr_at_best_tpr, 0.5);
    EXPECT_DOUBLE_EQ(partial.tpr_at_fpr_5, 0.5);
    EXPECT_DOUBLE_EQ(partial.auc, 0.5 * 0.5 + 0.5 * 1.0);  // TPR 0.5 up to FPR 0.5, then 1
}

TEST(RocAccumulator, VpodFollowsTheChosenCandidateAsTheThresholdGrows) {
    // Right at 10, then a better-ranked candidate of the wrong class takes over at 20.
    ScanRecord scan;
    scan.clusters = {make_cluster("chair", true, NearestModel{10, "chair"}, NearestModel{10, "chair"},
                                  {candidate(10, "chair", true, true, 0.7, 0.75), candidate(20, "table", true, true, 0.9, 0.9)}),
                     make_cluster(std::nullopt, true, NearestModel{15, "chair"}, NearestModel{15, "chair"},
                                  {candidate(15, "chair", false, false, 0.2, 0.1), candidate(25, "chair", true, false, 0.8, 0.1)})};
    RocAccumulator accumulator;
    accumulator.add(scan);
    const EvaluationSummary summary = accumulator.summary();
    const MethodSummary& one_way = summary.methods[static_cast<std::size_t>(Method::vpod)];
    ASSERT_EQ(one_way.roc.size(), 3u);
    EXPECT_EQ(one_way.roc[0].true_positives, 1u);
    EXPECT_EQ(one_way.roc[1].threshold, 20);
    EXPECT_EQ(one_way.roc[1].true_positives, 0u);
    EXPECT_EQ(one_way.roc[2].false_positives, 1u);  // the one-way score lets the clutter through
    EXPECT_DOUBLE_EQ(one_way.best_tpr, 1.0);
    EXPECT_DOUBLE_EQ(one_way.fpr_at_best_tpr, 0.0);

    const MethodSummary& two_way = summary.methods[static_cast<std::size_t>(Method::vpod_two_way)];
    ASSERT_EQ(two_way.roc.size(), 2u);
    EXPECT_EQ(two_way.roc[1].false_positives, 0u);
    EXPECT_DOUBLE_EQ(two_way.auc, 0.0);  // ends at TPR 0
}

TEST(RocAccumulator, TheSummaryDependsOnTheSetOfScansNotTheirOrder) {
    std::vector<ScanRecord> scans(3);
    scans[0].clusters = {make_cluster("chair", true, NearestModel{10, "chair"}, NearestModel{4, "chair"})};
    scans[1].clusters = {make_cluster(std::nullopt, true, NearestModel{7, "table"}, NearestModel{3, "table"})};
    scans[2].clusters = {make_cluster("table", false, NearestModel{7, "table"}, std::nullopt)};
    scans[2].furniture = {{{1, "table", {}, 2}, true, true}, {{2, "chair", {}, 1}, true, false}};
    RocAccumulator forward, backward;
    for (const ScanRecord& scan : scans) forward.add(scan);
    for (auto it = scans.rbegin(); it != scans.rend(); ++it) backward.add(*it);
    const EvaluationSummary a = forward.summary(), b = backward.summary();
    EXPECT_EQ(a.scans, 3u);
    EXPECT_DOUBLE_EQ(a.max_possible_tpr, 0.5);
    for (std::size_t m = 0; m < kMethods; ++m) {
        ASSERT_EQ(a.methods[m].roc.size(), b.methods[m].roc.size());
        for (std::size_t i = 0; i < a.methods[m].roc.size(); ++i) {
            EXPECT_EQ(a.methods[m].roc[i].threshold, b.methods[m].roc[i].threshold);
            EXPECT_EQ(a.methods[m].roc[i].true_positives, b.methods[m].roc[i].true_positives);
            EXPECT_EQ(a.methods[m].roc[i].false_positives, b.methods[m].roc[i].false_positives);
        }
        EXPECT_EQ(a.methods[m].auc, b.methods[m].auc);
    }
    // Two changes at the same threshold (7: a TP and an FP) make one vertex.
    EXPECT_EQ(a.methods[static_cast<std::size_t>(Method::vfh_full)].roc[0].threshold, 7);
    EXPECT_EQ(a.methods[static_cast<std::size_t>(Method::vfh_full)].roc[0].true_positives, 1u);
    EXPECT_EQ(a.methods[static_cast<std::size_t>(Method::vfh_full)].roc[0].false_positives, 1u);
}

TEST(RocAccumulator, EveryVertexCountsWhatClassifyGivesAtItsThreshold) {
    // Random clusters with many candidates, tied distances and tied ranks: at each vertex's
    // threshold, classify() over all clusters must give the vertex's counts.
    std::mt19937 random(7);
    std::uniform_int_distribution<int> coin(0, 1), distance(0, 40), rank(0, 4);
    const char* classes[] = {"chair", "table", "other"};
    ScanRecord scan;
    for (int c = 0; c < 40; ++c) {
        std::vector<CandidateRecord> candidates;
        for (int k = 0; k < 60; ++k) {
            const bool one_way = coin(random) == 1;
            const double two_way_score = 0.4 + 0.1 * rank(random);
            candidates.push_back(candidate(static_cast<float>(distance(random)), classes[k % 3], one_way,
                                           one_way && two_way_score >= DecisionRule{}.min_two_way_score,
                                           0.6 + 0.1 * rank(random), two_way_score));
        }
        std::sort(candidates.begin(), candidates.end(),
                  [](const CandidateRecord& a, const CandidateRecord& b) { return a.retrieval_distance < b.retrieval_distance; });
        scan.clusters.push_back(make_cluster(c % 4 == 3 ? std::nullopt : std::optional<std::string>(classes[c % 2]),
                                             c % 5 != 0, std::nullopt, std::nullopt, std::move(candidates)));
    }
    RocAccumulator accumulator;
    accumulator.add(scan);
    const EvaluationSummary summary = accumulator.summary();
    for (const Method method : {Method::vpod, Method::vpod_two_way}) {
        const MethodSummary& curve = summary.methods[static_cast<std::size_t>(method)];
        ASSERT_FALSE(curve.roc.empty());
        for (const RocPoint& point : curve.roc) {
            std::size_t true_positives = 0, false_positives = 0;
            for (const ClusterRecord& cluster : scan.clusters) {
                const std::optional<std::string> given = classify(cluster, method, point.threshold);
                if (!given) continue;
                if (cluster.truth.furniture_class) true_positives += *given == *cluster.truth.furniture_class;
                else false_positives += is_furniture_class(*given);
            }
            EXPECT_EQ(point.true_positives, true_positives) << method_name(method) << " at " << point.threshold;
            EXPECT_EQ(point.false_positives, false_positives) << method_name(method) << " at " << point.threshold;
        }
    }
}

TEST(RocAccumulator, NoClustersGiveZeroRatesNotNaN) {
    RocAccumulator accumulator;
    accumulator.add({});
    const EvaluationSummary summary = accumulator.summary();
    EXPECT_EQ(summary.scans, 1u);
    EXPECT_EQ(summary.max_possible_tpr, 0.0);
    for (const MethodSummary& method : summary.methods) {
        EXPECT_TRUE(method.roc.empty());
        EXPECT_EQ(method.auc, 0.0);
    }
}

TEST(PoseFound, PositionAndYawModuloTheObjectsSymmetry) {
    TruthObject table{1, "table", {{2, 1, 0}, 0.3f}, 2};
    EXPECT_TRUE(pose_found({{2.1f, 1.05f, 0.02f}, 0.3f + std::numbers::pi_v<float>}, table));  // turned 180 deg
    EXPECT_FALSE(pose_found({{2.1f, 1.12f, 0}, 0.3f}, table));                                 // 16 cm off
    table.symmetry = 1;
    EXPECT_FALSE(pose_found({{2, 1, 0}, 0.3f + std::numbers::pi_v<float>}, table));
    EXPECT_TRUE(pose_found({{2, 1, 0}, 0.3f + 19 * kRadPerDeg}, table));
    EXPECT_FALSE(pose_found({{2, 1, 0}, 0.3f - 21 * kRadPerDeg}, table));
    EXPECT_TRUE(pose_found({{2, 1, 0}, 0.3f + 2 * std::numbers::pi_v<float> - 5 * kRadPerDeg}, table));  // wraps
    table.symmetry = 0;
    EXPECT_TRUE(pose_found({{2, 1, 0}, 2.0f}, table));
}

TEST(YawError, IsTheTurnLeftModuloTheSymmetry) {
    TruthObject chair{1, "chair", {{0, 0, 0}, 0.3f}, 1};
    EXPECT_NEAR(yaw_error_deg({{}, 0.3f - 30 * kRadPerDeg}, chair), 30, 1e-3);
    EXPECT_NEAR(yaw_error_deg({{}, 0.3f + 190 * kRadPerDeg}, chair), 170, 1e-3);
    chair.symmetry = 2;
    EXPECT_NEAR(yaw_error_deg({{}, 0.3f + 190 * kRadPerDeg}, chair), 10, 1e-3);
    EXPECT_NEAR(yaw_error_deg({{}, 0.3f + 90 * kRadPerDeg}, chair), 90, 1e-3);
    chair.symmetry = 0;
    EXPECT_EQ(yaw_error_deg({{}, 2.0f}, chair), 0);
}

// ---- object level on hand-made records ----

/// A verified candidate (both scorings) of `object_class` that places the object at `pose`.
CandidateRecord posed(const char* object_class, FloorPose pose, float distance = 10) {
    CandidateRecord c = candidate(distance, object_class, true, true, 0.8, 0.8);
    c.object_pose = pose;
    return c;
}

/// A kept cluster whose truth is object `object` of `type` (furniture of `furniture_class`, or
/// non-furniture for nullopt), with its candidates.
ClusterRecord cluster_on(std::uint32_t object, const char* type, std::optional<std::string> furniture_class,
                         std::vector<CandidateRecord> candidates) {
    ClusterRecord cluster = make_cluster(std::move(furniture_class), true, std::nullopt, std::nullopt, std::move(candidates));
    cluster.truth.object = object;
    cluster.truth.share = 0.9;
    cluster.truth.object_type = type;
    return cluster;
}

TruthFurniture furniture(std::uint32_t label, const char* object_class, const char* type, FloorPose pose, int symmetry,
                         bool seen = true) {
    return {TruthObject{label, object_class, pose, symmetry, type}, seen, seen};
}

std::vector<DetectionOutcome> outcomes(const ScanRecord& scan, Method method = Method::vpod_two_way) {
    const std::optional<std::vector<ObjectDetection>> detections = object_detections(scan, method_config(method));
    EXPECT_TRUE(detections.has_value());
    std::vector<DetectionOutcome> found;
    for (const ObjectDetection& detection : detections.value_or(std::vector<ObjectDetection>{}))
        found.push_back(detection.outcome);
    return found;
}

ObjectLevel object_level(const std::vector<ScanRecord>& scans, Method method = Method::vpod_two_way) {
    RocAccumulator accumulator;
    for (const ScanRecord& scan : scans) accumulator.add(scan);
    return accumulator.summary().objects[static_cast<std::size_t>(method)];
}

using Outcome = DetectionOutcome;

TEST(ObjectLevel, AChairIsFoundWithinToleranceOnceAndASecondDetectionIsADuplicate) {
    const FloorPose chair{{2, 1, 0}, 0.3f};
    ScanRecord scan;
    scan.furniture = {furniture(1, "chair", "office_chair", chair, 1)};
    // The chair split in two clusters, both detected: 10 cm and 15 deg off, then 5 cm off.
    scan.clusters = {cluster_on(1, "office_chair", "chair", {posed("chair", {{2.1f, 1, 0}, 0.3f + 15 * kRadPerDeg})}),
                     cluster_on(1, "office_chair", "chair", {posed("chair", {{2.05f, 1, 0}, 0.3f})})};
    EXPECT_EQ(outcomes(scan), (std::vector<Outcome>{Outcome::found, Outcome::duplicate}));
    const std::optional<std::vector<ObjectDetection>> detections = object_detections(scan, method_config(Method::vpod));
    ASSERT_TRUE(detections && detections->size() == 2);
    EXPECT_EQ((*detections)[0].object, std::optional<std::size_t>(0));
    EXPECT_EQ((*detections)[1].object, std::optional<std::size_t>(0));  // the same chair

    const ObjectLevel level = object_level({scan});
    EXPECT_EQ(level.scans, 1u);
    EXPECT_EQ(level.objects, (ObjectCounts{1, 1, 1}));
    EXPECT_DOUBLE_EQ(level.objects.recall(), 1.0);
    EXPECT_EQ(level.detections, (DetectionCounts{2, 1, 0, 0, 0}));
    EXPECT_EQ(level.detections.false_furniture(), 1u);
    EXPECT_EQ(level.false_furniture_on, (std::map<std::string, std::size_t>{{"office_chair", 1}}));

    // 16 cm off is not found: the chair is missed and the detection is of its class, pose off.
    scan.clusters = {cluster_on(1, "office_chair", "chair", {posed("chair", {{2.16f, 1, 0}, 0.3f})})};
    EXPECT_EQ(outcomes(scan), std::vector<Outcome>{Outcome::wrong_pose});
    EXPECT_EQ(object_level({scan}).objects, (ObjectCounts{1, 1, 0}));
}

TEST(ObjectLevel, YawIsComparedModuloTheObjectsSymmetry) {
    const float half_turn = std::numbers::pi_v<float>;
    ScanRecord scan;
    scan.furniture = {furniture(1, "chair", "office_chair", {{1, 0, 0}, 0}, 1),
                      furniture(2, "table", "four_leg_table", {{3, 0, 0}, 0}, 2),
                      furniture(3, "table", "round_table", {{5, 0, 0}, 0}, 0)};
    // Each detected turned half a turn (the round table by 100 deg): a chair has a front, a
    // rectangular table looks the same, a round one any way.
    scan.clusters = {cluster_on(1, "office_chair", "chair", {posed("chair", {{1, 0, 0}, half_turn})}),
                     cluster_on(2, "four_leg_table", "table", {posed("table", {{3, 0, 0}, half_turn})}),
                     cluster_on(3, "round_table", "table", {posed("table", {{5, 0, 0}, 100 * kRadPerDeg})})};
    EXPECT_EQ(outcomes(scan), (std::vector<Outcome>{Outcome::wrong_pose, Outcome::found, Outcome::found}));
    const ObjectLevel level = object_level({scan});
    EXPECT_EQ(level.objects_by_class.at("chair"), (ObjectCounts{1, 1, 0}));
    EXPECT_EQ(level.objects_by_class.at("table"), (ObjectCounts{2, 2, 2}));
    EXPECT_EQ(level.detections_by_class.at("chair"), (DetectionCounts{1, 0, 0, 0, 1}));
    EXPECT_EQ(level.detections_by_class.at("table"), (DetectionCounts{2, 0, 0, 0, 0}));
}

TEST(ObjectLevel, DetectionsThatMatchNoObjectAreJudgedByTheirClustersTruth) {
    ScanRecord scan;
    scan.furniture = {furniture(1, "chair", "office_chair", {{1, 0, 0}, 0}, 1),
                      furniture(2, "table", "desk", {{3, 0, 0}, 0}, 2)};
    scan.clusters = {
        cluster_on(5, "box", std::nullopt, {posed("chair", {{6, 2, 0}, 0})}),          // a chair on a box
        cluster_on(1, "office_chair", "chair", {posed("table", {{1, 0, 0}, 0})}),      // the chair called a table
        cluster_on(0, "", std::nullopt, {posed("table", {{0, 4, 0}, 0})}),             // a table on the floor
        // A chair and table merged (non-furniture) whose detection does put the table right.
        cluster_on(2, "desk", std::nullopt, {posed("table", {{3.02f, 0, 0}, 0})})};
    EXPECT_EQ(outcomes(scan), (std::vector<Outcome>{Outcome::not_furniture, Outcome::wrong_class,
                                                    Outcome::not_furniture, Outcome::found}));
    const ObjectLevel level = object_level({scan});
    EXPECT_EQ(level.objects, (ObjectCounts{2, 2, 1}));
    EXPECT_EQ(level.detections, (DetectionCounts{4, 0, 2, 1, 0}));
    EXPECT_EQ(level.false_furniture_on,
              (std::map<std::string, std::size_t>{{"", 1}, {"box", 1}, {"office_chair", 1}}));
}

TEST(ObjectLevel, OnlyKeptClustersWithAVerifiedChairOrTableAreDetections) {
    ScanRecord scan;
    scan.furniture = {furniture(1, "chair", "office_chair", {{1, 0, 0}, 0}, 1)};
    ClusterRecord dropped = cluster_on(1, "office_chair", "chair", {posed("chair", {{1, 0, 0}, 0})});
    dropped.kept = false;
    CandidateRecord refused = candidate(10, "chair", false, false, 0.2, 0.1);
    refused.object_pose = FloorPose{{1, 0, 0}, 0};
    scan.clusters = {dropped, cluster_on(1, "office_chair", "chair", {refused}),
                     cluster_on(4, "sofa", std::nullopt, {posed("sofa", {{1, 0, 0}, 0})})};
    EXPECT_TRUE(outcomes(scan).empty());
    const ObjectLevel level = object_level({scan});
    EXPECT_EQ(level.objects, (ObjectCounts{1, 1, 0}));
    EXPECT_EQ(level.detections.detections, 0u);
}

TEST(ObjectLevel, AnObjectNeverSeenIsInTheTotalAndCannotBeFound) {
    ScanRecord scan;
    scan.furniture = {furniture(1, "chair", "office_chair", {{1, 0, 0}, 0}, 1, false),
                      furniture(2, "chair", "office_chair", {{3, 0, 0}, 0}, 1)};
    // Detected where the hidden chair stands, from a cluster of the other chair's points.
    scan.clusters = {cluster_on(2, "office_chair", "chair", {posed("chair", {{1, 0, 0}, 0})})};
    EXPECT_EQ(outcomes(scan), std::vector<Outcome>{Outcome::wrong_pose});
    const ObjectLevel level = object_level({scan});
    EXPECT_EQ(level.objects, (ObjectCounts{2, 1, 0}));
    RocAccumulator accumulator;
    accumulator.add(scan);
    EXPECT_EQ(accumulator.summary().furniture_total, 2u);
    EXPECT_EQ(accumulator.summary().furniture_seen, 1u);
}

TEST(ObjectLevel, ADetectionBelongsToTheNearestObjectItMatches) {
    ScanRecord scan;
    scan.furniture = {furniture(1, "chair", "stool", {{1, 0, 0}, 0}, 0), furniture(2, "chair", "stool", {{1.2f, 0, 0}, 0}, 0)};
    scan.clusters = {cluster_on(2, "stool", "chair", {posed("chair", {{1.12f, 0, 0}, 0})}),
                     cluster_on(1, "stool", "chair", {posed("chair", {{1.02f, 0, 0}, 0})})};
    const std::optional<std::vector<ObjectDetection>> detections = object_detections(scan, method_config(Method::vpod_two_way));
    ASSERT_TRUE(detections && detections->size() == 2);
    EXPECT_EQ((*detections)[0].object, std::optional<std::size_t>(1));
    EXPECT_EQ((*detections)[1].object, std::optional<std::size_t>(0));
    EXPECT_EQ(object_level({scan}).objects, (ObjectCounts{2, 2, 2}));
}

TEST(ObjectLevel, ScansWhoseCandidatesCarryNoPoseAreLeftOut) {
    ScanRecord posed_scan, unposed;
    posed_scan.furniture = unposed.furniture = {furniture(1, "chair", "office_chair", {{1, 0, 0}, 0}, 1)};
    posed_scan.clusters = {cluster_on(1, "office_chair", "chair", {posed("chair", {{1, 0, 0}, 0})})};
    unposed.clusters = {cluster_on(1, "office_chair", "chair", {candidate(10, "chair", true, true, 0.8, 0.8)})};
    EXPECT_FALSE(object_detections(unposed, method_config(Method::vpod_two_way)));
    ScanRecord vfh = posed_scan;
    vfh.clusters[0].nearest_full = NearestModel{10, "chair"};
    EXPECT_FALSE(object_detections(vfh, method_config(Method::vfh_full)));  // VFH places nothing
    const ObjectLevel level = object_level({posed_scan, unposed});
    EXPECT_EQ(level.scans, 1u);
    EXPECT_EQ(level.objects, (ObjectCounts{1, 1, 1}));
}

/// Three scans with every outcome, over three types.
std::vector<ScanRecord> object_scans() {
    std::vector<ScanRecord> scans(3);
    scans[0].furniture = {furniture(1, "chair", "office_chair", {{1, 0, 0}, 0}, 1),
                          furniture(2, "chair", "stool", {{2, 0, 0}, 0}, 0),
                          furniture(3, "table", "desk", {{4, 0, 0}, 0}, 2)};
    scans[0].clusters = {cluster_on(1, "office_chair", "chair", {posed("chair", {{1, 0, 0}, 0.1f})}),
                         cluster_on(2, "stool", "chair", {posed("table", {{2, 0, 0}, 0})}),
                         cluster_on(3, "desk", "table", {posed("table", {{4, 0, 0}, 0})}),
                         cluster_on(3, "desk", "table", {posed("table", {{4.1f, 0, 0}, 0})})};
    scans[1].furniture = {furniture(1, "chair", "office_chair", {{1, 1, 0}, 0}, 1),
                          furniture(2, "chair", "stool", {{3, 1, 0}, 0}, 0, false)};
    scans[1].clusters = {cluster_on(1, "office_chair", "chair", {posed("chair", {{1, 1, 0}, 1.0f})}),
                         cluster_on(7, "box", std::nullopt, {posed("chair", {{5, 5, 0}, 0})})};
    scans[2].furniture = {furniture(1, "chair", "stool", {{0, 2, 0}, 0}, 0)};
    scans[2].clusters = {cluster_on(1, "stool", "chair", {posed("chair", {{0, 2.1f, 0}, 2.0f})})};
    return scans;
}

TEST(ObjectLevel, CountsPerClassAndTypeOverScans) {
    const ObjectLevel level = object_level(object_scans());
    EXPECT_EQ(level.scans, 3u);
    EXPECT_EQ(level.objects, (ObjectCounts{6, 5, 3}));
    EXPECT_EQ(level.objects_by_class.at("chair"), (ObjectCounts{5, 4, 2}));
    EXPECT_EQ(level.objects_by_class.at("table"), (ObjectCounts{1, 1, 1}));
    using Type = std::pair<std::string, std::string>;
    EXPECT_EQ(level.objects_by_type, (std::map<Type, ObjectCounts>{{{"chair", "office_chair"}, {2, 2, 1}},
                                                                   {{"chair", "stool"}, {3, 2, 1}},
                                                                   {{"table", "desk"}, {1, 1, 1}}}));
    // Scan 0: a duplicate table and a stool called a table; scan 1: a chair turned 57 deg and
    // one on a box.
    EXPECT_EQ(level.detections, (DetectionCounts{7, 1, 1, 1, 1}));
    EXPECT_EQ(level.detections_by_class.at("table"), (DetectionCounts{3, 1, 0, 1, 0}));
    EXPECT_EQ(level.detections_by_class.at("chair"), (DetectionCounts{4, 0, 1, 0, 1}));
    EXPECT_EQ(level.false_furniture_on,
              (std::map<std::string, std::size_t>{{"box", 1}, {"desk", 1}, {"office_chair", 1}, {"stool", 1}}));
}

TEST(ObjectLevel, ShardsInAnyOrderGiveTheObjectLevelOfOneRun) {
    const std::vector<ScanRecord> scans = object_scans();
    const ObjectLevel one_run = object_level(scans);
    // Shards {2} and {0, 1}, read one after the other as vpod eval merge does, either way round.
    EXPECT_EQ(object_level({scans[2], scans[0], scans[1]}), one_run);
    EXPECT_EQ(object_level({scans[1], scans[0], scans[2]}), one_run);
    for (const Method m : kObjectLevelMethods) EXPECT_EQ(object_level({scans[2], scans[1], scans[0]}, m), object_level(scans, m));
}

// ---- candidate recall ----

/// A database of two chair and two table entries (no histograms: class_rank reads classes alone).
ModelDatabase two_class_database() {
    ModelDatabase db;
    db.classes = {"chair", "table"};
    for (const std::uint32_t class_id : {0u, 0u, 1u, 1u}) {
        ModelEntry entry;
        entry.class_id = class_id;
        db.entries.push_back(entry);
    }
    return db;
}

TEST(ClassRank, IsThePlaceOfTheFirstEntryOfTheClassInTheRanking) {
    const ModelDatabase db = two_class_database();
    const std::vector<Match> tables_first{{2, 1.0f}, {3, 1.5f}, {0, 2.0f}, {1, 2.5f}};
    EXPECT_EQ(class_rank(db, tables_first, "table"), std::optional<std::uint32_t>(1));
    EXPECT_EQ(class_rank(db, tables_first, "chair"), std::optional<std::uint32_t>(3));
    const std::vector<Match> tables_only{{3, 0.5f}, {2, 1.0f}};
    EXPECT_EQ(class_rank(db, tables_only, "chair"), std::nullopt);
    EXPECT_EQ(class_rank(db, {}, "table"), std::nullopt);
}

/// A kept furniture cluster of `type` whose class first comes at `rank`; without a VFH when
/// `described` is false.
ClusterRecord ranked(const char* type, const char* furniture_class, std::optional<std::uint32_t> rank,
                     bool described = true) {
    ClusterRecord cluster = cluster_on(1, type, furniture_class, {});
    if (described) cluster.nearest_full = cluster.nearest_any = NearestModel{10, furniture_class};
    cluster.class_rank = rank;
    return cluster;
}

std::vector<ScanRecord> ranked_scans() {
    std::vector<ScanRecord> scans(2);
    ClusterRecord dropped = ranked("office_chair", "chair", 1);
    dropped.kept = false;
    ClusterRecord clutter = cluster_on(7, "box", std::nullopt, {});
    clutter.nearest_full = clutter.nearest_any = NearestModel{10, "chair"};
    scans[0].clusters = {ranked("office_chair", "chair", 1),   ranked("office_chair", "chair", 5),
                         ranked("round_table", "table", 20),   ranked("round_table", "table", std::nullopt, false),
                         ranked("office_chair", "chair", std::nullopt), std::move(dropped), std::move(clutter)};
    scans[1].clusters = {ranked("round_table", "table", 32)};
    return scans;
}

TEST(CandidateRecall, CountsKeptFurnitureClustersWithinEachDepthOverallAndByType) {
    const CandidateRecall recall = candidate_recall(ranked_scans());
    // The dropped chair and the box are not counted; the table without a VFH and the chair
    // whose class is not among the first 32 are misses at every depth.
    EXPECT_EQ(recall.overall, (RecallCounts{6, 1, {1, 1, 2, 2, 4}}));
    EXPECT_EQ(recall.by_type, (std::map<std::string, RecallCounts>{{"office_chair", {3, 0, {1, 1, 2, 2, 2}}},
                                                                   {"round_table", {3, 1, {0, 0, 0, 0, 2}}}}));
    EXPECT_DOUBLE_EQ(recall.overall.recall(0), 1.0 / 6);
    EXPECT_DOUBLE_EQ(recall.overall.recall(4), 4.0 / 6);
    EXPECT_DOUBLE_EQ(recall.by_type.at("round_table").recall(4), 2.0 / 3);
    EXPECT_EQ(RecallCounts{}.recall(0), 0.0);
}

TEST(CandidateRecall, TheAccumulatorsSummaryIsThatOfItsScans) {
    const std::vector<ScanRecord> scans = ranked_scans();
    RocAccumulator accumulator;
    for (const ScanRecord& scan : scans) accumulator.add(scan);
    EXPECT_EQ(accumulator.summary().candidate_recall, candidate_recall(scans));
    EXPECT_EQ(accumulator.summary().candidate_recall.overall.clusters, 6u);
}

// ---- hand-built scenes, detected with the chairs-only database ----

struct Evaluated {
    test::SceneScan scene;
    ScanRecord record;
};

/// Scans `objects` (labels 1, 2, ... in order) and makes its record, the prefilter's drops reported.
Evaluated evaluate(std::vector<scanner::SceneObject> objects, DetectorConfig config = {}) {
    std::vector<TruthObject> truth;
    for (std::size_t i = 0; i < objects.size(); ++i)
        truth.push_back({static_cast<std::uint32_t>(i + 1), std::string(scanner::class_name(objects[i].object_class)),
                         {objects[i].position, objects[i].yaw_deg * kRadPerDeg}, 1});
    Evaluated evaluated{test::scan_scene(std::move(objects)), {}};
    config.report_prefiltered = true;
    const Detector detector(test::chair_database(), config);
    const DetectionResult result = detector.detect(evaluated.scene.scan.cloud.points, evaluated.scene.sensor_pose);
    evaluated.record = make_scan_record(detector, result, evaluated.scene.scan.cloud.label, truth);
    return evaluated;
}

/// The record of the cluster whose truth is object `label`.
const ClusterRecord* cluster_of(const ScanRecord& record, std::uint32_t label) {
    for (const ClusterRecord& cluster : record.clusters)
        if (cluster.truth.object == label && cluster.truth.share > 0.5) return &cluster;
    return nullptr;
}

scanner::SceneObject placed(scanner::SceneObject object, Eigen::Vector3f position, float yaw_deg) {
    object.position = position;
    object.yaw_deg = yaw_deg;
    return object;
}

scanner::SceneObject builtin(const char* type, scanner::BuiltinParams params = {}) {
    scanner::SceneObject object;
    object.source = scanner::BuiltinSource{type, std::move(params)};
    object.object_class = scanner::find_builtin(type)->object_class;
    return object;
}

TEST(EvaluationScenes, ALoneChairIsFoundByEveryMethodWithItsPose) {
    const Evaluated e = evaluate({placed(test::reference_chair(), {2.2f, 0.6f, 0}, 200)});
    const ClusterRecord* chair = cluster_of(e.record, 1);
    ASSERT_NE(chair, nullptr);
    EXPECT_EQ(chair->truth.furniture_class, std::optional<std::string>("chair"));
    EXPECT_TRUE(chair->kept);
    for (std::size_t m = 0; m < kMethods; ++m)
        EXPECT_EQ(classify(*chair, static_cast<Method>(m), kInf), std::optional<std::string>("chair"))
            << method_name(static_cast<Method>(m));
    ASSERT_EQ(e.record.furniture.size(), 1u);
    EXPECT_TRUE(e.record.furniture[0].own_cluster);

    RocAccumulator accumulator;
    accumulator.add(e.record);
    const EvaluationSummary summary = accumulator.summary();
    EXPECT_EQ(summary.max_possible_tpr, 1.0);
    for (const Method m : {Method::vpod, Method::vpod_two_way}) {
        EXPECT_EQ(summary.methods[static_cast<std::size_t>(m)].best_tpr, 1.0);
        const ObjectLevel& level = summary.objects[static_cast<std::size_t>(m)];
        EXPECT_EQ(level.scans, 1u);
        EXPECT_EQ(level.objects, (ObjectCounts{1, 1, 1})) << method_name(m);
        EXPECT_EQ(level.detections.false_furniture(), 0u) << method_name(m);
    }
}

TEST(EvaluationScenes, TheChairsClassRankIsOneAndATableHasNoneInAChairsOnlyDatabase) {
    const Evaluated e = evaluate({placed(test::reference_chair(), {2.2f, 0.6f, 0}, 200),
                                  placed(builtin("round_table"), {2.4f, -1.4f, 0}, 0),
                                  placed(builtin("board", {{"width", 0.44}, {"height", 0.45}}), {2.0f, 2.2f, 0}, 180)});
    const ClusterRecord* chair = cluster_of(e.record, 1);
    const ClusterRecord* table = cluster_of(e.record, 2);
    const ClusterRecord* board = cluster_of(e.record, 3);
    ASSERT_NE(chair, nullptr);
    ASSERT_NE(table, nullptr);
    ASSERT_NE(board, nullptr);
    EXPECT_EQ(chair->class_rank, std::optional<std::uint32_t>(1));
    ASSERT_EQ(table->truth.furniture_class, std::optional<std::string>("table"));
    ASSERT_TRUE(table->nearest_full.has_value());  // described, and still no table to rank
    EXPECT_EQ(table->class_rank, std::nullopt);
    ASSERT_TRUE(board->nearest_full.has_value());
    EXPECT_EQ(board->class_rank, std::nullopt);  // not furniture
}

TEST(EvaluationScenes, AChairBehindAWallIsFoundByPartialModelsAndTheWallByNone) {
    // The wall segment hides the chair's right half from the sensor (at the origin, facing +x).
    const Evaluated e = evaluate({placed(test::reference_chair(), {2.8f, 0.25f, 0}, 180),
                                  placed(builtin("wall", {{"width", 1.2}, {"height", 2.2}}), {1.8f, -0.55f, 0}, 0)});
    const ClusterRecord* chair = cluster_of(e.record, 1);
    const ClusterRecord* wall = cluster_of(e.record, 2);
    ASSERT_NE(chair, nullptr);
    ASSERT_NE(wall, nullptr);
    EXPECT_FALSE(wall->truth.furniture_class.has_value());
    // Partial models match the half chair more closely than any full model does.
    ASSERT_TRUE(chair->nearest_any && chair->nearest_full);
    EXPECT_LT(chair->nearest_any->distance, chair->nearest_full->distance);
    EXPECT_EQ(classify(*chair, Method::vpod_two_way, kInf), std::optional<std::string>("chair"));
    // With chairs the only class, VFH calls the wall a chair at a loose enough threshold;
    // verification does not.
    EXPECT_EQ(classify(*wall, Method::vfh_full, kInf), std::optional<std::string>("chair"));
    EXPECT_FALSE(classify(*wall, Method::vpod_two_way, kInf));
}

TEST(EvaluationScenes, ABoardLikeAChairBackFoolsVfhButNotVpod) {
    const Evaluated e = evaluate({placed(builtin("board", {{"width", 0.44}, {"height", 0.45}}), {2.0f, -0.3f, 0}, 180)});
    const ClusterRecord* board = cluster_of(e.record, 1);
    ASSERT_NE(board, nullptr);
    EXPECT_TRUE(board->kept);
    EXPECT_FALSE(board->truth.furniture_class.has_value());
    for (const Method m : {Method::vfh_full, Method::vfh_full_prefilter, Method::vfh_partial})
        EXPECT_EQ(classify(*board, m, kInf), std::optional<std::string>("chair")) << method_name(m);
    EXPECT_FALSE(classify(*board, Method::vpod, kInf));
    EXPECT_FALSE(classify(*board, Method::vpod_two_way, kInf));
    // Partial models bring the false positive in at a tighter threshold than full models.
    EXPECT_LT(board->nearest_any->distance, board->nearest_full->distance);
}

TEST(EvaluationScenes, AWallAChairFitsInsideIsLeftToThePrefilter) {
    const Evaluated e = evaluate({placed(builtin("wall", {{"width", 4.0}, {"height", 2.6}}), {3.0f, 0, 0}, 0)});
    const ClusterRecord* wall = cluster_of(e.record, 1);
    ASSERT_NE(wall, nullptr);
    EXPECT_FALSE(wall->kept);
    EXPECT_TRUE(wall->candidates.empty());
    EXPECT_EQ(classify(*wall, Method::vfh_full, kInf), std::optional<std::string>("chair"));
    for (const Method m : {Method::vfh_full_prefilter, Method::vfh_partial, Method::vpod, Method::vpod_two_way})
        EXPECT_FALSE(classify(*wall, m, kInf)) << method_name(m);
    EXPECT_TRUE(e.record.furniture.empty());
}

}  // namespace
}  // namespace vpod
