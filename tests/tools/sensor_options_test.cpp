// --sensor and --sensor-height: what they keep of the scene's sensor, what they refuse, and the
// commands that take them.

#include "vpod/sensor_options.hpp"

#include "../support/run_vpod.hpp"
#include "../support/scratch_dir.hpp"

#include "vpod/io/cloud_io.hpp"
#include "vpod/scanner/scene.hpp"
#include "vpod/scanner/sensor_profiles.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod::cli {
namespace {

using vpod::test::RunResult;
using vpod::test::slurp;

class SensorOptions : public vpod::test::ScratchDirTest {
protected:
    RunResult run(const std::string& arguments) const { return vpod::test::run_vpod(arguments, dir_); }

    /// The choice the command line `arguments` makes, parsed as a command would.
    static SensorChoice parsed(const std::vector<std::string>& arguments) {
        CLI::App app;
        SensorChoice choice;
        add_sensor_options(app, choice);
        std::vector<std::string> reversed(arguments.rbegin(), arguments.rend());
        app.parse(reversed);
        return choice;
    }

    /// The message CLI11 gives for `arguments`, or "accepted".
    static std::string refusal(const std::vector<std::string>& arguments) {
        try {
            (void)parsed(arguments);
        } catch (const CLI::ParseError& e) {
            return e.what();
        }
        return "accepted";
    }

    /// A scene file with a box 2.5 m ahead, its sensor 1.5 m up at (0.2, -0.1) heading 10 deg.
    std::filesystem::path scene() const {
        std::ofstream(dir_ / "scene.json") << R"({"sensor": {"position": [0.2, -0.1, 1.5], "yaw_deg": 10, "seed": 5,
            "step_deg": 1, "tilt_step_deg": 1}, "objects": [{"builtin": "box", "position": [2.5, 0, 0]}]})";
        return dir_ / "scene.json";
    }

    static scanner::SensorModel scene_sensor() {
        scanner::SensorModel base;
        base.position = {0.2f, -0.1f, 1.5f};
        base.yaw_deg = 10;
        base.seed = 5;
        base.step_deg = 1;
        return base;
    }
};

TEST_F(SensorOptions, AProfileKeepsTheScenesPlaceHeadingAndSeed) {
    const scanner::SensorModel base = scene_sensor();
    const scanner::SensorModel kinect = chosen_sensor(parsed({"--sensor", "kinect"}), base);
    scanner::SensorModel expected = scanner::sensor_profile("kinect");
    expected.position = {0.2f, -0.1f, 1.35f};  // the profile's own height
    expected.yaw_deg = 10;
    expected.seed = 5;
    EXPECT_EQ(scanner::sensor_to_json(kinect), scanner::sensor_to_json(expected));
    expected.position.z() = 1.0f;
    EXPECT_EQ(scanner::sensor_to_json(chosen_sensor(parsed({"--sensor", "kinect", "--sensor-height", "1.0"}), base)),
              scanner::sensor_to_json(expected));
    // Only a height: the scene's own sensor, moved up or down.
    scanner::SensorModel lowered = base;
    lowered.position.z() = 1.27f;
    EXPECT_EQ(scanner::sensor_to_json(chosen_sensor(parsed({"--sensor-height", "1.27"}), base)),
              scanner::sensor_to_json(lowered));
    // Nothing chosen: the scene's sensor as it is.
    EXPECT_FALSE(parsed({}).chosen());
    EXPECT_EQ(scanner::sensor_to_json(chosen_sensor(parsed({}), base)), scanner::sensor_to_json(base));
    EXPECT_TRUE(sensor_choice_json(parsed({})).is_null());
    const nlohmann::json recorded = sensor_choice_json(parsed({"--sensor", "sparse-360"}));
    EXPECT_EQ(recorded["sensor"]["projection"], "spherical");
    EXPECT_FALSE(recorded["sensor"].contains("position"));
    EXPECT_NEAR(recorded["height_m"].get<double>(), 1.27, 1e-6);
}

