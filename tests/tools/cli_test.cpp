// Runs the vpod program as a user would and checks its output and exit status.

#include "../support/chair_scenes.hpp"
#include "../support/run_vpod.hpp"
#include "../support/scratch_dir.hpp"

#include "vpod/engine/database_file.hpp"
#include "vpod/io/cloud_io.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <vector>
#include <sstream>
#include <string>

namespace {

using vpod::test::RunResult;
using vpod::test::slurp;

class VpodCli : public vpod::test::ScratchDirTest {
protected:
    RunResult run(const std::string& arguments) const { return vpod::test::run_vpod(arguments, dir_); }

    static std::string data(const std::string& name) { return (std::filesystem::path(VPOD_DATA_DIR) / name).string(); }

};

TEST_F(VpodCli, InfoReportsAnOrganizedScan) {
    const RunResult result = run("info --json " + data("pcl/office1.pcd"));
    ASSERT_EQ(result.status, 0) << result.err;
    const nlohmann::json info = nlohmann::json::parse(result.out);
    EXPECT_EQ(info["format"], "pcd-compressed");
    EXPECT_EQ(info["width"], 640);
    EXPECT_EQ(info["height"], 480);
    EXPECT_EQ(info["points"], 307200);
    EXPECT_GT(info["nan_points"].get<int>(), 0);
    EXPECT_LT(info["nan_points"].get<int>(), 307200);
    ASSERT_EQ(info["fields"].size(), 4u);
    EXPECT_EQ(info["fields"][3]["name"], "rgb");
    EXPECT_EQ(info["fields"][3]["type"], "F");
    EXPECT_EQ(info["viewpoint"]["orientation_wxyz"], nlohmann::json::array({0.0, 1.0, 0.0, 0.0}));

    const RunResult text = run("info " + data("pcl/office1.pcd"));
    ASSERT_EQ(text.status, 0);
    EXPECT_NE(text.out.find("640 x 480 (organized)"), std::string::npos) << text.out;
}

TEST_F(VpodCli, BadInputExitsWithStatusTwoAndNamesTheFile) {
    std::ofstream(dir_ / "truncated.pcd") << "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 5\nDATA binary\nabc";
    const RunResult result = run("info " + (dir_ / "truncated.pcd").string());
    EXPECT_EQ(result.status, 2);
    EXPECT_NE(result.err.find((dir_ / "truncated.pcd").string()), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("truncated"), std::string::npos) << result.err;

    const RunResult missing = run("info " + (dir_ / "absent.pcd").string());
    EXPECT_EQ(missing.status, 2);
    EXPECT_NE(missing.err.find("absent.pcd: cannot open"), std::string::npos) << missing.err;
}

TEST_F(VpodCli, ConvertRoundTripsThroughEveryFormat) {
    const std::string source = data("pcl/milk_color.pcd");
    const nlohmann::json original = nlohmann::json::parse(run("info --json " + source).out);
    for (const char* format : {"pcd-ascii", "pcd-binary", "pcd-compressed", "ply", "ply-ascii"}) {
        const std::string out = (dir_ / (std::string("milk.") + format)).string();
        const RunResult converted = run("convert " + source + " " + out + " --format " + format);
        ASSERT_EQ(converted.status, 0) << format << ": " << converted.err;
        const RunResult info = run("info --json " + out);
        ASSERT_EQ(info.status, 0) << format << ": " << info.err;
        const nlohmann::json copy = nlohmann::json::parse(info.out);
        EXPECT_EQ(copy["points"], original["points"]) << format;
        EXPECT_EQ(copy["bbox"], original["bbox"]) << format;
        EXPECT_EQ(copy["nan_points"], original["nan_points"]) << format;
    }
}

TEST_F(VpodCli, FailedConvertLeavesTheExistingOutputAlone) {
    const std::filesystem::path out = dir_ / "kept.pcd";
    ASSERT_EQ(run("convert " + data("pcl/octants.pcd") + " " + out.string()).status, 0);
    const std::string before = slurp(out);
    std::ofstream(dir_ / "bad.pcd") << "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\n1 2 3\n";
    EXPECT_EQ(run("convert " + (dir_ / "bad.pcd").string() + " " + out.string()).status, 2);
    EXPECT_EQ(slurp(out), before);
}

TEST_F(VpodCli, UsageErrorsExitWithStatusOne) {
    EXPECT_EQ(run("convert " + data("pcl/octants.pcd") + " " + (dir_ / "out.unknown").string()).status, 1);
    EXPECT_EQ(run("convert a.pcd b.pcd --format tiff").status, 1);
    EXPECT_EQ(run("").status, 1);
    EXPECT_EQ(run("--help").status, 0);
}

/// Writes a z-up scene: a floor, a 0.5 m cube standing on it, a 4 m wall, and a small box
/// hovering 1 m above the floor, each sampled on a 2 cm grid; returns the PCD's path.
std::filesystem::path write_scene(const std::filesystem::path& dir) {
    std::ofstream out(dir / "scene.xyz");
    auto sample_box = [&](float x0, float y0, float z0, float x1, float y1, float z1) {
        for (float x = x0; x <= x1 + 1e-4f; x += 0.02f)
            for (float y = y0; y <= y1 + 1e-4f; y += 0.02f)
                for (float z = z0; z <= z1 + 1e-4f; z += 0.02f) {
                    const bool surface = x < x0 + 0.01f || x > x1 - 0.01f || y < y0 + 0.01f || y > y1 - 0.01f ||
                                         z < z0 + 0.01f || z > z1 - 0.01f;
                    if (surface) out << x << " " << y << " " << z << "\n";
                }
    };
    sample_box(-1.f, -1.f, 0.f, 3.f, 1.f, 0.f);        // floor, removed by --ground-z
    sample_box(0.f, 0.f, 0.f, 0.5f, 0.5f, 0.5f);       // furniture-sized, on the ground
    sample_box(-1.f, 2.f, 0.f, 3.f, 2.02f, 2.f);       // wall: too large
    sample_box(2.f, -0.5f, 1.f, 2.3f, -0.2f, 1.3f);    // floating: not near the ground
    return dir / "scene.xyz";
}

TEST_F(VpodCli, SegmentReportsEveryClusterWithItsPrefilterVerdict) {
    const std::filesystem::path scene = write_scene(dir_);
    const std::string json = (dir_ / "clusters.json").string(), labeled = (dir_ / "labeled.pcd").string();
    const RunResult result = run("segment " + scene.string() + " --out-json " + json + " --out-cloud " + labeled +
                                 " --ground-z 0.03 --sor-k 0");
    ASSERT_EQ(result.status, 0) << result.err;
    const nlohmann::json clusters = nlohmann::json::parse(slurp(json))["clusters"];
    ASSERT_EQ(clusters.size(), 3u) << clusters.dump(1);
    std::map<std::string, nlohmann::json> by_verdict;
    for (const nlohmann::json& cluster : clusters) by_verdict[cluster["prefilter"]] = cluster;
    ASSERT_EQ(by_verdict.count("kept"), 1u);
    ASSERT_EQ(by_verdict.count("too_large"), 1u);
    ASSERT_EQ(by_verdict.count("not_near_ground"), 1u);
    const nlohmann::json& cube = by_verdict["kept"];
    EXPECT_NEAR(cube["centroid"][0].get<double>(), 0.25, 0.02);
    EXPECT_NEAR(cube["bbox_max"][2].get<double>(), 0.5, 0.01);
    EXPECT_GE(cube["bbox_min"][2].get<double>(), 0.03);

    const RunResult info = run("info --json " + labeled);
    ASSERT_EQ(info.status, 0) << info.err;
    const nlohmann::json fields = nlohmann::json::parse(info.out)["fields"];
    EXPECT_EQ(fields.back()["name"], "label");
}

TEST_F(VpodCli, VfhWritesThe308BinsOfACluster) {
    const std::string csv = (dir_ / "vfh.csv").string();
    const RunResult result = run("vfh " + data("pcl/bun0.pcd") + " --use-file-normals --out " + csv);
    ASSERT_EQ(result.status, 0) << result.err;
    std::stringstream line(slurp(csv));
    std::vector<double> bins;
    for (std::string value; std::getline(line, value, ',');) bins.push_back(std::stod(value));
    ASSERT_EQ(bins.size(), 308u);
    double viewpoint_mass = 0, size_mass = 0;
    for (std::size_t b = 180; b < 308; ++b) viewpoint_mass += bins[b];
    for (std::size_t b = 135; b < 180; ++b) size_mass += bins[b];
    EXPECT_NEAR(viewpoint_mass, 100.0, 1e-3);
    EXPECT_EQ(size_mass, 0.0);

    const RunResult estimated = run("vfh " + data("pcl/milk.pcd") + " --normal-k 10 --out " + csv);
    EXPECT_EQ(estimated.status, 0) << estimated.err;
}

TEST_F(VpodCli, VfhRefusesAClusterWithoutValidPoints) {
    std::ofstream(dir_ / "nan.pcd") << "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\nnan nan nan\nnan nan nan\n";
    const RunResult result = run("vfh " + (dir_ / "nan.pcd").string() + " --out " + (dir_ / "vfh.csv").string());
    EXPECT_EQ(result.status, 2);
    EXPECT_NE(result.err.find("nan.pcd"), std::string::npos) << result.err;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "vfh.csv"));
}

