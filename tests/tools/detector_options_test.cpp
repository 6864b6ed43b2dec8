// One option set for `vpod detect` and `vpod eval`: the same options give the same per-cluster
// outcomes through either; `--explain` shows every candidate; eval records its configuration
// and refuses to mix results of another one; a database's feature recipe is what detect uses.

#include "../support/chair_scenes.hpp"
#include "../support/run_vpod.hpp"
#include "../support/scratch_dir.hpp"

#include "vpod/detector_options.hpp"
#include "vpod/engine/database_file.hpp"
#include "vpod/io/cloud_io.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <fstream>
#include <utility>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace vpod {
namespace {

using nlohmann::json;
using test::run_vpod;
using test::slurp;

/// Non-default values for options of every stage.
const std::string kOptions =
    "--top-k 5 --min-score 0.5 --min-two-way-score 0.4 --score-radius 0.025 --max-tilt-deg 12 "
    "--max-floor-offset 0.12 --max-top-difference 0.35 --occlusion-cone-deg 0.6 --occlusion-gap 0.04 --min-evidence 80 "
    "--cluster-tolerance 0.09 --model-leaf 0.02 --icp-normal-radius 0.06 --score-radius-spacing 2 --merge-top-k 3 "
    "--split-tolerance 0.04 --split-top-k 6 --split-too-large --join-max-gap 0.3 --join-top-k 5";

class DetectorOptionsCli : public test::ScratchDirTest {
protected:
    void SetUp() override {
        ScratchDirTest::SetUp();
        std::filesystem::create_directories(dir_ / "scans");
        db_ = (dir_ / "chairs.vpod").string();
        save_database(test::chair_database(), db_);
        std::ofstream(dir_ / "chair_and_board.json")
            << R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [
                   {"builtin": "four_leg_chair", "class": "chair", "position": [2.2, 0.6, 0], "yaw_deg": 200},
                   {"builtin": "board", "params": {"width": 0.44, "height": 0.45}, "position": [2.0, -0.6, 0], "yaw_deg": 180},
                   {"builtin": "box", "position": [3.0, -1.2, 0]}]})";
        std::ofstream(dir_ / "far_chair.json")
            << R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [
                   {"builtin": "four_leg_chair", "class": "chair", "position": [3.1, -0.4, 0], "yaw_deg": 35}]})";
        for (const char* scene : {"chair_and_board", "far_chair"}) {
            const test::RunResult scanned = run("scan " + (dir_ / (std::string(scene) + ".json")).string() + " --out " +
                                                (dir_ / "scans" / (std::string(scene) + ".pcd")).string());
            ASSERT_EQ(scanned.status, 0) << scanned.err;
        }
    }
    test::RunResult run(const std::string& arguments) const { return run_vpod(arguments, dir_); }
    std::string eval(const std::string& out, const std::string& more) const {
        return "eval --scenes " + (dir_ / "scans").string() + " --db " + db_ + " --out " + (dir_ / out).string() + " " + more;
    }
    std::vector<json> lines(const std::string& out) const {
        std::istringstream text(slurp(dir_ / out / "results.jsonl"));
        std::vector<json> found;
        for (std::string line; std::getline(text, line);) found.push_back(json::parse(line));
        return found;
    }

    std::string db_;
};

