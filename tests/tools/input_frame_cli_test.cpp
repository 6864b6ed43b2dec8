// The input frame options of `vpod detect` and `vpod eval` on a synthetic chair scan moved the
// way a real sensor's frame is (floor 1.27 m below the origin, tilted 3 degrees, or y up): with
// --floor auto (or --up) the chair is found as in the original scan, its pose_in_input is the
// original pose carried into the moved frame, and the JSON reports the fit.

#include "../support/chair_scenes.hpp"
#include "../support/run_vpod.hpp"
#include "../support/scratch_dir.hpp"

#include "vpod/engine/database_file.hpp"
#include "vpod/io/cloud_io.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace vpod {
namespace {

using nlohmann::json;
using test::slurp;

Eigen::Matrix4f matrix_of(const json& values) {
    Eigen::Matrix4f m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = values.at(static_cast<std::size_t>(4 * r + c)).get<float>();
    return m;
}

class InputFrameCli : public test::ScratchDirTest {
protected:
    void SetUp() override {
        ScratchDirTest::SetUp();
        std::filesystem::create_directories(dir_ / "scans");
        db_ = (dir_ / "chairs.vpod").string();
        save_database(test::chair_database(), db_);
        std::ofstream(dir_ / "far_chair.json")
            << R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [
                   {"builtin": "four_leg_chair", "class": "chair", "position": [3.1, -0.4, 0], "yaw_deg": 35}]})";
        scan_ = (dir_ / "scans" / "far_chair.pcd").string();
        ASSERT_EQ(run("scan " + (dir_ / "far_chair.json").string() + " --out " + scan_).status, 0);
    }
    test::RunResult run(const std::string& arguments) const { return test::run_vpod(arguments, dir_); }
    /// The scan moved by `to_input`, its VIEWPOINT with it.
    std::string moved(const Eigen::Isometry3f& to_input, const std::string& name) const {
        PointCloud cloud = read_cloud(scan_);
        cloud.points = to_input * cloud.points;
        cloud.viewpoint.origin = (to_input * cloud.viewpoint.origin.cast<float>()).cast<double>();
        const std::string path = (dir_ / name).string();
        write_cloud(path, cloud, CloudFormat::PcdBinary);
        return path;
    }
    json detect(const std::string& scan, const std::string& options) const {
        const test::RunResult result = run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "d.json").string() + " " + options);
        EXPECT_EQ(result.status, 0) << result.err;
        EXPECT_EQ(result.err.find("warning"), std::string::npos) << result.err;
        return json::parse(slurp(dir_ / "d.json"));
    }
    /// The pose of the one chair found.
    static Eigen::Matrix4f chair_pose(const json& detections, const char* key) {
        for (const json& detection : detections.at("detections"))
            if (detection.at("class") == "chair") return matrix_of(detection.at(key));
        ADD_FAILURE() << "no chair in " << detections.dump();
        return Eigen::Matrix4f::Zero();
    }

    std::string db_, scan_;
};