/// A small scene: a table 2.5 m ahead with a chair behind it, a box beside them.
std::filesystem::path write_scan_scene(const std::filesystem::path& dir) {
    std::ofstream(dir / "scene.json") << R"({
        "sensor": {"position": [0, 0, 1.5], "seed": 3, "step_deg": 0.5, "tilt_step_deg": 1},
        "objects": [
            {"builtin": "round_table", "position": [2.5, 0, 0]},
            {"builtin": "office_chair", "class": "chair", "position": [3.3, 0.1, 0], "yaw_deg": 180},
            {"builtin": "box", "position": [2, -1.5, 0], "yaw_deg": 20}
        ]})";
    return dir / "scene.json";
}

TEST_F(VpodCli, ScanWritesALabelledCloudAndItsGroundTruth) {
    const std::filesystem::path scene = write_scan_scene(dir_);
    const RunResult result = run("scan " + scene.string() + " --out " + (dir_ / "scan.pcd").string());
    ASSERT_EQ(result.status, 0) << result.err;
    const vpod::PointCloud cloud = vpod::read_cloud(dir_ / "scan.pcd");
    const nlohmann::json truth = nlohmann::json::parse(slurp(dir_ / "scan.gt.json"));
    ASSERT_EQ(cloud.label.size(), cloud.size());
    std::map<std::uint32_t, std::size_t> counted;
    for (std::uint32_t label : cloud.label) ++counted[label];
    EXPECT_EQ(truth["points"], cloud.size());
    EXPECT_EQ(truth["floor_points"], counted[0]);
    ASSERT_EQ(truth["objects"].size(), 3u);
    std::size_t objects = 0;
    for (const nlohmann::json& object : truth["objects"]) {
        EXPECT_EQ(object["points"], counted[object["id"].get<std::uint32_t>()]) << object.dump();
        EXPECT_GT(object["points"].get<std::size_t>(), 0u) << object.dump();
        objects += object["points"].get<std::size_t>();
    }
    EXPECT_EQ(objects + counted[0], cloud.size());
    EXPECT_EQ(truth["objects"][0]["class"], "table");
    EXPECT_EQ(truth["objects"][1]["type"], "office_chair");
    EXPECT_LT(truth["objects"][1]["visible_fraction"].get<double>(), 1.0);  // partly behind the table
    EXPECT_DOUBLE_EQ(cloud.viewpoint.origin.z(), 1.5);

    // The same scene scans to the same bytes.
    ASSERT_EQ(run("scan " + scene.string() + " --out " + (dir_ / "again.pcd").string()).status, 0);
    EXPECT_EQ(slurp(dir_ / "again.pcd"), slurp(dir_ / "scan.pcd"));
}