TEST_F(DetectorOptionsCli, EvalAndDetectGiveTheSameOutcomesForTheSameOptions) {
    const test::RunResult evaluated = run(eval("eval", kOptions + " --explain --threads 2"));
    ASSERT_EQ(evaluated.status, 0) << evaluated.err;
    const std::vector<json> results = lines("eval");
    ASSERT_EQ(results.size(), 2u);
    std::size_t clusters = 0, candidates = 0;
    for (const json& line : results) {
        const std::string item = line.at("item");
        const test::RunResult detected = run("detect " + (dir_ / "scans" / item).string() + " --db " + db_ + " --out " +
                                             (dir_ / "d.json").string() + " " + kOptions + " --explain --threads 1");
        ASSERT_EQ(detected.status, 0) << detected.err;
        const json detections = json::parse(slurp(dir_ / "d.json")).at("detections");
        // eval reports the prefilter's drops too: compare the clusters detect reports.
        std::map<int, json> explained;
        for (const json& cluster : line.at("explain")) explained[cluster.at("cluster").get<int>()] = cluster;
        for (const json& detection : detections) {
            const int id = detection.at("cluster");
            ASSERT_TRUE(explained.count(id)) << item << " cluster " << id;
            const json& other = explained[id];
            EXPECT_EQ(detection.at("class"), other.at("class")) << item << " cluster " << id;
            ASSERT_EQ(detection.at("explain").size(), other.at("explain").size()) << item << " cluster " << id;
            for (std::size_t c = 0; c < detection.at("explain").size(); ++c) {
                const json& a = detection["explain"][c];
                const json& b = other["explain"][c];
                for (const char* key : {"entry", "verdict", "score", "two_way_score", "unoccluded_points", "tilt_deg"})
                    EXPECT_EQ(a.at(key), b.at(key)) << item << " cluster " << id << " candidate " << c << " " << key;
            }
            ++clusters;
            candidates += detection.at("explain").size();
        }
    }
    EXPECT_GE(clusters, 3u);
    EXPECT_GT(candidates, 5u);
    // The configuration is recorded, with the non-default values.
    const json summary = json::parse(slurp(dir_ / "eval" / "summary.json"));
    EXPECT_EQ(summary.at("configuration").at("retrieval").at("top_k"), 5);
    EXPECT_FLOAT_EQ(summary.at("configuration").at("score_radius_m").get<float>(), 0.025f);
    EXPECT_FLOAT_EQ(summary.at("configuration").at("score_radius_per_spacing").get<float>(), 2.0f);
    EXPECT_EQ(summary.at("configuration").at("decision").at("min_evidence"), 80);
    EXPECT_FLOAT_EQ(summary.at("configuration").at("alignment").at("max_top_difference_m").get<float>(), 0.35f);
    EXPECT_FLOAT_EQ(summary.at("configuration").at("model_leaf_m").get<float>(), 0.02f);
    EXPECT_FLOAT_EQ(summary.at("configuration").at("alignment").at("icp_normal_radius_m").get<float>(), 0.06f);
    EXPECT_EQ(summary.at("configuration").at("alignment").at("icp_metric"), "point_to_plane");
    EXPECT_EQ(summary.at("configuration").at("merge_stacked").at("top_k"), 3);
    EXPECT_FLOAT_EQ(summary.at("configuration").at("split_unclassified").at("tolerance_m").get<float>(), 0.04f);
    EXPECT_EQ(summary.at("configuration").at("split_unclassified").at("top_k"), 6);
    EXPECT_EQ(summary.at("configuration").at("split_unclassified").at("too_large"), true);
    EXPECT_FLOAT_EQ(summary.at("configuration").at("join_unclassified").at("max_gap_m").get<float>(), 0.3f);
    EXPECT_EQ(summary.at("configuration").at("join_unclassified").at("top_k"), 5);
    EXPECT_NE(slurp(dir_ / "eval" / "report.md").find(summary.at("fingerprint").get<std::string>()), std::string::npos);
}

