#include "vpod/engine/detector.hpp"
#include "vpod/engine/evaluation.hpp"

#include "../support/chair_scenes.hpp"

#include "vpod/scanner/furniture.hpp"
#include "vpod/scanner/mesh_ops.hpp"
#include "vpod/scanner/scanner.hpp"
#include "vpod/scanner/scene.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

using test::chair_database;
using test::chair_detector;
using test::detection_of;
using test::reference_chair;
using test::scan_scene;
using test::SceneScan;

const SceneScan& lone_chair_scan() {
    static const SceneScan scan = [] {
        scanner::SceneObject chair = reference_chair();
        chair.position = {2.2f, 0.6f, 0.0f};
        chair.yaw_deg = 200;  // neither a model rotation (22.5 deg steps) nor facing the sensor
        return scan_scene({chair});
    }();
    return scan;
}

TEST(Detector, FindsALoneChairWithItsPose) {
    const SceneScan& scene = lone_chair_scan();
    const DetectionResult result = chair_detector().detect(scene.scan.cloud.points, scene.sensor_pose);
    ASSERT_EQ(result.detections.size(), 1u);
    const Detection* chair = detection_of(result, scene.scan, 1);
    ASSERT_NE(chair, nullptr);
    ASSERT_TRUE(chair->object_class.has_value());
    EXPECT_EQ(*chair->object_class, "chair");
    const Candidate* best = chair->best_candidate();
    ASSERT_NE(best, nullptr);
    EXPECT_EQ(best->verdict, CandidateVerdict::verified);
    EXPECT_GE(best->score, chair_detector().config().decision.min_score);
    EXPECT_GE(best->two_way_score, chair_detector().config().decision.min_two_way_score);
    EXPECT_GE(best->unoccluded_points, 500u);
    EXPECT_LT(best->tilt_deg, 5.0);

    // Object frame -> model frame -> world, against the truth.
    const std::optional<Eigen::Isometry3f>& object_pose = chair_detector().database().full_models[best->full_model].object_pose;
    ASSERT_TRUE(object_pose.has_value());
    const Eigen::Matrix4f object_to_world = best->pose * object_pose->matrix();
    const Eigen::Isometry3f truth = scanner::object_pose({2.2f, 0.6f, 0.0f}, 200);
    EXPECT_LT((object_to_world.topRightCorner<2, 1>() - truth.translation().head<2>()).norm(), 0.05f);
    EXPECT_NEAR(object_to_world(2, 3), 0.0f, 0.03f);
    const Eigen::Vector3f front = object_to_world.topLeftCorner<3, 3>().col(0);
    const double yaw_error = std::acos(std::clamp<double>(front.dot(truth.linear().col(0)), -1, 1)) * kDegPerRad;
    EXPECT_LT(yaw_error, 8.0);

    // Every point of the chair the segmentation kept is in the detection's input indices.
    std::size_t chair_points = 0;
    for (std::uint32_t i : chair->points) chair_points += scene.scan.cloud.label[i] == 1;
    EXPECT_GT(chair_points, scene.scan.points_per_label.at(1) * 9 / 10);
    EXPECT_GT(result.timing.total_ms, 0.0);
}

/// A round-table database, as chair_database is built.
const ModelDatabase& round_table_database() {
    static const ModelDatabase database = [] {
        scanner::SceneObject table;
        table.source = scanner::BuiltinSource{"round_table", {}};
        table.object_class = scanner::ObjectClass::table;
        return test::one_object_database(table, "table", "round_table");
    }();
    return database;
}

/// A round table whose column between 0.35 and 0.65 m is taken out of the scan, as a chair in
/// front of it would hide it: the top (with the column's last 6 cm) and the foot become two
/// clusters.
struct CutRoundTable {
    SceneScan scene;
    Points points;

    CutRoundTable() : scene(scan_scene({[] {
                          scanner::SceneObject table;
                          table.source = scanner::BuiltinSource{"round_table", {}};
                          table.object_class = scanner::ObjectClass::table;
                          table.position = {2.3f, -0.4f, 0.0f};
                          return table;
                      }()})),
                      points(scene.scan.cloud.points) {
        for (Eigen::Index i = 0; i < points.cols(); ++i)
            if (points(2, i) > 0.35f && points(2, i) < 0.65f)
                points.col(i).setConstant(std::numeric_limits<float>::quiet_NaN());
    }
};