TEST_F(VpodCli, ScanOfABadSceneNamesTheFileAndPathAndWritesNothing) {
    const std::map<std::string, std::string> cases = {
        {"/objects/0/colour", R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [{"builtin": "box", "position": [2, 0, 0], "colour": 1}]})"},
        {"/objects/0/position", R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [{"builtin": "box", "position": "here"}]})"},
        {"/objects/0/mesh", R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [{"mesh": "none.obj", "class": "chair", "position": [2, 0, 0]}]})"},
        {"/sensor/position", R"({"sensor": {"position": [2, 0, 0.2]}, "objects": [{"builtin": "box", "position": [2, 0, 0]}]})"},
        {"/objects/1", R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [{"builtin": "box", "position": [2, 0, 0]}, {"builtin": "box", "position": [2, 0, 0]}]})"},
    };
    for (const auto& [pointer, text] : cases) {
        std::ofstream(dir_ / "bad.json") << text;
        const RunResult result = run("scan " + (dir_ / "bad.json").string() + " --out " + (dir_ / "bad.pcd").string());
        EXPECT_EQ(result.status, 2) << pointer;
        EXPECT_NE(result.err.find((dir_ / "bad.json").string() + ": " + pointer + ": "), std::string::npos) << result.err;
        EXPECT_FALSE(std::filesystem::exists(dir_ / "bad.pcd")) << pointer;
        EXPECT_FALSE(std::filesystem::exists(dir_ / "bad.gt.json")) << pointer;
    }
}