TEST_F(DetectorOptionsCli, ExplainListsEveryCandidateWithItsVerdict) {
    const std::string scan = (dir_ / "scans" / "chair_and_board.pcd").string();
    const test::RunResult detected =
        run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "d.json").string() + " --top-k 6 --explain");
    ASSERT_EQ(detected.status, 0) << detected.err;
    const json out = json::parse(slurp(dir_ / "d.json"));
    EXPECT_EQ(out.at("configuration").at("retrieval").at("top_k"), 6);
    EXPECT_EQ(out.at("configuration").at("merge_stacked").at("top_k"), 4);
    const test::RunResult unmerged =
        run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "u.json").string() + " --no-merge-stacked");
    ASSERT_EQ(unmerged.status, 0) << unmerged.err;
    EXPECT_TRUE(json::parse(slurp(dir_ / "u.json")).at("configuration").at("merge_stacked").is_null());
    EXPECT_FLOAT_EQ(out.at("configuration").at("split_unclassified").at("tolerance_m").get<float>(), 0.05f);
    EXPECT_EQ(out.at("configuration").at("split_unclassified").at("too_large"), false);
    const test::RunResult unsplit = run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "s.json").string() + " --no-split");
    ASSERT_EQ(unsplit.status, 0) << unsplit.err;
    EXPECT_TRUE(json::parse(slurp(dir_ / "s.json")).at("configuration").at("split_unclassified").is_null());
    EXPECT_FLOAT_EQ(out.at("configuration").at("join_unclassified").at("max_gap_m").get<float>(), 0.5f);
    const test::RunResult unjoined = run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "j.json").string() + " --no-join");
    ASSERT_EQ(unjoined.status, 0) << unjoined.err;
    EXPECT_TRUE(json::parse(slurp(dir_ / "j.json")).at("configuration").at("join_unclassified").is_null());
    for (const json& detection : out.at("detections")) EXPECT_TRUE(detection.contains("split_from"));
    bool verified = false, rejected = false;
    for (const json& detection : out.at("detections")) {
        ASSERT_EQ(detection.at("explain").size(), detection.at("candidates").get<std::size_t>());
        for (const json& candidate : detection.at("explain")) {
            for (const char* key : {"model", "model_id", "class", "entry", "cut", "cut_m", "retrieval_distance", "pose", "tilt_deg",
                                    "floor_offset_m", "alignment", "score", "two_way_score", "unoccluded_points", "verdict"})
                EXPECT_TRUE(candidate.contains(key)) << key;
            verified = verified || candidate.at("verdict") == "verified";
            rejected = rejected || candidate.at("verdict") != "verified";
        }
    }
    EXPECT_TRUE(verified);
    EXPECT_TRUE(rejected);
    // Without --explain, no list.
    ASSERT_EQ(run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "plain.json").string()).status, 0);
    const json plain = json::parse(slurp(dir_ / "plain.json"));
    ASSERT_FALSE(plain.at("detections").empty());
    for (const json& detection : plain.at("detections")) EXPECT_FALSE(detection.contains("explain"));
}

TEST_F(DetectorOptionsCli, ResumeAndMergeRefuseResultsOfAnotherConfiguration) {
    ASSERT_EQ(run(eval("a", "--shard 0/2")).status, 0);
    ASSERT_EQ(run(eval("b", "--shard 1/2 --min-score 0.4")).status, 0);
    // Merge: the shards were run with different options.
    test::RunResult merged = run("eval merge " + (dir_ / "a").string() + " " + (dir_ / "b").string() + " --out " +
                                 (dir_ / "m").string());
    EXPECT_EQ(merged.status, 2);
    EXPECT_NE(merged.err.find("different runs"), std::string::npos) << merged.err;
    // Resume with other options.
    test::RunResult resumed = run(eval("a", "--resume --min-score 0.7"));
    EXPECT_EQ(resumed.status, 2);
    EXPECT_NE(resumed.err.find("configuration"), std::string::npos) << resumed.err;
    // The same options resume, and matching shards merge.
    ASSERT_EQ(run(eval("a", "--resume")).status, 0);
    EXPECT_EQ(lines("a").size(), 2u);
    ASSERT_EQ(run(eval("c", "--shard 1/2")).status, 0);
    merged = run("eval merge " + (dir_ / "a").string() + " " + (dir_ / "c").string() + " --out " + (dir_ / "m").string());
    EXPECT_EQ(merged.status, 2);  // a holds every scan after its resume: c's scan is in both
    ASSERT_EQ(run(eval("d", "--shard 0/2")).status, 0);
    merged = run("eval merge " + (dir_ / "d").string() + " " + (dir_ / "c").string() + " --out " + (dir_ / "m").string());
    EXPECT_EQ(merged.status, 0) << merged.err;
}