TEST(Detector, ARoundTablesTopAndFootCutApartAreVerifiedAsOneTable) {
    const CutRoundTable table;
    DetectorConfig apart = detector_defaults(round_table_database());
    apart.merge_stacked.reset();
    const DetectionResult parts = Detector(round_table_database(), apart).detect(table.points, table.scene.sensor_pose);
    ASSERT_EQ(parts.detections.size(), 2u);
    for (const Detection& part : parts.detections) {
        EXPECT_TRUE(part.merged_clusters.empty());
        const auto of_table = std::count_if(part.points.begin(), part.points.end(),
                                            [&](std::uint32_t i) { return table.scene.scan.cloud.label[i] == 1; });
        EXPECT_EQ(static_cast<std::size_t>(of_table), part.points.size());
    }

    const Detector merging(round_table_database());
    ASSERT_TRUE(merging.config().merge_stacked.has_value());
    const DetectionResult whole = merging.detect(table.points, table.scene.sensor_pose);
    ASSERT_EQ(whole.detections.size(), 1u);
    const Detection& merged = whole.detections[0];
    EXPECT_EQ(merged.cluster, parts.detections[0].cluster);
    EXPECT_EQ(merged.merged_clusters, (std::vector<std::uint32_t>{parts.detections[1].cluster}));
    ASSERT_TRUE(merged.object_class.has_value());
    EXPECT_EQ(*merged.object_class, "table");
    Indices both;
    std::merge(parts.detections[0].points.begin(), parts.detections[0].points.end(), parts.detections[1].points.begin(),
               parts.detections[1].points.end(), std::back_inserter(both));
    EXPECT_EQ(merged.points, both);
    const Candidate* best = merged.best_candidate();
    ASSERT_NE(best, nullptr);
    // The top alone is a table too, and the pair explains more of the segmented scan than it.
    const SegmentedScan segmented = segment_scan(table.points, merging.config().segmentation);
    const auto segmented_size = [&](std::uint32_t id) { return static_cast<double>(segmented.clusters[id - 1].indices.size()); };
    const Detection& top = parts.detections[0];
    ASSERT_TRUE(top.object_class.has_value());
    EXPECT_GT(best->two_way_score * (segmented_size(top.cluster) + segmented_size(parts.detections[1].cluster)),
              top.best_candidate()->two_way_score * segmented_size(top.cluster));
    // The same on one thread.
    DetectorConfig one_thread = merging.config();
    one_thread.threads = 1;
    const DetectionResult again = Detector(round_table_database(), one_thread).detect(table.points, table.scene.sensor_pose);
    ASSERT_EQ(again.detections.size(), 1u);
    EXPECT_EQ(again.detections[0].points, merged.points);
    EXPECT_EQ(again.detections[0].object_class, merged.object_class);
    ASSERT_EQ(again.detections[0].best, merged.best);
    EXPECT_EQ(again.detections[0].best_candidate()->score, best->score);
    EXPECT_EQ(again.detections[0].best_candidate()->two_way_score, best->two_way_score);
}

TEST(Detector, APartThePrefilterDropsAloneJoinsItsPairWhetherReportedOrNot) {
    // With clusters allowed to start at most 0.6 m up, the top (from 0.65 m) is dropped alone,
    // but the pair stands on the floor: detect (the top unreported) and an evaluation's run
    // (every cluster reported) merge it the same way.
    const CutRoundTable table;
    DetectorConfig config = detector_defaults(round_table_database());
    config.segmentation.prefilter.max_bottom_above_floor = 0.6f;
    const DetectionResult plain = Detector(round_table_database(), config).detect(table.points, table.scene.sensor_pose);
    config.report_prefiltered = true;
    const DetectionResult reported = Detector(round_table_database(), config).detect(table.points, table.scene.sensor_pose);
    ASSERT_EQ(plain.detections.size(), 1u);
    ASSERT_EQ(reported.detections.size(), 1u);
    for (const DetectionResult* result : {&plain, &reported}) {
        const Detection& merged = result->detections[0];
        EXPECT_EQ(merged.merged_clusters.size(), 1u);
        EXPECT_EQ(merged.prefilter, PrefilterVerdict::Kept);
        ASSERT_TRUE(merged.object_class.has_value());
        EXPECT_EQ(*merged.object_class, "table");
    }
    EXPECT_EQ(plain.detections[0].cluster, reported.detections[0].cluster);
    EXPECT_EQ(plain.detections[0].points, reported.detections[0].points);
    EXPECT_EQ(plain.detections[0].best, reported.detections[0].best);
    EXPECT_EQ(plain.detections[0].candidates.size(), reported.detections[0].candidates.size());
}