TEST_F(VpodCli, SynthOfficeIsDeterministicForASeed) {
    const std::string a = (dir_ / "a").string(), b = (dir_ / "b").string();
    ASSERT_EQ(run("synth office --count 2 --seed 5 --out " + a).status, 0);
    const RunResult json_only = run("synth office --count 2 --seed 5 --json-only --out " + b);
    ASSERT_EQ(json_only.status, 0) << json_only.err;
    for (const char* name : {"office_01", "office_02"}) {
        EXPECT_EQ(slurp(dir_ / "a" / (std::string(name) + ".json")), slurp(dir_ / "b" / (std::string(name) + ".json")));
        EXPECT_TRUE(std::filesystem::exists(dir_ / "a" / (std::string(name) + ".pcd")));
        EXPECT_FALSE(std::filesystem::exists(dir_ / "b" / (std::string(name) + ".pcd")));
    }
    EXPECT_NE(slurp(dir_ / "a" / "office_01.json"), slurp(dir_ / "a" / "office_02.json"));
    // A written scene scans to exactly the cloud synth wrote.
    ASSERT_EQ(run("scan " + (dir_ / "b" / "office_01.json").string() + " --out " + (dir_ / "b" / "office_01.pcd").string()).status, 0);
    EXPECT_EQ(slurp(dir_ / "b" / "office_01.pcd"), slurp(dir_ / "a" / "office_01.pcd"));
    EXPECT_EQ(slurp(dir_ / "b" / "office_01.gt.json"), slurp(dir_ / "a" / "office_01.gt.json"));
}