TEST_F(DetectorOptionsCli, DetectUsesTheDatabasesVoxelGrid) {
    ModelDatabase coarse;
    {
        std::vector<ModelView> views;
        for (std::size_t f = 0; f < 4; ++f) {
            const FullModel& full = test::chair_database().full_models[f];
            views.push_back({"chair", full.name, full.points, full.viewpoint, full.object_pose});
        }
        DatabaseConfig config;
        config.features.voxel_grid = VoxelGridParams{0.02f, 1};
        coarse = build_model_database(views, config);
    }
    const std::string db = (dir_ / "coarse.vpod").string();
    save_database(coarse, db);
    const test::RunResult detected = run("detect " + (dir_ / "scans" / "far_chair.pcd").string() + " --db " + db +
                                         " --out " + (dir_ / "d.json").string());
    ASSERT_EQ(detected.status, 0) << detected.err;
    const json grid = json::parse(slurp(dir_ / "d.json")).at("configuration").at("segmentation").at("voxel_grid");
    EXPECT_FLOAT_EQ(grid.at("leaf_m").get<float>(), 0.02f);
}

TEST_F(DetectorOptionsCli, BadOptionValuesAreRefusedWithTheirName) {
    const std::string scan = (dir_ / "scans" / "far_chair.pcd").string();
    for (const std::string bad : {"--top-k 0", "--top-k 100000", "--min-score 1.5", "--score-radius 0",
                                  "--score-radius nan", "--ground-z nan", "--max-tilt-deg 200", "--occlusion-cone-deg 0",
                                  "--threads -1", "--icp-points 2", "--max-distance -1", "--max-distance nan",
                                  "--max-top-difference -0.1", "--max-top-difference nan", "--vfh-weight 0",
                                  "--model-leaf -0.01", "--model-leaf inf",
                                  "--ranking best", "--icp-motion free", "--icp-metric plane",
                                  "--icp-normal-radius 0", "--icp-normal-radius inf", "--icp-point-weight -1",
                                  "--score-radius-spacing -1", "--score-radius-spacing nan", "--merge-top-k 0",
                                  "--split-tolerance 0", "--split-tolerance 0.1", "--split-top-k 0",
                                  "--split-tolerance 0.04 --no-split", "--join-max-gap -1", "--join-max-gap nan",
                                  "--join-top-k 0", "--join-max-gap 0.3 --no-join"}) {
        const test::RunResult result = run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "x.json").string() + " " + bad);
        EXPECT_EQ(result.status, 1) << bad;
        const std::string option = bad.substr(0, bad.find(' '));
        EXPECT_NE((result.err + result.out).find(option), std::string::npos) << bad << ": " << result.err;
        EXPECT_FALSE(std::filesystem::exists(dir_ / "x.json")) << bad;
    }
}

TEST_F(DetectorOptionsCli, ABadGroundTruthValueIsRefusedNamingTheFileAndItsPlace) {
    // Nothing of a .gt.json reaches an unchecked conversion (an id of -1 or 1e20, a coordinate
    // past a float's range): each is refused with the file and the value's JSON pointer.
    const std::string scan = (dir_ / "scans" / "far_chair.pcd").string();
    const json good = json::parse(slurp(dir_ / "scans" / "far_chair.gt.json"));
    ASSERT_FALSE(good.at("objects").empty());
    const std::pair<const char*, json> cases[] = {
        {"/objects/0/id", -1},          {"/objects/0/id", 1e20},          {"/objects/0/id", 2.5},
        {"/objects/0/id", 4294967296.0}, {"/objects/0/position/1", 1e300}, {"/objects/0/yaw_deg", nullptr},
        {"/objects/0/class", 7},         {"/objects/0/position", json::array({1.0, 2.0})},
    };
    const std::filesystem::path bad_file = dir_ / "bad.gt.json";
    for (const auto& [pointer, value] : cases) {
        SCOPED_TRACE(std::string(pointer) + " = " + value.dump());
        json bad = good;
        bad[json::json_pointer(pointer)] = value;
        std::ofstream(bad_file) << bad.dump();
        const test::RunResult result =
            run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "t.json").string() + " --truth " + bad_file.string());
        EXPECT_NE(result.status, 0);
        EXPECT_NE(result.err.find("bad.gt.json"), std::string::npos) << result.err;
        EXPECT_NE(result.err.find(pointer), std::string::npos) << result.err;
    }
}