TEST(Detector, ClustersAreSegmentScansAndPointsIndexTheInput) {
    const SceneScan& scene = lone_chair_scan();
    const DetectionResult result = chair_detector().detect(scene.scan.cloud.points, scene.sensor_pose);
    const SegmentedScan segmented = segment_scan(scene.scan.cloud.points, chair_detector().config().segmentation);
    EXPECT_EQ(result.clusters_found, segmented.clusters.size());
    EXPECT_EQ(result.segmented_points, static_cast<std::size_t>(segmented.points.cols()));
    std::size_t kept = 0;
    for (std::size_t c = 0; c < segmented.clusters.size(); ++c) {
        if (segmented.clusters[c].verdict != PrefilterVerdict::Kept) continue;
        ASSERT_LT(kept, result.detections.size());
        EXPECT_EQ(result.detections[kept].cluster, c + 1);
        EXPECT_TRUE(result.detections[kept].centroid.isApprox(segmented.clusters[c].centroid));
        for (std::uint32_t i : result.detections[kept].points) ASSERT_LT(i, scene.scan.cloud.size());
        ++kept;
    }
    EXPECT_EQ(kept, result.detections.size());
}

TEST(Detector, ReportsPrefilteredClustersOnlyWhenAsked) {
    scanner::SceneObject chair = reference_chair();
    chair.position = {2.2f, 0.6f, 0.0f};
    scanner::SceneObject wall;
    wall.source = scanner::BuiltinSource{"wall", {{"width", 3.0}, {"height", 2.4}}};
    wall.position = {4.0f, 0.0f, 0.0f};  // along y, behind the chair
    const SceneScan scene = scan_scene({chair, wall});

    const DetectionResult kept_only = chair_detector().detect(scene.scan.cloud.points, scene.sensor_pose);
    DetectorConfig config = chair_detector().config();
    config.report_prefiltered = true;
    const DetectionResult all = Detector(chair_database(), config).detect(scene.scan.cloud.points, scene.sensor_pose);

    ASSERT_EQ(all.detections.size(), all.clusters_found);
    const Detection* wall_cluster = detection_of(all, scene.scan, 2);
    ASSERT_NE(wall_cluster, nullptr);
    EXPECT_EQ(wall_cluster->prefilter, PrefilterVerdict::TooLarge);
    EXPECT_TRUE(wall_cluster->vfh.has_value());
    EXPECT_TRUE(wall_cluster->candidates.empty());
    EXPECT_FALSE(wall_cluster->object_class.has_value());
    EXPECT_EQ(detection_of(kept_only, scene.scan, 2), nullptr);

    // The kept clusters come out the same either way.
    std::vector<const Detection*> kept;
    for (const Detection& detection : all.detections)
        if (detection.prefilter == PrefilterVerdict::Kept) kept.push_back(&detection);
    ASSERT_EQ(kept.size(), kept_only.detections.size());
    for (std::size_t i = 0; i < kept.size(); ++i) {
        EXPECT_EQ(kept[i]->cluster, kept_only.detections[i].cluster);
        EXPECT_EQ(kept[i]->vfh, kept_only.detections[i].vfh);
        EXPECT_EQ(kept[i]->object_class, kept_only.detections[i].object_class);
        EXPECT_EQ(kept[i]->candidates.size(), kept_only.detections[i].candidates.size());
    }
    const Detection* found = detection_of(kept_only, scene.scan, 1);
    ASSERT_NE(found, nullptr);
    ASSERT_TRUE(found->vfh.has_value());
    EXPECT_EQ(found->object_class, std::optional<std::string>("chair"));
}