TEST_F(VpodCli, AcquireWrites112LabelledViewsAndAManifest) {
    const RunResult result = run("acquire --object " + data("reference/chair.json") + " --out " + (dir_ / "chair").string());
    ASSERT_EQ(result.status, 0) << result.err;
    const nlohmann::json manifest = nlohmann::json::parse(slurp(dir_ / "chair" / "manifest.json"));
    EXPECT_EQ(manifest["class"], "chair");
    EXPECT_EQ(manifest["source"]["builtin"], "four_leg_chair");
    ASSERT_EQ(manifest["scans"].size(), 112u);
    std::map<double, int> per_distance;
    for (const nlohmann::json& scan : manifest["scans"]) {
        ++per_distance[scan["distance_m"].get<double>()];
        EXPECT_EQ(scan["class"], "chair");
        EXPECT_EQ(scan["object"], "chair");
    }
    EXPECT_EQ(per_distance, (std::map<double, int>{{0.86, 16}, {1.09, 16}, {1.35, 16}, {1.66, 16}, {2.06, 16}, {2.59, 16}, {3.37, 16}}));
    EXPECT_EQ(manifest["scans"][17]["file"], "chair_d109_r0225.pcd");
    EXPECT_DOUBLE_EQ(manifest["scans"][17]["rotation_deg"].get<double>(), 22.5);
    for (std::size_t i : {0u, 57u, 111u}) {
        const nlohmann::json& scan = manifest["scans"][i];
        const vpod::PointCloud cloud = vpod::read_cloud(dir_ / "chair" / scan["file"].get<std::string>());
        EXPECT_EQ(cloud.size(), scan["points"].get<std::size_t>());
        EXPECT_GT(cloud.size(), 100u);
        for (std::uint32_t label : cloud.label) ASSERT_EQ(label, 1u);  // no floor
    }
}

TEST_F(VpodCli, DbBuildDefaultTakesTheObjectsOfEveryObjectsFolder) {
    std::filesystem::create_directories(dir_ / "a");
    std::filesystem::create_directories(dir_ / "b");
    std::ofstream(dir_ / "a" / "stool.json") << R"({"builtin": "stool", "class": "chair"})";
    std::ofstream(dir_ / "b" / "tall_stool.json") << R"({"builtin": "stool", "params": {"seat_height": 0.78}, "class": "chair"})";
    const std::string db = (dir_ / "db.vpod").string();
    const RunResult built =
        run("db build --default --objects " + (dir_ / "a").string() + " --objects " + (dir_ / "b").string() + " --out " + db);
    ASSERT_EQ(built.status, 0) << built.err;
    const vpod::ModelDatabase database = vpod::load_database(db);
    ASSERT_EQ(database.full_models.size(), 224u);
    EXPECT_EQ(database.full_models.front().name.rfind("stool_d", 0), 0u) << "folder a first";
    EXPECT_EQ(database.full_models.back().name.rfind("tall_stool_d", 0), 0u);

    const RunResult unknown = run("db build --default --objects " + (dir_ / "a").string() + " --objects " +
                                  (dir_ / "b").string() + " --types tall_stool,desk --out " + db);
    EXPECT_EQ(unknown.status, 1);
    EXPECT_NE(unknown.err.find("no object 'desk' (known: stool, tall_stool)"), std::string::npos) << unknown.err;

    std::ofstream(dir_ / "b" / "stool.json") << R"({"builtin": "stool", "class": "chair"})";
    const RunResult twice =
        run("db build --default --objects " + (dir_ / "a").string() + " --objects " + (dir_ / "b").string() + " --out " + db);
    EXPECT_EQ(twice.status, 1);
    EXPECT_NE(twice.err.find("object 'stool' is in both"), std::string::npos) << twice.err;
}

TEST_F(VpodCli, AcquireListsTheBuiltinsAndRefusesBadObjects) {
    const RunResult list = run("acquire --list");
    ASSERT_EQ(list.status, 0);
    EXPECT_NE(list.out.find("office_chair (chair)"), std::string::npos) << list.out;
    EXPECT_NE(list.out.find("round_table (table)"), std::string::npos);
    EXPECT_NE(list.out.find("armrests"), std::string::npos);

    const RunResult unknown = run("acquire --builtin sofa --out " + (dir_ / "sofa").string());
    EXPECT_EQ(unknown.status, 2);
    EXPECT_NE(unknown.err.find("sofa"), std::string::npos) << unknown.err;
    const RunResult range = run("acquire --builtin box --param height=9 --out " + (dir_ / "box").string());
    EXPECT_EQ(range.status, 2);
    EXPECT_NE(range.err.find("/params/height"), std::string::npos) << range.err;
    EXPECT_EQ(run("acquire --mesh " + data("meshes/aws_ChairA_01.obj") + " --out " + (dir_ / "mesh").string()).status, 1);
    EXPECT_EQ(run("acquire --builtin box --mesh x.obj --out " + (dir_ / "both").string()).status, 1);
    for (const char* out : {"sofa", "box", "mesh", "both"}) EXPECT_FALSE(std::filesystem::exists(dir_ / out)) << out;
}