TEST_F(InputFrameCli, ATiltedLoweredScanIsLevelledAndItsChairPosedInTheInputFrame) {
    const json plain = detect(scan_, "");
    const Eigen::Matrix4f original = chair_pose(plain, "pose");
    EXPECT_TRUE(matrix_of(plain.at("input").at("input_to_world")).isIdentity());
    EXPECT_EQ(plain.at("input").at("floor").at("mode"), "assumed");

    const Eigen::Isometry3f to_input =
        Eigen::Translation3f(0.0f, 0.0f, -1.27f) *
        Eigen::AngleAxisf(3.0f * std::numbers::pi_v<float> / 180.0f, Eigen::Vector3f(1.0f, 1.0f, 0.0f).normalized());
    const json levelled = detect(moved(to_input, "tilted.pcd"), "--floor auto");
    const json& floor = levelled.at("input").at("floor");
    ASSERT_TRUE(floor.at("found").get<bool>());
    EXPECT_NEAR(floor.at("height_m").get<float>(), -1.27f, 0.01f);
    EXPECT_NEAR(floor.at("tilt_deg").get<float>(), 3.0f, 0.2f);
    EXPECT_NEAR(floor.at("sensor_height_m").get<float>(), 1.5f, 0.01f);
    // The sensor stands 1.5 m above the levelled floor.
    EXPECT_NEAR(matrix_of(levelled.at("sensor_pose"))(2, 3), 1.5f, 0.01f);

    const Eigen::Matrix4f expected = to_input.matrix() * original;
    const Eigen::Matrix4f found = chair_pose(levelled, "pose_in_input");
    EXPECT_LT((found.topRightCorner<3, 1>() - expected.topRightCorner<3, 1>()).norm(), 0.03f)
        << found << "\nexpected\n" << expected;
    const float angle = Eigen::AngleAxisf(Eigen::Matrix3f(found.topLeftCorner<3, 3>().transpose() * expected.topLeftCorner<3, 3>())).angle();
    EXPECT_LT(angle, 3.0f * std::numbers::pi_v<float> / 180.0f);

    // --truth, moved with the scan, is compared in the world frame: the chair's footprint error
    // is what it is in the original scan.
    json truth = json::parse(slurp(dir_ / "scans" / "far_chair.gt.json"));
    for (json& object : truth.at("objects")) {
        const Eigen::Vector3f p(object["position"][0].get<float>(), object["position"][1].get<float>(),
                                object["position"][2].get<float>());
        const Eigen::Vector3f q = to_input * p;
        object["position"] = {q.x(), q.y(), q.z()};
    }
    std::ofstream(dir_ / "tilted.gt.json") << truth.dump();
    const auto footprint_error = [&](const std::string& scan, const std::string& truth_file, const std::string& options) {
        const test::RunResult table =
            run("detect " + scan + " --db " + db_ + " --out " + (dir_ / "t.json").string() + " --truth " + truth_file + " " + options);
        EXPECT_EQ(table.status, 0) << table.err;
        EXPECT_NE(table.out.find("furniture found: 1 of 1"), std::string::npos) << table.out;
        // As evaluation judges it: the object frame the database keeps, mapped by the levelling.
        EXPECT_NE(table.out.find("within 15 cm and 20 deg of its pose: 1"), std::string::npos) << table.out;
        std::istringstream rows(table.out);
        for (std::string row; std::getline(rows, row);)
            if (row.ends_with(" correct")) {  // a true positive; its xy error is two columns before
                std::istringstream fields(row.substr(0, row.size() - 8));
                std::vector<std::string> columns;
                for (std::string field; fields >> field;) columns.push_back(field);
                EXPECT_GE(columns.size(), 2u) << row;
                return columns.size() < 2 ? 0.0f : std::stof(columns[columns.size() - 2]);
            }
        ADD_FAILURE() << table.out;
        return 0.0f;
    };
    EXPECT_NEAR(footprint_error((dir_ / "tilted.pcd").string(), (dir_ / "tilted.gt.json").string(), "--floor auto"),
                footprint_error(scan_, (dir_ / "scans" / "far_chair.gt.json").string(), ""), 0.02f);

    // Without --floor auto the floor is warned about.
    const test::RunResult unlevelled = run("detect " + (dir_ / "tilted.pcd").string() + " --db " + db_ + " --out " + (dir_ / "u.json").string());
    EXPECT_NE(unlevelled.err.find("not near z = 0"), std::string::npos) << unlevelled.err;
}

TEST_F(InputFrameCli, AYUpScanIsTurnedByUpAndAKnownFloorShiftedByFloorZ) {
    const Eigen::Matrix4f original = chair_pose(detect(scan_, ""), "pose");
    // (x, y, z) -> (x, z, -y): y up.
    Eigen::Isometry3f y_up = Eigen::Isometry3f::Identity();
    y_up.linear() << 1, 0, 0, 0, 0, 1, 0, -1, 0;
    const json turned = detect(moved(y_up, "y_up.pcd"), "--up y");
    EXPECT_TRUE(chair_pose(turned, "pose").isApprox(original, 1e-3f));
    EXPECT_TRUE(chair_pose(turned, "pose_in_input").isApprox(y_up.matrix() * original, 1e-3f));

    const Eigen::Isometry3f lowered(Eigen::Translation3f(0.0f, 0.0f, -1.27f));
    const json shifted = detect(moved(lowered, "lowered.pcd"), "--floor-z -1.27");
    EXPECT_EQ(shifted.at("input").at("floor").at("mode"), "known");
    EXPECT_TRUE(chair_pose(shifted, "pose").isApprox(original, 1e-3f));
}