TEST(Detector, AClusterTooSparseForNormalsIsStillProposedModelsByItsShape) {
    // Every 8th point of the chair: too far apart for 3 cm normals, close enough for a cluster.
    const Points& dense = lone_chair_scan().scan.cloud.points;
    Indices sparse;
    for (Eigen::Index i = 0; i < dense.cols(); i += 8) sparse.push_back(static_cast<std::uint32_t>(i));
    DetectorConfig config = chair_detector().config();
    config.segmentation.radius_outliers.reset();
    config.segmentation.clustering.min_points = 50;
    const DetectionResult result =
        Detector(chair_database(), config).detect(select_points(dense, sparse), lone_chair_scan().sensor_pose);
    ASSERT_EQ(result.detections.size(), 1u);
    const Detection& chair = result.detections[0];
    EXPECT_FALSE(chair.vfh.has_value());
    ASSERT_TRUE(chair.esf.has_value());
    EXPECT_EQ(chair.candidates.size(), config.retrieval.top_k);
    // The paper's ranking has nothing to compare it by.
    config.retrieval.ranking = Ranking::vfh;
    const DetectionResult by_vfh =
        Detector(chair_database(), config).detect(select_points(dense, sparse), lone_chair_scan().sensor_pose);
    ASSERT_EQ(by_vfh.detections.size(), 1u);
    EXPECT_TRUE(by_vfh.detections[0].candidates.empty());
}

TEST(Detector, ABoardTheSizeOfAChairBackIsNotAChair) {
    scanner::SceneObject board;
    board.source = scanner::BuiltinSource{"board", {{"width", 0.44}, {"height", 0.45}}};
    board.position = {2.0f, -0.3f, 0.0f};
    board.yaw_deg = 180;  // its face towards the sensor
    const SceneScan scene = scan_scene({board});
    const DetectionResult result = chair_detector().detect(scene.scan.cloud.points, scene.sensor_pose);
    const Detection* detection = detection_of(result, scene.scan, 1);
    ASSERT_NE(detection, nullptr);
    EXPECT_FALSE(detection->object_class.has_value());
    // The chair models were tried (VFH alone would have called it a chair) and refused.
    EXPECT_FALSE(detection->candidates.empty());
    for (const Candidate& candidate : detection->candidates)
        EXPECT_NE(candidate.verdict, CandidateVerdict::verified)
            << "entry " << candidate.entry << ": score " << candidate.score << ", two-way " << candidate.two_way_score
            << ", floor offset " << candidate.floor_offset;
}

TEST(Detector, CameraFrameCloudsGiveTheWorldFramesAnswer) {
    const SceneScan& scene = lone_chair_scan();
    // A camera 1.5 m up, looking along the world's x and pitched 20 deg down.
    const Eigen::Isometry3f sensor = Eigen::Translation3f(0, 0, 1.5f) *
                                     Eigen::AngleAxisf(20 / static_cast<float>(kDegPerRad), Eigen::Vector3f::UnitY());
    const Eigen::Matrix3f camera_to_world = sensor.linear() * camera_to_sensor_rotation();
    const Points camera_points =
        camera_to_world.transpose() * (scene.scan.cloud.points.colwise() - sensor.translation());
    const DetectionResult result = chair_detector().detect(camera_points, sensor, CloudFrame::camera);
    ASSERT_EQ(result.detections.size(), 1u);
    ASSERT_TRUE(result.detections[0].object_class.has_value());
    EXPECT_EQ(*result.detections[0].object_class, "chair");
}

void expect_same(const DetectionResult& a, const DetectionResult& b) {
    ASSERT_EQ(a.detections.size(), b.detections.size());
    EXPECT_EQ(a.clusters_found, b.clusters_found);
    for (std::size_t d = 0; d < a.detections.size(); ++d) {
        const Detection& x = a.detections[d];
        const Detection& y = b.detections[d];
        EXPECT_EQ(x.cluster, y.cluster);
        EXPECT_EQ(x.split_from, y.split_from);
        EXPECT_EQ(x.points, y.points);
        EXPECT_EQ(x.object_class, y.object_class);
        EXPECT_EQ(x.best, y.best);
        ASSERT_EQ(x.candidates.size(), y.candidates.size());
        for (std::size_t c = 0; c < x.candidates.size(); ++c) {
            EXPECT_EQ(x.candidates[c].entry, y.candidates[c].entry);
            EXPECT_EQ(x.candidates[c].retrieval_distance, y.candidates[c].retrieval_distance);
            EXPECT_EQ(x.candidates[c].pose, y.candidates[c].pose);
            EXPECT_EQ(x.candidates[c].score, y.candidates[c].score);
            EXPECT_EQ(x.candidates[c].two_way_score, y.candidates[c].two_way_score);
            EXPECT_EQ(x.candidates[c].unoccluded_points, y.candidates[c].unoccluded_points);
            EXPECT_EQ(x.candidates[c].verdict, y.candidates[c].verdict);
        }
    }
}

