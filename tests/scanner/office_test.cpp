#include "vpod/scanner/office.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

namespace vpod::scanner {
namespace {

std::string type_of(const SceneObject& object) { return std::get<BuiltinSource>(object.source).type; }

TEST(RandomOffice, IsTheSameSceneForASeed) {
    const nlohmann::json first = scene_to_json(random_office(11));
    {
        const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
        EXPECT_EQ(scene_to_json(random_office(11)), first);
    }
    EXPECT_NE(scene_to_json(random_office(12)), first);
    EXPECT_NE(office_scene_seed(5, 0), office_scene_seed(5, 1));
    EXPECT_NE(office_scene_seed(5, 1), office_scene_seed(6, 1));
}

TEST(RandomOffice, HasWallsWithADoorFurnitureAndClutterInsideTheRoom) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        const Scene scene = random_office(seed);
        const std::vector<LabeledMesh> world = build_world(scene, "office");  // passes the scene checks
        int walls = 0, doors = 0, chairs = 0, tables = 0, clutter = 0;
        std::set<std::string> chair_types;
        Eigen::AlignedBox3f room;
        for (std::size_t i = 0; i < scene.objects.size(); ++i) {
            const SceneObject& object = scene.objects[i];
            const BuiltinSource& source = std::get<BuiltinSource>(object.source);
            if (source.type == "wall") {
                ++walls;
                doors += source.params.at("door") == 1.0;
                room.extend(mesh_bounds(world[i].mesh));
                continue;
            }
            EXPECT_NE(source.type, "four_leg_chair");  // the reference types never appear
            EXPECT_NE(source.type, "four_leg_table");
            if (object.object_class == ObjectClass::chair) ++chairs, chair_types.insert(source.type);
            else if (object.object_class == ObjectClass::table) ++tables;
            else ++clutter;
        }
        EXPECT_EQ(walls, 4) << seed;
        EXPECT_EQ(doors, 1) << seed;
        EXPECT_GE(chairs, 1);
        EXPECT_LE(chairs, 4);
        EXPECT_EQ(chair_types.size(), static_cast<std::size_t>(std::min(chairs, 3))) << seed;
        EXPECT_GE(tables, 1);
        EXPECT_LE(tables, 2);
        EXPECT_GE(clutter, 1);
        EXPECT_LE(clutter, 6);
        for (std::size_t i = 4; i < world.size(); ++i) EXPECT_TRUE(room.contains(mesh_bounds(world[i].mesh))) << seed << " " << i;
    }
}

/// An oracle independent of the generator's voxels: no vertex of one object lies inside
/// another object's solid.
TEST(RandomOffice, ObjectsDoNotInterpenetrate) {
    for (std::uint64_t seed : {4u, 5u}) {
        const Scene scene = random_office(seed);
        const std::vector<LabeledMesh> world = build_world(scene, "office");
        for (std::size_t a = 0; a < world.size(); ++a)
            for (std::size_t b = 0; b < world.size(); ++b) {
                if (a == b) continue;
                const Eigen::AlignedBox3f box = mesh_bounds(world[b].mesh);
                const Eigen::Matrix3Xf& vertices = world[a].mesh.vertices;
                for (Eigen::Index v = 0; v < vertices.cols(); ++v) {
                    const Eigen::Vector3f p = vertices.col(v);
                    if (!box.contains(p)) continue;
                    ASSERT_LT(winding_number(world[b].mesh, p), 0.5)
                        << "seed " << seed << ": a vertex of " << type_of(scene.objects[a]) << " is inside " << type_of(scene.objects[b]);
                }
            }
    }
}

TEST(RandomOffice, HidesMoreThanHalfOfSomeFurnitureAndPushesChairsUnderTables) {
    int pushed_under = 0;
    for (std::uint64_t seed : {6u, 7u, 8u}) {
        const Scene scene = random_office(seed);
        const std::vector<LabeledMesh> world = build_world(scene, "office");
        const Scan full = scan(ScanWorld(world, scene.floor), scene.sensor);
        const std::vector<ObjectVisibility> visibility = object_visibility(world, scene.floor, full, scene.sensor);
        double least = 1;
        for (std::size_t i = 0; i < world.size(); ++i) {
            if (scene.objects[i].object_class == ObjectClass::other || visibility[i].points_alone < 200) continue;
            least = std::min(least, static_cast<double>(visibility[i].points) / static_cast<double>(visibility[i].points_alone));
        }
        EXPECT_LE(least, 0.5) << "seed " << seed;
        // Under: the chair's footprint reaches into the table's, below the top.
        for (std::size_t c = 0; c < world.size(); ++c)
            for (std::size_t t = 0; t < world.size(); ++t) {
                if (scene.objects[c].object_class != ObjectClass::chair || scene.objects[t].object_class != ObjectClass::table) continue;
                const Eigen::AlignedBox3f chair = mesh_bounds(world[c].mesh), table = mesh_bounds(world[t].mesh);
                const Eigen::AlignedBox2f a(chair.min().head<2>(), chair.max().head<2>()), b(table.min().head<2>(), table.max().head<2>());
                pushed_under += a.intersection(b).sizes().minCoeff() > 0.1f;
            }
    }
    EXPECT_GE(pushed_under, 1);
}

TEST(RandomOffice, RefusesUnknownTypes) {
    OfficeConfig config;
    config.chair_types = {"sofa"};
    EXPECT_THROW(random_office(1, config), std::invalid_argument);
    config.chair_types.clear();
    EXPECT_THROW(random_office(1, config), std::invalid_argument);
}

nlohmann::json read_json(const std::filesystem::path& path) {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
}

TEST(ShippedScenes, ReferenceObjectsAndOffice30Load) {
    const std::filesystem::path data = VPOD_DATA_DIR;
    const SceneObject chair = parse_object_spec(read_json(data / "reference/chair.json"), data / "reference/chair.json");
    const SceneObject table = parse_object_spec(read_json(data / "reference/table.json"), data / "reference/table.json");
    EXPECT_EQ(type_of(chair), "four_leg_chair");
    EXPECT_EQ(chair.object_class, ObjectClass::chair);
    EXPECT_EQ(type_of(table), "four_leg_table");
    EXPECT_EQ(table.object_class, ObjectClass::table);

    int scenes = 0;
    for (int i = 1; i <= 30; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "office30/office_%02d.json", i);
        const LoadedScene loaded = load_scene(data / name);
        ++scenes;
        for (const SceneObject& object : loaded.scene.objects) {
            EXPECT_NE(type_of(object), "four_leg_chair") << name;
            EXPECT_NE(type_of(object), "four_leg_table") << name;
        }
    }
    EXPECT_EQ(scenes, 30);
}

}  // namespace
}  // namespace vpod::scanner