/// A labelled scan of bare floor (a 0.5 m square, 2 cm grid): detect finds no cluster in it, fast.
std::filesystem::path write_floor_scan(const std::filesystem::path& dir) {
    std::ofstream out(dir / "floor.pcd");
    out << "FIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 625\nHEIGHT 1\n"
           "VIEWPOINT 0 0 1.5 1 0 0 0\nPOINTS 625\nDATA ascii\n";
    for (int i = 0; i < 25; ++i)
        for (int j = 0; j < 25; ++j) out << 1 + 0.02 * i << " " << 0.02 * j << " 0 0\n";
    return dir / "floor.pcd";
}

/// The engine tests' chairs-only database as a file.
std::string write_chair_db(const std::filesystem::path& dir) {
    vpod::save_database(vpod::test::chair_database(), dir / "chairs.vpod");
    return (dir / "chairs.vpod").string();
}

TEST_F(VpodCli, NoOutputMayBeAnInputOrAnotherOutput) {
    const std::filesystem::path scan = write_floor_scan(dir_);
    const std::string db = write_chair_db(dir_);
    std::filesystem::create_hard_link(scan, dir_ / "hard.pcd");
    std::filesystem::create_symlink(scan, dir_ / "soft.pcd");
    std::filesystem::create_directories(dir_ / "sub");
    std::filesystem::copy_file(write_scan_scene(dir_), dir_ / "s.gt.json");
    std::filesystem::create_directories(dir_ / "models");
    std::ofstream(dir_ / "models" / "manifest.json") << R"({"class": "chair", "scans": []})";
    const std::string d = dir_.string() + "/", floor = scan.string();
    const std::map<std::string, std::vector<std::string>> cases = {
        {"detect " + floor + " --db " + db + " --out " + d + "./floor.pcd", {"--out", "SCAN"}},
        {"detect " + floor + " --db " + db + " --out " + db, {"--out", "--db"}},
        {"detect " + floor + " --db " + db + " --out " + d + "d.json --cloud-out " + d + "hard.pcd", {"--cloud-out", "SCAN"}},
        {"detect " + floor + " --db " + db + " --out " + d + "x.ply --cloud-out " + d + "sub/../x.ply", {"--out", "--cloud-out"}},
        {"segment " + floor + " --out-json " + d + "soft.pcd", {"--out-json", "IN"}},
        {"vfh " + floor + " --out " + floor, {"--out", "IN"}},
        {"convert " + floor + " " + d + "hard.pcd", {"OUT", "IN"}},
        {"scan " + d + "s.gt.json --out " + d + "s.pcd", {"ground truth", "SCENE"}},
        {"db build --models " + d + "models --out " + d + "models/manifest.json", {"--out", "--models"}},
    };
    const std::string scan_bytes = slurp(scan), db_bytes = slurp(db), scene_bytes = slurp(dir_ / "s.gt.json");
    for (const auto& [arguments, names] : cases) {
        const RunResult result = run(arguments);
        EXPECT_EQ(result.status, 1) << arguments << "\n" << result.err;
        for (const std::string& name : names) EXPECT_NE(result.err.find(name + " ("), std::string::npos) << result.err;
    }
    EXPECT_EQ(slurp(scan), scan_bytes);
    EXPECT_EQ(slurp(db), db_bytes);
    EXPECT_EQ(slurp(dir_ / "s.gt.json"), scene_bytes);
    EXPECT_TRUE(std::filesystem::is_symlink(dir_ / "soft.pcd"));
    EXPECT_FALSE(std::filesystem::exists(dir_ / "x.ply"));
    EXPECT_FALSE(std::filesystem::exists(dir_ / "d.json"));

    // Streams are not files: both outputs may go to one.
    const RunResult discarded = run("segment " + floor + " --out-json /dev/null --out-cloud /dev/null");
    EXPECT_EQ(discarded.status, 0) << discarded.err;
}