TEST(Detector, OneAndTwoThreadsGiveTheSameResult) {
    // A chair, a board and a box: several clusters, candidates verified side by side.
    scanner::SceneObject chair = reference_chair();
    chair.position = {2.4f, 0.8f, 0.0f};
    chair.yaw_deg = 150;
    scanner::SceneObject board;
    board.source = scanner::BuiltinSource{"board", {}};
    board.position = {1.8f, -0.6f, 0.0f};
    board.yaw_deg = 170;
    scanner::SceneObject box;
    box.source = scanner::BuiltinSource{"box", {}};
    box.position = {3.2f, -1.0f, 0.0f};
    const SceneScan scene = scan_scene({chair, board, box});
    DetectionResult one, two;
    tbb::task_arena(1).execute([&] { one = chair_detector().detect(scene.scan.cloud.points, scene.sensor_pose); });
    tbb::task_arena(2).execute([&] { two = chair_detector().detect(scene.scan.cloud.points, scene.sensor_pose); });
    EXPECT_GE(one.detections.size(), 3u);
    expect_same(one, two);
}

TEST(DetectorBadInput, EmptyAndAllNanScansGiveNoDetections) {
    const Eigen::Isometry3f pose(Eigen::Translation3f(0, 0, 1.5f));
    const DetectionResult empty = chair_detector().detect(Points(3, 0), pose);
    EXPECT_TRUE(empty.detections.empty());
    EXPECT_EQ(empty.clusters_found, 0u);
    const Points nan = Points::Constant(3, 1000, std::numeric_limits<float>::quiet_NaN());
    const DetectionResult all_nan = chair_detector().detect(nan, pose);
    EXPECT_TRUE(all_nan.detections.empty());
    EXPECT_EQ(all_nan.segmented_points, 0u);
}

TEST(DetectorBadInput, AFloorAloneHasNoClusters) {
    const SceneScan scene = scan_scene({});
    const DetectionResult result = chair_detector().detect(scene.scan.cloud.points, scene.sensor_pose);
    EXPECT_EQ(result.clusters_found, 0u);
    EXPECT_TRUE(result.detections.empty());
}

TEST(DetectorBadInput, NonFiniteOrNonRigidPosesAreRefused) {
    const Points points = lone_chair_scan().scan.cloud.points;
    Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
    pose.translation() = Eigen::Vector3f(0, std::numeric_limits<float>::quiet_NaN(), 1.5f);
    EXPECT_THROW(chair_detector().detect(points, pose), std::invalid_argument);
    pose = Eigen::Isometry3f::Identity();
    pose.linear() *= 2.0f;
    EXPECT_THROW(chair_detector().detect(points, pose), std::invalid_argument);
    pose.linear() = Eigen::Vector3f(1, 1, -1).asDiagonal();  // a mirror
    EXPECT_THROW(chair_detector().detect(points, pose), std::invalid_argument);
}

TEST(DetectorBadInput, ASensorPoseInsideTheObjectGivesADefinedResult) {
    const SceneScan& scene = lone_chair_scan();
    const Eigen::Isometry3f inside(Eigen::Translation3f(2.2f, 0.6f, 0.3f));
    const DetectionResult result = chair_detector().detect(scene.scan.cloud.points, inside);
    ASSERT_EQ(result.detections.size(), 1u);
    for (const Candidate& candidate : result.detections[0].candidates) {
        EXPECT_TRUE(std::isfinite(candidate.score));
        EXPECT_GE(candidate.score, 0.0);
        EXPECT_LE(candidate.score, 1.0);
    }
}