TEST_F(SensorOptions, ASensorFileChangesAProfile) {
    std::ofstream(dir_ / "short.json") << R"({"profile": "kinect", "max_range": 3})";
    const scanner::SensorModel sensor = chosen_sensor(parsed({"--sensor", (dir_ / "short.json").string()}), scene_sensor());
    EXPECT_EQ(sensor.projection, scanner::Projection::pinhole);
    EXPECT_FLOAT_EQ(sensor.max_range, 3);
    EXPECT_FLOAT_EQ(sensor.position.x(), 0.2f);
    EXPECT_FLOAT_EQ(sensor.position.z(), 1.35f);
    std::ofstream(dir_ / "placed.json") << R"({"profile": "kinect", "position": [0, 0, 1]})";
    try {
        (void)chosen_sensor(parsed({"--sensor", (dir_ / "placed.json").string()}), scene_sensor());
        ADD_FAILURE() << "took a position from a sensor file";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("placed.json: /position: comes from the scene"), std::string::npos)
            << e.what();
    }
}

TEST_F(SensorOptions, BadValuesAreUsageErrorsNamingTheOption) {
    const std::string unknown = refusal({"--sensor", "velodyne"});
    EXPECT_NE(unknown.find("--sensor"), std::string::npos) << unknown;
    EXPECT_NE(unknown.find("'velodyne' is neither a sensor profile (ptu-hokuyo, sparse-360, kinect"), std::string::npos)
        << unknown;
    for (const char* height : {"nan", "inf", "-1", "0", "0.01", "11", "1e40", "tall"}) {
        const std::string message = refusal({"--sensor-height", height});
        EXPECT_NE(message.find("--sensor-height"), std::string::npos) << height << ": " << message;
    }
    EXPECT_EQ(refusal({"--sensor-height", "0.05"}), "accepted");
    EXPECT_EQ(refusal({"--sensor-height", "10"}), "accepted");
    const RunResult result = run("scan " + scene().string() + " --sensor nope --out " + (dir_ / "s.pcd").string());
    EXPECT_EQ(result.status, 1) << result.err;
    EXPECT_NE(result.err.find("--sensor"), std::string::npos) << result.err;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "s.pcd"));
    const RunResult low = run("scan " + scene().string() + " --sensor-height -2 --out " + (dir_ / "s.pcd").string());
    EXPECT_EQ(low.status, 1) << low.err;
    EXPECT_NE(low.err.find("--sensor-height"), std::string::npos) << low.err;
    // A bad sensor file is an input error naming the file and the key.
    std::ofstream(dir_ / "bad.json") << R"({"projection": "pinhole", "columns": 0})";
    const RunResult bad = run("scan " + scene().string() + " --sensor " + (dir_ / "bad.json").string() + " --out " +
                              (dir_ / "s.pcd").string());
    EXPECT_EQ(bad.status, 2) << bad.err;
    EXPECT_NE(bad.err.find("bad.json: /columns: columns must be >= 1"), std::string::npos) << bad.err;
}

TEST_F(SensorOptions, HelpListsTheProfiles) {
    const RunResult result = run("scan --sensor help");
    EXPECT_EQ(result.status, 0) << result.err;
    for (const scanner::SensorProfile& profile : scanner::sensor_profiles())
        EXPECT_NE(result.out.find(std::string(profile.name) + ": "), std::string::npos) << result.out;
    const RunResult usage = run("acquire --help");
    EXPECT_NE(usage.out.find("--sensor-height"), std::string::npos) << usage.out;
    EXPECT_NE(usage.out.find("ptu-hokuyo, sparse-360, kinect"), std::string::npos) << usage.out;
}

TEST_F(SensorOptions, ScanUsesTheChosenSensorAndRecordsIt) {
    const std::filesystem::path cloud = dir_ / "k.pcd";
    const RunResult result =
        run("scan " + scene().string() + " --sensor kinect --sensor-height 1.0 --out " + cloud.string());
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_NE(result.out.find("from 307200 rays"), std::string::npos) << result.out;
    const nlohmann::json truth = nlohmann::json::parse(slurp(dir_ / "k.gt.json"));
    EXPECT_EQ(truth["sensor"]["projection"], "pinhole");
    EXPECT_EQ(truth["sensor"]["position"], nlohmann::json({0.2, -0.1, 1.0}));
    EXPECT_EQ(truth["sensor"]["yaw_deg"], 10);
    EXPECT_EQ(truth["sensor"]["seed"], 5);
    EXPECT_EQ(truth["rays_cast"], 640 * 480);
    EXPECT_GT(truth["objects"][0]["points"].get<std::size_t>(), 1000u);
    const PointCloud scanned = read_cloud(cloud);
    EXPECT_NEAR(scanned.viewpoint.origin.z(), 1.0, 1e-6);
    const Eigen::Vector3d axis = scanned.viewpoint.orientation * Eigen::Vector3d::UnitX();
    EXPECT_NEAR(std::asin(axis.z()) * 180 / std::numbers::pi, -20, 1e-3);  // the profile's pitch
}