TEST_F(InputFrameCli, DetectWarnsWhenFloorAutoFindsNoFloor) {
    std::ofstream wall(dir_ / "wall.xyz");
    for (int i = 0; i < 100; ++i)
        for (int k = 0; k < 100; ++k) wall << 3.0 << ' ' << 0.02 * i << ' ' << 0.02 * k << '\n';
    wall.close();
    const test::RunResult result =
        run("detect " + (dir_ / "wall.xyz").string() + " --db " + db_ + " --out " + (dir_ / "w.json").string() + " --floor auto");
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_NE(result.err.find("--floor auto found no floor"), std::string::npos) << result.err;
    EXPECT_NE(result.out.find("no floor found"), std::string::npos) << result.out;
    EXPECT_FALSE(json::parse(slurp(dir_ / "w.json")).at("input").at("floor").at("found").get<bool>());
}

TEST_F(InputFrameCli, EvalTakesTheInputOptionsAndRefusesBadOnesBeforeAnyScan) {
    const auto eval = [&](const std::string& out, const std::string& options) {
        return run("eval --scenes " + (dir_ / "scans").string() + " --db " + db_ + " --out " + (dir_ / out).string() + " " + options);
    };
    ASSERT_EQ(eval("plain", "").status, 0);
    const test::RunResult fitted = eval("fitted", "--floor auto --min-range 0.3");
    ASSERT_EQ(fitted.status, 0) << fitted.err;
    // The synthetic floor is at z = 0 already: the same clusters, outcomes and truth positions.
    const json plain = json::parse(slurp(dir_ / "plain" / "results.jsonl"));
    const json levelled = json::parse(slurp(dir_ / "fitted" / "results.jsonl"));
    ASSERT_EQ(plain.at("clusters").size(), levelled.at("clusters").size());
    for (std::size_t c = 0; c < plain["clusters"].size(); ++c)
        for (const char* key : {"object", "truth", "kept"})
            EXPECT_EQ(plain["clusters"][c].at(key), levelled["clusters"][c].at(key)) << "cluster " << c << " " << key;
    ASSERT_EQ(plain.at("furniture").size(), 1u);
    ASSERT_EQ(levelled.at("furniture").size(), 1u);
    for (std::size_t axis = 0; axis < 3; ++axis)
        EXPECT_NEAR(plain["furniture"][0]["position"][axis].get<float>(),
                    levelled["furniture"][0]["position"][axis].get<float>(), 0.01f);

    // The input options are part of the run's fingerprint: --resume does not mix the two.
    const json plain_config = json::parse(slurp(dir_ / "plain" / "config.json"));
    const json fitted_config = json::parse(slurp(dir_ / "fitted" / "config.json"));
    EXPECT_NE(plain_config.at("fingerprint"), fitted_config.at("fingerprint"));
    EXPECT_EQ(fitted_config.at("input").at("floor"), "auto");
    EXPECT_FALSE(plain_config.contains("input"));
    const test::RunResult mixed = eval("plain", "--floor auto --resume");
    EXPECT_NE(mixed.status, 0);
    EXPECT_NE(mixed.err.find("configuration"), std::string::npos) << mixed.err;

    for (const std::string bad : {"--crop 0,0,0,1,-1,1", "--min-range nan", "--floor-z inf", "--up q", "--floor auto --floor-z 1"}) {
        const test::RunResult refused = eval("bad", bad);
        EXPECT_EQ(refused.status, 1) << bad << ": " << refused.err;
        EXPECT_NE(refused.err.find(bad.substr(0, bad.find(' '))), std::string::npos) << bad << ": " << refused.err;
        EXPECT_FALSE(std::filesystem::exists(dir_ / "bad" / "results.jsonl")) << bad;
    }
}

}  // namespace
}  // namespace vpod