TEST(DetectorBadInput, BadConfigsAndDatabasesAreRefused) {
    EXPECT_THROW(Detector(ModelDatabase{}), std::invalid_argument);
    DetectorConfig config;
    config.retrieval.top_k = 0;
    EXPECT_THROW(Detector(chair_database(), config), std::invalid_argument);
    config = {};
    config.verification.score_radius = 0;
    EXPECT_THROW(Detector(chair_database(), config), std::invalid_argument);
    config = {};
    config.decision.min_score = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(Detector(chair_database(), config), std::invalid_argument);

    // One ESF row short of the entries: refused with both counts.
    ModelDatabase short_esf = chair_database();
    short_esf.esf = HistogramMatrix(kEsfBins);
    for (std::size_t row = 0; row + 1 < chair_database().esf.rows(); ++row) short_esf.esf.append(chair_database().esf.row(row));
    try {
        Detector detector(std::move(short_esf));
        ADD_FAILURE() << "a database with an ESF row missing was accepted";
    } catch (const std::invalid_argument& error) {
        EXPECT_NE(std::string(error.what()).find(std::to_string(chair_database().esf.rows() - 1) + " ESF rows"),
                  std::string::npos)
            << error.what();
    }
}


/// A database of the reference chair and the round table.
const ModelDatabase& chair_and_table_database() {
    static const ModelDatabase database = [] {
        scanner::SceneObject table;
        table.source = scanner::BuiltinSource{"round_table", {}};
        table.object_class = scanner::ObjectClass::table;
        return test::objects_database({{reference_chair(), "chair", "chair"}, {table, "table", "round_table"}});
    }();
    return database;
}

/// A chair with its back to a round table, the two less than the segmentation's 10 cm apart but
/// more than the split stage's 5 cm: one cluster as segmented.
struct ChairAgainstTable {
    SceneScan scene = scan_scene({[] {
                                      scanner::SceneObject table;
                                      table.source = scanner::BuiltinSource{"round_table", {}};
                                      table.object_class = scanner::ObjectClass::table;
                                      table.position = {2.6f, 0.55f, 0.0f};
                                      return table;
                                  }(),
                                  [] {
                                      scanner::SceneObject chair = reference_chair();
                                      chair.position = {2.6f, -0.155f, 0.0f};
                                      chair.yaw_deg = -90;  // facing away from the table
                                      return chair;
                                  }()});

    /// The least distance between a table point and a chair point that segmentation keeps.
    float gap(const SegmentationConfig& config) const {
        Points points = scene.scan.cloud.points;
        const SegmentedScan segmented = segment_scan(points, config);
        std::vector<std::uint32_t> label_of_segmented(static_cast<std::size_t>(segmented.points.cols()), 0);
        for (std::size_t i = 0; i < segmented.segmented_of_input.size(); ++i)
            if (segmented.segmented_of_input[i] != kNotSegmented)
                label_of_segmented[segmented.segmented_of_input[i]] = scene.scan.cloud.label[i];
        float least = std::numeric_limits<float>::infinity();
        for (Eigen::Index a = 0; a < segmented.points.cols(); ++a)
            if (label_of_segmented[a] == 1)
                for (Eigen::Index b = 0; b < segmented.points.cols(); ++b)
                    if (label_of_segmented[b] == 2)
                        least = std::min(least, (segmented.points.col(a) - segmented.points.col(b)).norm());
        return least;
    }
};

/// The detection holding most of scene object `label`'s points.
const Detection& holding_most_of(const DetectionResult& result, const scanner::Scan& scan, std::uint32_t label) {
    const auto count = [&](const Detection& detection) {
        return std::count_if(detection.points.begin(), detection.points.end(),
                             [&](std::uint32_t i) { return scan.cloud.label[i] == label; });
    };
    return *std::max_element(result.detections.begin(), result.detections.end(),
                             [&](const Detection& a, const Detection& b) { return count(a) < count(b); });
}