TEST_F(SensorOptions, SynthAndAcquireTakeTheSensor) {
    const RunResult synth =
        run("synth office --count 1 --json-only --sensor sparse-360 --sensor-height 1.1 --out " + (dir_ / "o").string());
    ASSERT_EQ(synth.status, 0) << synth.err;
    const nlohmann::json office = nlohmann::json::parse(slurp(dir_ / "o" / "office_01.json"));
    EXPECT_EQ(office["sensor"]["projection"], "spherical");
    EXPECT_NEAR(office["sensor"]["position"][2].get<double>(), 1.1, 1e-6);
    const RunResult acquired = run("acquire --builtin box --sensor sparse-360 --out " + (dir_ / "a").string());
    ASSERT_EQ(acquired.status, 0) << acquired.err;
    const nlohmann::json manifest = nlohmann::json::parse(slurp(dir_ / "a" / "manifest.json"));
    EXPECT_EQ(manifest["sensor"]["projection"], "spherical");
    EXPECT_EQ(manifest["sensor"]["tilt_min_deg"], -85);  // adapted for acquisition
    EXPECT_NEAR(manifest["sensor"]["position"][2].get<double>(), 1.27, 1e-6);
    ASSERT_EQ(manifest["scans"].size(), 112u);
    for (const nlohmann::json& view : manifest["scans"]) {
        EXPECT_GT(view["points"].get<std::size_t>(), 20u) << view.dump();
        EXPECT_EQ(view["pitch_deg"], 0);
    }
}

TEST_F(SensorOptions, DbBuildWidensTheNormalRadiusForASparserSensorUnlessGivenOne) {
    // sparse-360's returns lie 5.2 cm apart at 3 m: the normals' disc grows to 2 / sqrt(pi) x that.
    const auto radius = [&](const std::string& options) {
        const std::filesystem::path db = dir_ / "db.vpod";
        const RunResult built = run("db build --default --types stool --out " + db.string() + " " + options);
        EXPECT_EQ(built.status, 0) << built.err;
        const RunResult info = run("db info --json " + db.string());
        return nlohmann::json::parse(info.out)["parameters"]["features"]["normal_radius_m"].get<double>();
    };
    EXPECT_NEAR(radius("--sensor sparse-360"), 2 / std::sqrt(std::numbers::pi) * 3 * std::numbers::pi / 180, 1e-5);
    EXPECT_NEAR(radius("--sensor sparse-360 --normal-radius 0.03"), 0.03, 1e-6);
    EXPECT_NEAR(radius(""), 0.03, 1e-6);
}