TEST_F(DetectorOptionsCli, DetectWarnsOfAFloorNotAtZeroASensorInAClusterAndAnotherScansTruth) {
    const std::string scan = (dir_ / "scans" / "far_chair.pcd").string();
    const std::string out = " --db " + db_ + " --out " + (dir_ / "d.json").string();
    test::RunResult result = run("detect " + scan + out + " --truth " + (dir_ / "scans" / "far_chair.gt.json").string());
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_EQ(result.err.find("warning"), std::string::npos) << result.err;

    // The same scan 1.27 m lower, as a real scan with the sensor at the origin would be.
    ASSERT_EQ(run("convert " + scan + " " + (dir_ / "low.xyz").string()).status, 0);
    std::ifstream in(dir_ / "low.xyz");
    std::ofstream lowered(dir_ / "lowered.xyz");
    for (float x, y, z; in >> x >> y >> z;) lowered << x << ' ' << y << ' ' << z - 1.27f << '\n';
    lowered.close();
    result = run("detect " + (dir_ / "lowered.xyz").string() + out + " --sensor-pose 0 0 0.23");
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_NE(result.err.find("not near z = 0"), std::string::npos) << result.err;

    // A sensor pose inside the chair.
    result = run("detect " + scan + out + " --sensor-pose 3.1 -0.4 0.4");
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_NE(result.err.find("sensor position lies inside cluster"), std::string::npos) << result.err;

    // The other scan's ground truth.
    result = run("detect " + scan + out + " --truth " + (dir_ / "scans" / "chair_and_board.gt.json").string());
    EXPECT_NE(result.err.find("is it this scan's ground truth?"), std::string::npos) << result.err;
}