TEST(Detector, AChairAgainstATableInOneClusterIsSplitIntoAChairAndATable) {
    const ChairAgainstTable scene;
    const scanner::Scan& scan = scene.scene.scan;
    const Detector detector(chair_and_table_database());
    ASSERT_TRUE(detector.config().split_unclassified.has_value());
    const float gap = scene.gap(detector.config().segmentation);
    ASSERT_GT(gap, detector.config().split_unclassified->tolerance);
    ASSERT_LT(gap, detector.config().segmentation.clustering.tolerance);

    // Without the split stage the chair and the table's top are one cluster, of neither class
    // (the chair hides the table's column: its foot is a cluster of its own).
    DetectorConfig unsplit = detector.config();
    unsplit.split_unclassified.reset();
    const DetectionResult joined = Detector(chair_and_table_database(), unsplit).detect(scan.cloud.points, scene.scene.sensor_pose);
    const Detection& both = holding_most_of(joined, scan, 2);
    EXPECT_EQ(&both, &holding_most_of(joined, scan, 1));
    EXPECT_FALSE(both.object_class.has_value());
    for (const Detection& detection : joined.detections) EXPECT_FALSE(detection.split_from.has_value());

    const DetectionResult split = detector.detect(scan.cloud.points, scene.scene.sensor_pose);
    const Detection& chair = holding_most_of(split, scan, 2);
    const Detection& table = holding_most_of(split, scan, 1);
    ASSERT_NE(&chair, &table);
    for (const Detection* piece : {&chair, &table}) {
        ASSERT_TRUE(piece->split_from.has_value());
        EXPECT_EQ(*piece->split_from, both.cluster);
        EXPECT_GT(piece->cluster, split.clusters_found);
        EXPECT_EQ(piece->prefilter, PrefilterVerdict::Kept);
    }
    ASSERT_TRUE(chair.object_class.has_value());
    ASSERT_TRUE(table.object_class.has_value());
    EXPECT_EQ(*chair.object_class, "chair");
    EXPECT_EQ(*table.object_class, "table");
    // Each where it stands: its object frame's origin within 10 cm of the scene's.
    const auto placed = [&](const Detection& detection) -> Eigen::Vector2f {
        const Candidate& best = *detection.best_candidate();
        const Eigen::Matrix4f object_to_world =
            best.pose * detector.database().full_models[best.full_model].object_pose->matrix();
        return object_to_world.topRightCorner<2, 1>();
    };
    EXPECT_LT((placed(chair) - Eigen::Vector2f(2.6f, -0.155f)).norm(), 0.10f);
    EXPECT_LT((placed(table) - Eigen::Vector2f(2.6f, 0.55f)).norm(), 0.10f);
    // The split cluster is not reported but kept aside as replaced, and the pieces hold only its points.
    for (const Detection& detection : split.detections) EXPECT_NE(detection.cluster, both.cluster);
    ASSERT_EQ(split.replaced.size(), 1u);
    EXPECT_EQ(split.replaced[0].cluster, both.cluster);
    EXPECT_EQ(split.replaced[0].points, both.points);
    EXPECT_FALSE(split.replaced[0].object_class.has_value());
    EXPECT_TRUE(std::includes(both.points.begin(), both.points.end(), chair.points.begin(), chair.points.end()));
    EXPECT_TRUE(std::includes(both.points.begin(), both.points.end(), table.points.begin(), table.points.end()));

    // An evaluation's dashed lines: as segmented, the table holds most of the joined cluster and the
    // chair has no cluster of its own; after the split each has one.
    const std::vector<TruthObject> truth{{1, "table", {{2.6f, 0.55f, 0}, 0}, 0, "round_table"},
                                         {2, "chair", {{2.6f, -0.155f, 0}, -90 * std::numbers::pi_v<float> / 180}, 1,
                                          "four_leg_chair"}};
    const ScanRecord record = make_scan_record(detector, split, scan.cloud.label, truth);
    ASSERT_EQ(record.furniture.size(), 2u);
    EXPECT_TRUE(record.furniture[0].own_cluster && record.furniture[0].own_segmented_cluster);
    EXPECT_TRUE(record.furniture[1].own_cluster);
    EXPECT_FALSE(record.furniture[1].own_segmented_cluster);
    RocAccumulator accumulator;
    accumulator.add(record);
    const EvaluationSummary summary = accumulator.summary();
    EXPECT_EQ(summary.max_possible_tpr, 1.0);
    EXPECT_EQ(summary.max_possible_tpr_segmented, 0.5);

    // The same on one thread.
    DetectorConfig one_thread = detector.config();
    one_thread.threads = 1;
    const DetectionResult again = Detector(chair_and_table_database(), one_thread).detect(scan.cloud.points, scene.scene.sensor_pose);
    expect_same(again, split);
}

}  // namespace
}  // namespace vpod