TEST_F(SensorOptions, DbBuildFromModelsTakesTheNormalRadiusFromTheManifestsSensor) {
    const RunResult acquired = run("acquire --builtin stool --sensor sparse-360 --out " + (dir_ / "sparse").string());
    ASSERT_EQ(acquired.status, 0) << acquired.err;
    const auto build = [&](const std::filesystem::path& models, const std::string& options) {
        return run("db build --models " + models.string() + " --out " + (dir_ / "db.vpod").string() + " " + options);
    };
    const auto radius = [&] {
        const RunResult info = run("db info --json " + (dir_ / "db.vpod").string());
        return nlohmann::json::parse(info.out)["parameters"]["features"]["normal_radius_m"].get<double>();
    };
    const double sparse = 2 / std::sqrt(std::numbers::pi) * 3 * std::numbers::pi / 180;
    ASSERT_EQ(build(dir_ / "sparse", "").status, 0);
    EXPECT_NEAR(radius(), sparse, 1e-5);

    // A manifest written by hand without a sensor counts as 3 cm; beside the sparse one, the sparser wins.
    std::filesystem::create_directories(dir_ / "all");
    const auto rewritten = [&](const std::string& name, const auto& edit) {
        std::filesystem::copy(dir_ / "sparse", dir_ / "all" / name, std::filesystem::copy_options::recursive);
        const std::filesystem::path file = dir_ / "all" / name / "manifest.json";
        nlohmann::json manifest = nlohmann::json::parse(slurp(file));
        edit(manifest);
        std::ofstream(file) << manifest.dump();
    };
    rewritten("a", [](nlohmann::json& m) { m.erase("sensor"); });
    ASSERT_EQ(build(dir_ / "all" / "a", "").status, 0);
    EXPECT_NEAR(radius(), 0.03, 1e-6);
    rewritten("b", [](nlohmann::json&) {});
    ASSERT_EQ(build(dir_ / "all", "").status, 0);
    EXPECT_NEAR(radius(), sparse, 1e-5);

    // A record that is not a sensor is refused, naming the file and the key, unless the radius is given.
    rewritten("c", [](nlohmann::json& m) { m["sensor"]["step_deg"] = -1; });
    const RunResult refused = build(dir_ / "all", "");
    EXPECT_EQ(refused.status, 1) << refused.err;
    EXPECT_NE(refused.err.find((dir_ / "all" / "c" / "manifest.json").string() + ": /sensor/step_deg"), std::string::npos)
        << refused.err;
    EXPECT_NE(refused.err.find("--normal-radius"), std::string::npos) << refused.err;
    ASSERT_EQ(build(dir_ / "all", "--normal-radius 0.04").status, 0);
    EXPECT_NEAR(radius(), 0.04, 1e-6);
}

TEST_F(SensorOptions, EvalRefusesASensorForScansItDoesNotMake) {
    std::filesystem::create_directories(dir_ / "scans");
    std::ofstream(dir_ / "scans" / "a.pcd") << "not read";
    const RunResult result = run("eval --scenes " + (dir_ / "scans").string() + " --db none.vpod --out " +
                                 (dir_ / "out").string() + " --sensor kinect");
    EXPECT_EQ(result.status, 1) << result.err;
    EXPECT_NE(result.err.find("--sensor"), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("a.pcd is a scan"), std::string::npos) << result.err;
}

TEST_F(SensorOptions, AScanSensorUnlikeTheDatabasesIsNamedWithTheDatabaseToBuild) {
    // As `db build --default` records it: the acquisition sensor's keys and its profile.
    const auto record = [](const std::string& profile, float height) {
        scanner::SensorModel sensor;
        sensor.position.z() = height;
        return nlohmann::json{{"sensor", scanner::sensor_to_json(sensor)}, {"profile", profile}}.dump();
    };
    const std::string laser = record("ptu-hokuyo", 1.5f);

    const std::string kinect = sensor_mismatch(parsed({"--sensor", "kinect"}), laser);
    EXPECT_NE(kinect.find("made with kinect at 1.35 m"), std::string::npos) << kinect;
    EXPECT_NE(kinect.find("acquired with ptu-hokuyo at 1.50 m"), std::string::npos) << kinect;
    EXPECT_NE(kinect.find("vpod db build --default --sensor kinect --sensor-height 1.35"), std::string::npos) << kinect;

    const std::string lower = sensor_mismatch(parsed({"--sensor-height", "1.0"}), laser);
    EXPECT_NE(lower.find("--sensor ptu-hokuyo --sensor-height 1.00"), std::string::npos) << lower;

    EXPECT_EQ(sensor_mismatch(parsed({"--sensor", "ptu-hokuyo"}), laser), "");
    EXPECT_EQ(sensor_mismatch(parsed({"--sensor-height", "1.54"}), laser), "") << "within 5 cm";
    EXPECT_EQ(sensor_mismatch(parsed({"--sensor", "kinect"}), record("kinect", 1.34f)), "");
    EXPECT_EQ(sensor_mismatch(parsed({}), laser), "") << "scene files' own sensors are not compared";
    EXPECT_EQ(sensor_mismatch(parsed({"--sensor", "kinect"}), "unknown"), "") << "a database that names no sensor";
}

}  // namespace
}  // namespace vpod::cli