TEST_F(DetectorOptionsCli, FarPointsAreCountedAndFarCoordinatesRecentredNotRounded) {
    const std::string scan = (dir_ / "scans" / "far_chair.pcd").string();
    ASSERT_EQ(run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "plain.json").string()).status, 0);
    const json plain = json::parse(slurp(dir_ / "plain.json"));
    EXPECT_EQ(plain.at("far_points"), 0);

    // Three FLT_MAX sentinels of a driver: dropped and counted, the answer otherwise the same.
    PointCloud cloud = read_cloud(scan);
    PointCloud sentinels = PointCloud::unorganized(cloud.size() + 3);
    sentinels.points.leftCols(cloud.points.cols()) = cloud.points;
    sentinels.points.rightCols(3).setConstant(std::numeric_limits<float>::max());
    sentinels.viewpoint = cloud.viewpoint;
    write_cloud(dir_ / "sentinels.pcd", sentinels, CloudFormat::PcdBinary);
    ASSERT_EQ(run("detect " + (dir_ / "sentinels.pcd").string() + " --db " + db_ + " --out " + (dir_ / "s.json").string()).status, 0);
    const json with_sentinels = json::parse(slurp(dir_ / "s.json"));
    EXPECT_EQ(with_sentinels.at("far_points"), 3);
    ASSERT_EQ(with_sentinels.at("detections").size(), plain.at("detections").size());
    for (std::size_t d = 0; d < plain.at("detections").size(); ++d)
        EXPECT_EQ(with_sentinels["detections"][d].at("class"), plain["detections"][d].at("class"));

    // A viewpoint no sensor has (Embree would abort on its rays): the scan is refused, named.
    PointCloud far_viewpoint = cloud;
    far_viewpoint.viewpoint.origin = Eigen::Vector3d(1e19, 0, 1.5);
    write_cloud(dir_ / "far_viewpoint.pcd", far_viewpoint, CloudFormat::PcdBinary);
    test::RunResult refused =
        run("detect " + (dir_ / "far_viewpoint.pcd").string() + " --db " + db_ + " --out " + (dir_ / "f.json").string());
    EXPECT_EQ(refused.status, 2);
    EXPECT_NE(refused.err.find("far_viewpoint.pcd"), std::string::npos) << refused.err;
    refused = run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "f.json").string() + " --sensor-pose 0 nan 1.5");
    EXPECT_EQ(refused.status, 1);
    EXPECT_NE(refused.err.find("--sensor-pose"), std::string::npos) << refused.err;
    // A point limit below the scan's size.
    refused = run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "f.json").string() + " --max-points 1000");
    EXPECT_EQ(refused.status, 2);
    EXPECT_NE(refused.err.find("far_chair.pcd"), std::string::npos) << refused.err;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "f.json"));

    // The same scan in UTM-sized double coordinates: recentred on reading, found as before, and
    // the offset reported beside the poses.
    PointCloud utm = cloud;
    utm.label.clear();
    utm.origin_offset = Eigen::Vector3d(512000, 5400000, 0);
    write_cloud(dir_ / "utm.pcd", utm, CloudFormat::PcdBinary);
    ASSERT_EQ(run("detect " + (dir_ / "utm.pcd").string() + " --db " + db_ + " --out " + (dir_ / "u.json").string()).status, 0);
    const json recentred = json::parse(slurp(dir_ / "u.json"));
    // Poses + the reported offset are the file's coordinates: the original ones + the UTM shift.
    const json offset = recentred.at("origin_offset");
    const Eigen::Vector3d shift(512000, 5400000, 0);
    for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(recentred["sensor_pose"][4 * a + 3].get<double>() + offset[a].get<double>(),
                    plain["sensor_pose"][4 * a + 3].get<double>() + shift[a], 1e-3);
    ASSERT_EQ(recentred.at("detections").size(), plain.at("detections").size());
    for (std::size_t d = 0; d < plain.at("detections").size(); ++d) {
        const json& a = recentred["detections"][d];
        const json& b = plain["detections"][d];
        EXPECT_EQ(a.at("class"), b.at("class"));
        EXPECT_EQ(a.at("model"), b.at("model"));
        if (a.at("pose").is_null()) continue;
        for (int axis = 0; axis < 3; ++axis)
            EXPECT_NEAR(a["pose"][4 * axis + 3].get<double>() + offset[axis].get<double>(),
                        b["pose"][4 * axis + 3].get<double>() + shift[axis], 0.02);
    }
}

TEST_F(DetectorOptionsCli, EveryComputingCommandTakesThreadsAndAnswersTheSameOnAny) {
    const std::string scan = (dir_ / "scans" / "chair_and_board.pcd").string();
    for (const char* threads : {"1", "2"})
        ASSERT_EQ(run("segment " + scan + " --out-json " + (dir_ / ("seg" + std::string(threads) + ".json")).string() +
                      " --threads " + threads)
                      .status,
                  0);
    EXPECT_EQ(slurp(dir_ / "seg1.json"), slurp(dir_ / "seg2.json"));
    for (const std::string& command :
         {"segment " + scan + " --out-json " + (dir_ / "x.json").string(), "vfh " + scan + " --out " + (dir_ / "x.csv").string(),
          "scan " + (dir_ / "far_chair.json").string() + " --out " + (dir_ / "x.pcd").string(),
          "synth office --count 1 --seed 3 --json-only --out " + (dir_ / "synth").string(),
          std::string("acquire --list"), "db build --models " + (dir_ / "nowhere").string() + " --out " + (dir_ / "x.vpod").string()}) {
        const test::RunResult refused = run(command + " --threads -1");
        EXPECT_EQ(refused.status, 1) << command;
        EXPECT_NE((refused.err + refused.out).find("--threads"), std::string::npos) << command << ": " << refused.err;
    }
    EXPECT_EQ(run("scan " + (dir_ / "far_chair.json").string() + " --out " + (dir_ / "one.pcd").string() + " --threads 1").status, 0);
    EXPECT_EQ(slurp(dir_ / "one.pcd"), slurp(dir_ / "scans" / "far_chair.pcd"));
}

}  // namespace
}  // namespace vpod