TEST_F(VpodCli, DetectThatFailsLeavesEveryOutputAsItWas) {
    const std::string scan = write_floor_scan(dir_).string(), db = write_chair_db(dir_);
    const std::string out = (dir_ / "detections.json").string(), cloud = (dir_ / "cloud.ply").string();
    std::ofstream(out) << "old detections";
    std::ofstream(cloud) << "old cloud";
    std::ofstream(dir_ / "bad.gt.json") << "{\"objects\": [";
    std::ofstream(dir_ / "floor.gt.json") << "{\"objects\": []}";
    const std::string detect = "detect " + scan + " --db " + db + " --out " + out;
    for (const std::string& more : {" --cloud-out " + (dir_ / "none" / "c.ply").string(), std::string(" --cloud-out /dev/full"),
                                    " --cloud-out " + cloud + " --truth " + (dir_ / "missing.gt.json").string(),
                                    " --cloud-out " + cloud + " --truth " + (dir_ / "bad.gt.json").string()}) {
        const RunResult result = run(detect + more);
        EXPECT_EQ(result.status, 2) << more << "\n" << result.err;
        EXPECT_EQ(slurp(out), "old detections") << more;
        EXPECT_EQ(slurp(cloud), "old cloud") << more;
    }
    EXPECT_TRUE(std::filesystem::is_character_file("/dev/full"));
    const RunResult result = run(detect + " --cloud-out " + cloud + " --truth " + (dir_ / "floor.gt.json").string());
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_TRUE(nlohmann::json::parse(slurp(out)).contains("detections"));
    EXPECT_EQ(vpod::read_cloud(cloud).size(), 625u);
    EXPECT_NE(result.out.find("furniture found: 0 of 0"), std::string::npos) << result.out;
}

TEST_F(VpodCli, OutputsStreamToDevicesPipesAndStandardOutputAndFollowLinks) {
    const std::string scan = write_floor_scan(dir_).string(), db = write_chair_db(dir_);
    const std::string detect = "detect " + scan + " --db " + db;
    for (const char* stream : {"-", "/dev/stdout"}) {
        const RunResult result = run(detect + " --out " + stream);
        ASSERT_EQ(result.status, 0) << stream << ": " << result.err;
        EXPECT_EQ(result.out.rfind("{\n", 0), 0u) << result.out;
        EXPECT_NE(result.out.find("\"detections\""), std::string::npos) << result.out;
    }
    EXPECT_TRUE(std::filesystem::is_symlink("/dev/stdout"));
    const RunResult discarded = run(detect + " --out /dev/null --cloud-out /dev/null");
    EXPECT_EQ(discarded.status, 0) << discarded.err;
    EXPECT_TRUE(std::filesystem::is_character_file("/dev/null"));

    // A link is followed: its target is replaced, in the target's folder, and the link stays.
    std::filesystem::create_directories(dir_ / "real");
    std::ofstream(dir_ / "real" / "detections.json") << "old";
    std::filesystem::create_symlink(dir_ / "real" / "detections.json", dir_ / "link.json");
    ASSERT_EQ(run(detect + " --out " + (dir_ / "link.json").string()).status, 0);
    EXPECT_TRUE(std::filesystem::is_symlink(dir_ / "link.json"));
    EXPECT_TRUE(nlohmann::json::parse(slurp(dir_ / "real" / "detections.json")).contains("detections"));
}

}  // namespace
