#include "vpod/scanner/scene.hpp"

#include "../support/scratch_dir.hpp"

#include "vpod/io/error.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace vpod::scanner {
namespace {

class SceneFile : public vpod::test::ScratchDirTest {
protected:
    std::filesystem::path write(const std::string& name, const std::string& text) const {
        std::ofstream(dir_ / name) << text;
        return dir_ / name;
    }

    /// The message load_scene throws for `text`, checked to name the file and `pointer`.
    template <typename Error>
    std::string error_of(const std::string& text, const std::string& pointer) const {
        const std::filesystem::path file = write("bad_scene.json", text);
        try {
            load_scene(file);
        } catch (const Error& error) {
            const std::string message = error.what();
            const std::string expected = file.string() + ": " + (pointer.empty() ? "" : pointer + ": ");
            EXPECT_NE(message.find(expected), std::string::npos) << message;
            return message;
        } catch (const std::exception& error) {
            ADD_FAILURE() << "wrong exception type: " << error.what();
            return {};
        }
        ADD_FAILURE() << "accepted: " << text;
        return {};
    }

};

constexpr const char* kSensor = R"("sensor": {"position": [0, 0, 1.5]})";

std::string scene_with(const std::string& objects) {
    return std::string("{") + kSensor + R"(, "objects": [)" + objects + "]}";
}

TEST_F(SceneFile, ReadsBuiltinsAndMeshesIntoTheWorldFrameWithLabelsInOrder) {
    std::ofstream(dir_ / "tri.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    const std::filesystem::path file = write("scene.json", R"({
        "comment": "two objects",
        "sensor": {"position": [0, 0, 1.2], "yaw_deg": 30, "seed": 9, "step_deg": 0.5},
        "floor": false,
        "objects": [
            {"builtin": "box", "params": {"length": 0.2, "width": 0.4, "height": 0.6}, "position": [2, 1, 0], "yaw_deg": 90},
            {"mesh": "tri.obj", "scale": 2, "class": "table", "position": [-2, 0, 0]}
        ]})");
    const LoadedScene loaded = load_scene(file);
    EXPECT_FLOAT_EQ(loaded.scene.sensor.position.z(), 1.2f);
    EXPECT_FLOAT_EQ(loaded.scene.sensor.yaw_deg, 30.0f);
    EXPECT_FLOAT_EQ(loaded.scene.sensor.step_deg, 0.5f);
    EXPECT_FLOAT_EQ(loaded.scene.sensor.tilt_min_deg, SensorModel{}.tilt_min_deg);
    EXPECT_EQ(loaded.scene.sensor.seed, 9u);
    EXPECT_FALSE(loaded.scene.floor);
    ASSERT_EQ(loaded.world.size(), 2u);
    EXPECT_EQ(loaded.world[0].label, 1u);
    EXPECT_EQ(loaded.world[1].label, 2u);
    EXPECT_EQ(loaded.scene.objects[0].object_class, ObjectClass::other);  // the builtin's class
    EXPECT_EQ(loaded.scene.objects[1].object_class, ObjectClass::table);

    // The box, 0.2 along x and 0.4 along y, turned by 90 deg: 0.4 along x, 0.2 along y.
    const Eigen::AlignedBox3f box = mesh_bounds(loaded.world[0].mesh);
    EXPECT_NEAR(box.min().x(), 1.8f, 1e-5f);
    EXPECT_NEAR(box.max().x(), 2.2f, 1e-5f);
    EXPECT_NEAR(box.min().y(), 0.9f, 1e-5f);
    EXPECT_NEAR(box.max().y(), 1.1f, 1e-5f);
    EXPECT_NEAR(box.max().z(), 0.6f, 1e-5f);
    // The tetrahedron, doubled, footprint centred on (-2, 0).
    const Eigen::AlignedBox3f tetra = mesh_bounds(loaded.world[1].mesh);
    EXPECT_NEAR(tetra.min().x(), -3.0f, 1e-5f);
    EXPECT_NEAR(tetra.max().x(), -1.0f, 1e-5f);
    EXPECT_NEAR(tetra.max().z(), 2.0f, 1e-5f);
    EXPECT_EQ(std::get<MeshSource>(loaded.scene.objects[1].source).resolved, dir_ / "tri.obj");

    // Written back and read again: the same scene, value for value.
    const nlohmann::json json = scene_to_json(loaded.scene);
    EXPECT_EQ(scene_to_json(parse_scene(json, file)), json);
    EXPECT_EQ(json["objects"][0]["position"], nlohmann::json::array({2.0, 1.0, 0.0}));
    EXPECT_EQ(json["sensor"]["position"][2], 1.2);  // shortest decimal, not 1.2000000476837158
}

TEST_F(SceneFile, RejectsUnknownKeysEverywhere) {
    const std::string top = error_of<std::invalid_argument>(
        std::string("{") + kSensor + R"(, "objects": [], "lights": 1})", "/lights");
    EXPECT_NE(top.find("unknown key"), std::string::npos) << top;
    error_of<std::invalid_argument>(R"({"sensor": {"position": [0, 0, 1.5], "fov": 90}, "objects": []})", "/sensor/fov");
    error_of<std::invalid_argument>(scene_with(R"({"builtin": "box", "position": [2, 0, 0], "colour": "red"})"),
                                    "/objects/0/colour");
    error_of<std::invalid_argument>(scene_with(R"({"builtin": "box", "position": [2, 0, 0], "up": "y"})"),
                                    "/objects/0/up");
    const std::string param = error_of<std::invalid_argument>(
        scene_with(R"({"builtin": "box", "params": {"depth": 1}, "position": [2, 0, 0]})"), "/objects/0/params/depth");
    EXPECT_NE(param.find("unknown parameter of box"), std::string::npos) << param;
    const std::string type = error_of<std::invalid_argument>(scene_with(R"({"builtin": "sofa", "position": [2, 0, 0]})"),
                                                             "/objects/0/builtin");
    EXPECT_NE(type.find("sofa"), std::string::npos) << type;
}

TEST_F(SceneFile, RejectsMissingFields) {
    error_of<std::invalid_argument>(R"({"objects": []})", "/");
    error_of<std::invalid_argument>(std::string("{") + kSensor + "}", "/");
    error_of<std::invalid_argument>(R"({"sensor": {"yaw_deg": 0}, "objects": []})", "/sensor");
    const std::string position = error_of<std::invalid_argument>(scene_with(R"({"builtin": "box"})"), "/objects/0");
    EXPECT_NE(position.find("missing field 'position'"), std::string::npos) << position;
    error_of<std::invalid_argument>(scene_with(R"({"builtin": "box", "position": [2, 0, 0]}, {"position": [3, 0, 0]})"),
                                    "/objects/1");
    const std::string mesh_class = error_of<std::invalid_argument>(
        scene_with(R"({"mesh": "chair.obj", "position": [2, 0, 0]})"), "/objects/0");
    EXPECT_NE(mesh_class.find("'class'"), std::string::npos) << mesh_class;
}

TEST_F(SceneFile, RejectsWrongTypesAndValues) {
    const std::string position = error_of<std::invalid_argument>(
        scene_with(R"({"builtin": "box", "position": [2, 0]})"), "/objects/0/position");
    EXPECT_NE(position.find("expected an array of 3 numbers"), std::string::npos) << position;
    error_of<std::invalid_argument>(scene_with(R"({"builtin": "box", "position": [2, "0", 0]})"), "/objects/0/position");
    error_of<std::invalid_argument>(scene_with(R"({"builtin": "box", "position": [2, 0, 0], "yaw_deg": "north"})"),
                                    "/objects/0/yaw_deg");
    error_of<std::invalid_argument>(scene_with(R"({"builtin": 7, "position": [2, 0, 0]})"), "/objects/0/builtin");
    error_of<std::invalid_argument>(scene_with(R"({"builtin": "box", "class": "sofa", "position": [2, 0, 0]})"),
                                    "/objects/0/class");
    const std::string range = error_of<std::invalid_argument>(
        scene_with(R"({"builtin": "box", "params": {"height": 9}, "position": [2, 0, 0]})"), "/objects/0/params/height");
    EXPECT_NE(range.find("outside"), std::string::npos) << range;
    error_of<std::invalid_argument>(scene_with(R"({"builtin": "box", "params": {"height": true}, "position": [2, 0, 0]})"),
                                    "/objects/0/params/height");
    error_of<std::invalid_argument>(scene_with(R"({"mesh": "a.obj", "class": "chair", "scale": 2, "height_m": 1, "position": [2, 0, 0]})"),
                                    "/objects/0/height_m");
    error_of<std::invalid_argument>(scene_with(R"({"mesh": "a.obj", "class": "chair", "up": "w", "position": [2, 0, 0]})"),
                                    "/objects/0/up");
    error_of<std::invalid_argument>(std::string("{") + kSensor + R"(, "objects": {}})", "/objects");
    error_of<std::invalid_argument>(std::string("{") + kSensor + R"(, "floor": 1, "objects": []})", "/floor");
    error_of<std::invalid_argument>(R"({"sensor": {"position": [0, 0, 1.5], "seed": -1}, "objects": []})", "/sensor/seed");
    error_of<std::invalid_argument>(R"({"sensor": {"position": [0, 0, 1.5], "step_deg": 0}, "objects": []})", "/sensor/step_deg");
    error_of<std::invalid_argument>("[1, 2]", "/");
}

TEST_F(SceneFile, RejectsMissingAndEmptyMeshes) {
    const std::string missing = error_of<IoError>(
        scene_with(R"({"mesh": "absent.obj", "class": "chair", "position": [2, 0, 0]})"), "/objects/0/mesh");
    EXPECT_NE(missing.find("absent.obj"), std::string::npos) << missing;
    std::ofstream(dir_ / "points.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    const std::filesystem::path file = write(
        "scene.json", scene_with(R"({"builtin": "box", "position": [2, 0, 0]}, {"mesh": "points.obj", "class": "other", "position": [-2, 0, 0]})"));
    try {
        load_scene(file);
        ADD_FAILURE() << "a mesh without triangles was accepted";
    } catch (const std::exception& error) {  // no triangles: refused by the reader or by the scene
        const std::string message = error.what();
        EXPECT_NE(message.find(file.string() + ": /objects/1/mesh: "), std::string::npos) << message;
    }
}

TEST_F(SceneFile, RejectsAnObjectInsideAnother) {
    const std::string inside = error_of<std::invalid_argument>(
        scene_with(R"({"builtin": "box", "params": {"length": 1, "width": 1, "height": 1}, "position": [3, 0, 0]},
                      {"builtin": "box", "params": {"length": 0.2, "width": 0.2, "height": 0.2}, "position": [3.1, 0, 0.3]})"),
        "/objects/1");
    EXPECT_NE(inside.find("inside /objects/0 (box)"), std::string::npos) << inside;
    error_of<std::invalid_argument>(
        scene_with(R"({"builtin": "office_chair", "position": [2, 0, 0]}, {"builtin": "office_chair", "position": [2.01, 0, 0], "yaw_deg": 3})"),
        "/objects/1");
    // A box under a table is not inside it: the table is legs and a top, not a solid block.
    const std::filesystem::path under = write(
        "under.json", scene_with(R"({"builtin": "four_leg_table", "position": [3, 0, 0]},
                                    {"builtin": "box", "params": {"length": 0.3, "width": 0.3, "height": 0.3}, "position": [3, 0, 0]})"));
    EXPECT_EQ(load_scene(under).world.size(), 2u);
}

TEST_F(SceneFile, RejectsASensorInsideAnObject) {
    const std::string message = error_of<std::invalid_argument>(
        scene_with(R"({"builtin": "shelf", "position": [3, 0, 0]}, {"builtin": "box", "params": {"length": 1, "width": 1, "height": 1.5}, "position": [0.1, 0, 0.5]})"),
        "/sensor/position");
    EXPECT_NE(message.find("/objects/1 (box)"), std::string::npos) << message;
    // Between a shelf's boards is air: a sensor there is not inside the shelf.
    const std::filesystem::path shelf = write("shelf.json", scene_with(R"({"builtin": "shelf", "params": {"height": 2}, "position": [0, 0, 0]})"));
    EXPECT_EQ(load_scene(shelf).world.size(), 1u);
}

TEST_F(SceneFile, RejectsUnreadableFiles) {
    error_of<IoError>("{\"sensor\": ", "");
    EXPECT_THROW(load_scene(dir_ / "absent.json"), IoError);
}

// 1e400 escaped as json::out_of_range, naming no file; 100,000 levels of nesting overflowed the
// stack; a FIFO hung in open().
TEST_F(SceneFile, RefusesHostileJsonNamingTheFile) {
    EXPECT_NE(error_of<IoError>(std::string("{") + kSensor + R"(, "floor": 1e400, "objects": []})", "")
                  .find("not valid JSON"),
              std::string::npos);
    EXPECT_NE(error_of<IoError>(std::string(100000, '[') + std::string(100000, ']'), "").find("JSON nests deeper than 64"),
              std::string::npos);
    const std::filesystem::path fifo = dir_ / "fifo.json";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    try {
        load_scene(fifo);
        ADD_FAILURE() << "a FIFO was read";
    } catch (const IoError& error) {
        EXPECT_EQ(std::string(error.what()), fifo.string() + ": not a regular file (a FIFO)");
    }
}

// 3,000 boxes ran for minutes (300 took 20 s): each object costs a scan of its own.
TEST_F(SceneFile, RefusesMoreObjectsThanTheLimit) {
    std::string objects;
    for (std::size_t i = 0; i <= kMaxSceneObjects; ++i)
        objects += std::string(i ? ", " : "") + R"({"builtin": "box", "position": [)" + std::to_string(2 + i) + ", 0, 0]}";
    EXPECT_NE(error_of<std::invalid_argument>(scene_with(objects), "/objects")
                  .find(std::to_string(kMaxSceneObjects + 1) + " objects, more than the limit of " +
                        std::to_string(kMaxSceneObjects)),
              std::string::npos);
}

TEST(WindingNumber, IsOneInsideAClosedBoxAndZeroOutside) {
    const TriangleMesh box = make_builtin("box", {{"length", 1}, {"width", 1}, {"height", 1}});
    EXPECT_NEAR(winding_number(box, {0, 0, 0.5f}), 1.0, 1e-9);
    EXPECT_NEAR(winding_number(box, {0.45f, -0.45f, 0.95f}), 1.0, 1e-9);
    EXPECT_NEAR(winding_number(box, {0.55f, 0, 0.5f}), 0.0, 1e-9);
    EXPECT_NEAR(winding_number(box, {0, 0, 2}), 0.0, 1e-9);
}

TEST(GroundTruth, CountsEachObjectsPointsAndWhatItShowsAlone) {
    // A wall 3 m ahead and a box right behind it: the box is hidden, the wall is seen.
    Scene scene;
    scene.sensor.step_deg = 0.5f;
    scene.sensor.tilt_step_deg = 1.0f;
    SceneObject wall{BuiltinSource{"wall", {{"width", 3}, {"height", 2.2}}}, ObjectClass::other, {3, 0, 0}, 0};
    SceneObject box{BuiltinSource{"box", {}}, ObjectClass::other, {3.6f, 0, 0}, 0};
    SceneObject chair{BuiltinSource{"office_chair", {}}, ObjectClass::chair, {1.4f, 1.4f, 0}, 30};
    scene.objects = {wall, box, chair};
    const LoadedScene loaded{scene, build_world(scene, "test scene")};
    const Scan result = scan(ScanWorld(loaded.world, scene.floor), scene.sensor);
    const std::vector<ObjectVisibility> visibility = object_visibility(loaded.world, scene.floor, result, scene.sensor);
    ASSERT_EQ(visibility.size(), 3u);
    EXPECT_GT(visibility[0].points, 1000u);
    EXPECT_EQ(visibility[1].points, 0u);
    EXPECT_GT(visibility[1].points_alone, 100u);
    EXPECT_GT(visibility[2].points, 200u);
    EXPECT_EQ(visibility[2].points, visibility[2].points_alone);  // nothing between it and the sensor

    const nlohmann::json truth = ground_truth_json(loaded, result, visibility);
    std::map<std::uint32_t, std::size_t> counted;
    for (std::uint32_t label : result.cloud.label) ++counted[label];
    EXPECT_EQ(truth["points"], result.cloud.size());
    EXPECT_EQ(truth["floor_points"], counted[0]);
    ASSERT_EQ(truth["objects"].size(), 3u);
    for (const nlohmann::json& object : truth["objects"])
        EXPECT_EQ(object["points"], counted[object["id"].get<std::uint32_t>()]) << object.dump();
    EXPECT_EQ(truth["objects"][1]["visible_fraction"], 0.0);
    EXPECT_EQ(truth["objects"][2]["class"], "chair");
    EXPECT_EQ(truth["objects"][2]["type"], "office_chair");
    EXPECT_EQ(truth["objects"][2]["yaw_deg"], 30.0);
    EXPECT_EQ(truth["viewpoint"]["origin"], nlohmann::json::array({0.0, 0.0, 1.5}));
}

}  // namespace
}  // namespace vpod::scanner
