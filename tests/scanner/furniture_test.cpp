#include "vpod/scanner/furniture.hpp"

#include "vpod/scanner/mesh_ops.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vpod::scanner {
namespace {

Eigen::Vector3d corner(const TriangleMesh& mesh, Eigen::Index t, int k) {
    return mesh.vertices.col(mesh.triangles(k, t)).cast<double>();
}

// Divergence theorem: positive for a closed surface whose normals face outwards.
double signed_volume(const TriangleMesh& mesh, const std::vector<Eigen::Index>& triangles) {
    double volume = 0;
    for (const Eigen::Index t : triangles) {
        volume += corner(mesh, t, 0).dot(corner(mesh, t, 1).cross(corner(mesh, t, 2))) / 6;
    }
    return volume;
}

std::vector<Eigen::Index> all_triangles(const TriangleMesh& mesh) {
    std::vector<Eigen::Index> out(static_cast<std::size_t>(mesh.triangles.cols()));
    std::iota(out.begin(), out.end(), Eigen::Index{0});
    return out;
}

// Triangles grouped into connected parts (sharing a vertex), each part one closed solid.
std::vector<std::vector<Eigen::Index>> parts(const TriangleMesh& mesh) {
    std::vector<std::uint32_t> parent(mesh.vertex_count());
    std::iota(parent.begin(), parent.end(), 0u);
    auto root = [&](std::uint32_t v) {
        while (parent[v] != v) v = parent[v] = parent[parent[v]];
        return v;
    };
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) {
        parent[root(mesh.triangles(1, t))] = root(mesh.triangles(0, t));
        parent[root(mesh.triangles(2, t))] = root(mesh.triangles(0, t));
    }
    std::map<std::uint32_t, std::vector<Eigen::Index>> groups;
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) groups[root(mesh.triangles(0, t))].push_back(t);
    std::vector<std::vector<Eigen::Index>> out;
    for (auto& [r, triangles] : groups) out.push_back(std::move(triangles));
    return out;
}

// Closed and consistently oriented: every directed edge occurs once and its reverse once, so
// every edge is shared by exactly two triangles that traverse it in opposite directions.
::testing::AssertionResult watertight(const TriangleMesh& mesh) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) {
        for (int k = 0; k < 3; ++k) ++directed[{mesh.triangles(k, t), mesh.triangles((k + 1) % 3, t)}];
    }
    for (const auto& [edge, count] : directed) {
        const auto reverse = directed.find({edge.second, edge.first});
        if (count != 1 || reverse == directed.end() || reverse->second != 1) {
            return ::testing::AssertionFailure() << "edge " << edge.first << "-" << edge.second << " used " << count
                                                 << " times, reverse "
                                                 << (reverse == directed.end() ? 0 : reverse->second);
        }
    }
    return ::testing::AssertionSuccess();
}

double smallest_area(const TriangleMesh& mesh) {
    double smallest = std::numeric_limits<double>::infinity();
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) {
        const Eigen::Vector3d a = corner(mesh, t, 0);
        smallest = std::min(smallest, 0.5 * (corner(mesh, t, 1) - a).cross(corner(mesh, t, 2) - a).norm());
    }
    return smallest;
}

// Distances along the ray to every triangle it crosses (Moeller-Trumbore), nearest first.
std::vector<double> ray_hits(const TriangleMesh& mesh, const Eigen::Vector3d& origin,
                             const Eigen::Vector3d& direction) {
    std::vector<double> hits;
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) {
        const Eigen::Vector3d a = corner(mesh, t, 0), e1 = corner(mesh, t, 1) - a, e2 = corner(mesh, t, 2) - a;
        const Eigen::Vector3d p = direction.cross(e2);
        const double det = e1.dot(p);
        if (std::abs(det) < 1e-15) continue;
        const Eigen::Vector3d s = origin - a;
        const double u = s.dot(p) / det;
        const Eigen::Vector3d q = s.cross(e1);
        const double v = direction.dot(q) / det;
        const double distance = e2.dot(q) / det;
        if (u >= 0 && v >= 0 && u + v <= 1 && distance > 0) hits.push_back(distance);
    }
    std::sort(hits.begin(), hits.end());
    return hits;
}

// Height of the first surface met by a ray dropped from 5 m at (x, y); NaN if it misses.
double drop_height(const TriangleMesh& mesh, double x, double y) {
    const auto hits = ray_hits(mesh, {x, y, 5}, -Eigen::Vector3d::UnitZ());
    return hits.empty() ? std::numeric_limits<double>::quiet_NaN() : 5 - hits.front();
}

Eigen::Vector3f size(const TriangleMesh& mesh) { return mesh_bounds(mesh).sizes(); }

constexpr float kTol = 1e-5f;

void expect_size(const TriangleMesh& mesh, float x, float y, float z) {
    const Eigen::Vector3f s = size(mesh);
    EXPECT_NEAR(s.x(), x, kTol);
    EXPECT_NEAR(s.y(), y, kTol);
    EXPECT_NEAR(s.z(), z, kTol);
}

std::string thrown_message(const std::function<void()>& call) {
    try {
        call();
    } catch (const std::invalid_argument& error) {
        return error.what();
    }
    return "(nothing thrown)";
}

const std::vector<std::string> kAllTypes{"office_chair", "four_leg_chair", "stool", "armchair", "four_leg_table",
                                         "desk", "round_table", "wall", "box", "board", "shelf", "person",
                                         "waste_bin", "plant_pot"};

TEST(Furniture, EveryRequiredTypeExistsOnceWithItsClass) {
    std::set<std::string> names;
    for (const BuiltinType& type : builtin_types()) EXPECT_TRUE(names.insert(type.name).second) << type.name;
    EXPECT_EQ(names, std::set<std::string>(kAllTypes.begin(), kAllTypes.end()));
    const std::set<std::string> chairs{"office_chair", "four_leg_chair", "stool", "armchair"};
    const std::set<std::string> tables{"four_leg_table", "desk", "round_table"};
    for (const std::string& name : kAllTypes) {
        const BuiltinType* type = find_builtin(name);
        ASSERT_NE(type, nullptr) << name;
        const ObjectClass expected =
            chairs.count(name) ? ObjectClass::chair : tables.count(name) ? ObjectClass::table : ObjectClass::other;
        EXPECT_EQ(type->object_class, expected) << name;
        EXPECT_FALSE(type->description.empty()) << name;
        for (const ParamSpec& param : type->params) {
            EXPECT_LE(param.min, param.default_value) << name << "." << param.name;
            EXPECT_LE(param.default_value, param.max) << name << "." << param.name;
            EXPECT_FALSE(param.description.empty()) << name << "." << param.name;
        }
    }
    EXPECT_EQ(find_builtin("sofa"), nullptr);
}

TEST(Furniture, WatertightCheckCatchesHolesAndFlips) {
    const TriangleMesh box = make_builtin("box");
    ASSERT_TRUE(watertight(box));
    TriangleMesh flipped = box;
    std::swap(flipped.triangles(1, 3), flipped.triangles(2, 3));
    EXPECT_FALSE(watertight(flipped));
    TriangleMesh holed = box;
    holed.triangles = box.triangles.leftCols(11);
    EXPECT_FALSE(watertight(holed));
}

TEST(Furniture, ClassNamesRoundTrip) {
    for (const ObjectClass c : {ObjectClass::chair, ObjectClass::table, ObjectClass::other}) {
        EXPECT_EQ(parse_object_class(class_name(c)), c);
    }
    EXPECT_EQ(class_name(ObjectClass::chair), "chair");
    EXPECT_EQ(class_name(ObjectClass::table), "table");
    EXPECT_EQ(class_name(ObjectClass::other), "other");
    EXPECT_FALSE(parse_object_class("Chair"));
    EXPECT_FALSE(parse_object_class(""));
}

// Every type, at its defaults and at seeded random parameters: a union of closed, outward
// solids without slivers, standing on z = 0 with its footprint centred on the origin.
class EveryType : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryType, IsClosedOutwardAndInItsFrame) {
    std::vector<BuiltinParams> variants{{}};
    for (std::uint64_t seed = 1; seed <= 12; ++seed) variants.push_back(random_params(GetParam(), seed));
    for (const BuiltinParams& params : variants) {
        const TriangleMesh mesh = make_builtin(GetParam(), params);
        ASSERT_GT(mesh.triangle_count(), 0u);
        ASSERT_TRUE(mesh.vertices.allFinite());
        ASSERT_LT(mesh.triangles.maxCoeff(), mesh.vertex_count());
        EXPECT_TRUE(watertight(mesh));
        EXPECT_GT(smallest_area(mesh), 1e-7);
        for (const auto& part : parts(mesh)) EXPECT_GT(signed_volume(mesh, part), 0);
        const Eigen::AlignedBox3f box = mesh_bounds(mesh);
        EXPECT_NEAR(box.min().z(), 0, kTol);
        EXPECT_NEAR(box.center().x(), 0, kTol);
        EXPECT_NEAR(box.center().y(), 0, kTol);
        EXPECT_LT(box.sizes().maxCoeff(), 12.5f);
    }
}

TEST_P(EveryType, RandomParamsAreCompleteInRangeAndSeeded) {
    const BuiltinType& type = *find_builtin(GetParam());
    const BuiltinParams params = random_params(GetParam(), 7);
    ASSERT_EQ(params.size(), type.params.size());
    for (const ParamSpec& spec : type.params) {
        ASSERT_TRUE(params.count(spec.name)) << spec.name;
        EXPECT_GE(params.at(spec.name), spec.min) << spec.name;
        EXPECT_LE(params.at(spec.name), spec.max) << spec.name;
    }
    EXPECT_EQ(random_params(GetParam(), 7), params);
    int differing = 0;
    for (std::uint64_t seed = 8; seed < 18; ++seed) differing += random_params(GetParam(), seed) != params;
    EXPECT_GE(differing, 9);
    const TriangleMesh a = make_builtin(GetParam(), params), b = make_builtin(GetParam(), params);
    EXPECT_EQ(a.vertices, b.vertices);
    EXPECT_EQ(a.triangles, b.triangles);
}

TEST_P(EveryType, OutOfRangeValuesNameTypeAndParameter) {
    for (const ParamSpec& spec : find_builtin(GetParam())->params) {
        for (const double bad : {spec.max + 0.5, spec.min - 0.5, std::numeric_limits<double>::quiet_NaN()}) {
            const std::string message = thrown_message([&] { make_builtin(GetParam(), {{spec.name, bad}}); });
            EXPECT_NE(message.find(GetParam()), std::string::npos) << message;
            EXPECT_NE(message.find("'" + spec.name + "'"), std::string::npos) << message;
        }
        EXPECT_NO_THROW(make_builtin(GetParam(), {{spec.name, spec.min}}));
        EXPECT_NO_THROW(make_builtin(GetParam(), {{spec.name, spec.max}}));
    }
}

INSTANTIATE_TEST_SUITE_P(Furniture, EveryType, ::testing::ValuesIn(kAllTypes),
                         [](const ::testing::TestParamInfo<std::string>& type) { return type.param; });

TEST(Furniture, UnknownTypeAndParameterAreNamed) {
    std::string message = thrown_message([] { make_builtin("sofa"); });
    EXPECT_NE(message.find("'sofa'"), std::string::npos) << message;
    EXPECT_NE(message.find("office_chair"), std::string::npos) << message;  // lists the known types
    message = thrown_message([] { random_params("sofa", 1); });
    EXPECT_NE(message.find("'sofa'"), std::string::npos) << message;
    message = thrown_message([] { make_builtin("desk", {{"legs", 4}}); });
    EXPECT_NE(message.find("desk"), std::string::npos) << message;
    EXPECT_NE(message.find("'legs'"), std::string::npos) << message;
    EXPECT_NE(message.find("height"), std::string::npos) << message;  // lists the parameters
}

TEST(Furniture, SwitchesAndCountsMustBeWhole) {
    std::string message = thrown_message([] { make_builtin("office_chair", {{"armrests", 0.5}}); });
    EXPECT_NE(message.find("'armrests'"), std::string::npos) << message;
    message = thrown_message([] { make_builtin("shelf", {{"boards", 3.5}}); });
    EXPECT_NE(message.find("'boards'"), std::string::npos) << message;
    for (std::uint64_t seed = 0; seed < 20; ++seed) {
        const double boards = random_params("shelf", seed).at("boards");
        EXPECT_EQ(boards, std::round(boards));
    }
}

TEST(Furniture, OfficeChairSeatAndBackHeights) {
    const TriangleMesh chair = make_builtin("office_chair", {{"seat_height", 0.48}, {"back_height", 0.6}});
    EXPECT_NEAR(drop_height(chair, 0, 0), 0.48, kTol);
    EXPECT_NEAR(mesh_bounds(chair).max().z(), 0.48 + 0.6, kTol);
    EXPECT_NEAR(mesh_bounds(chair).min().z(), 0, kTol);  // the casters touch the floor
}

TEST(Furniture, OfficeChairArmrestsWidenIt) {
    const TriangleMesh with = make_builtin("office_chair", {{"armrests", 1}, {"seat_width", 0.5}, {"base_radius", 0.26}});
    const TriangleMesh without = make_builtin("office_chair", {{"armrests", 0}, {"seat_width", 0.5}, {"base_radius", 0.26}});
    EXPECT_NEAR(size(with).y(), 0.5 + 2 * 0.055, kTol);
    // Without armrests the widest part is the five-star base: legs at 72 deg steps from +x,
    // each ending in a 25 mm caster.
    EXPECT_NEAR(size(without).y(), 2 * (0.26 * std::sin(0.4 * std::acos(-1.0)) + 0.025), 1e-4);
    EXPECT_GT(with.triangle_count(), without.triangle_count());
}

TEST(Furniture, FourLegChairSeatWidthAndHeights) {
    const TriangleMesh chair =
        make_builtin("four_leg_chair", {{"seat_height", 0.45}, {"seat_width", 0.42}, {"back_height", 0.4}, {"back_tilt_deg", 0}});
    EXPECT_NEAR(drop_height(chair, 0, 0), 0.45, kTol);
    expect_size(chair, 0.44f, 0.42f, 0.85f);
    // Tilting the back moves the top of the rear posts backwards: the footprint grows along x.
    const double tilt = 10 * std::acos(-1.0) / 180;
    const TriangleMesh tilted = make_builtin("four_leg_chair", {{"back_tilt_deg", 10}});
    EXPECT_NEAR(size(tilted).x(), 0.44 + 0.42 * std::tan(tilt) - 0.035 * (1 - std::cos(tilt)), 1e-5);
    EXPECT_NEAR(size(tilted).y(), 0.44, kTol);
    EXPECT_NEAR(size(tilted).z(), 0.46 + 0.42, kTol);
}

TEST(Furniture, StoolSeatHeightAndLegsStandOnTheFloor) {
    const TriangleMesh stool = make_builtin("stool", {{"seat_height", 0.7}, {"seat_diameter", 0.36}, {"splay_deg", 0}});
    EXPECT_NEAR(drop_height(stool, 0, 0), 0.7, kTol);
    EXPECT_NEAR(size(stool).y(), 0.36, kTol);
    // Four straight 30 mm legs at 0.7 of the seat radius on the x and y axes: a ray along x at
    // 0.3 m crosses the two legs on the x axis, both faces each.
    const double leg = 0.7 * 0.18;
    const auto hits = ray_hits(stool, {-1, 0, 0.3}, Eigen::Vector3d::UnitX());
    ASSERT_EQ(hits.size(), 4u);
    const std::vector<double> expected{1 - leg - 0.015, 1 - leg + 0.015, 1 + leg - 0.015, 1 + leg + 0.015};
    for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(hits[i], expected[i], kTol);
    // Splayed legs stand further out on the floor than under the seat.
    const TriangleMesh splayed = make_builtin("stool", {{"seat_height", 0.7}, {"seat_diameter", 0.36}, {"seat_thickness", 0.04}, {"splay_deg", 10}});
    const double foot = leg + 0.66 * std::tan(10 * std::acos(-1.0) / 180) + 0.015;
    EXPECT_NEAR(mesh_bounds(splayed).max().x(), foot, 1e-5);
}

TEST(Furniture, ArmchairOverallSizeAndSeat) {
    const TriangleMesh chair =
        make_builtin("armchair", {{"width", 0.9}, {"depth", 0.8}, {"height", 0.85}, {"seat_height", 0.44}});
    expect_size(chair, 0.8f, 0.9f, 0.85f);
    EXPECT_NEAR(drop_height(chair, 0.1, 0), 0.44, kTol);
    EXPECT_NEAR(drop_height(chair, 0.1, 0.44), 0.62, kTol);  // on an arm
}

TEST(Furniture, TablesMatchTheirParameters) {
    const TriangleMesh table = make_builtin("four_leg_table", {{"height", 0.76}, {"length", 1.6}, {"width", 0.9}});
    expect_size(table, 0.9f, 1.6f, 0.76f);
    EXPECT_NEAR(drop_height(table, 0.2, -0.3), 0.76, kTol);
    const TriangleMesh desk = make_builtin("desk");
    expect_size(desk, 0.70f, 1.40f, 0.74f);
    EXPECT_NEAR(drop_height(desk, 0, 0), 0.74, kTol);
    const TriangleMesh round = make_builtin("round_table", {{"diameter", 1.0}, {"height", 0.72}});
    expect_size(round, 1.0f, 1.0f, 0.72f);
    EXPECT_NEAR(drop_height(round, 0.3, 0.3), 0.72, kTol);
    // Between the legs under the top of a four-legged table there is only floor.
    EXPECT_TRUE(ray_hits(table, {0.2, -0.3, 0.5}, -Eigen::Vector3d::UnitZ()).empty());
}

TEST(Furniture, TableLegsStandInsetFromTheCorners) {
    const TriangleMesh table = make_builtin("four_leg_table", {{"length", 1.2}, {"width", 0.8}, {"leg_inset", 0.1},
                                                               {"leg_size", 0.06}, {"apron", 0}});
    // A ray starting inside a leg, 0.1 m in from the corner, leaves through its foot on the floor.
    const auto leg = ray_hits(table, {0.4 - 0.1 - 0.03, 0.6 - 0.1 - 0.03, 0.5}, -Eigen::Vector3d::UnitZ());
    ASSERT_EQ(leg.size(), 1u);
    EXPECT_NEAR(0.5 - leg[0], 0.0, kTol);
    EXPECT_TRUE(ray_hits(table, {0.4 - 0.05, 0.6 - 0.05, 0.5}, -Eigen::Vector3d::UnitZ()).empty());
}

TEST(Furniture, WallDoorIsARealOpening) {
    const BuiltinParams params{{"width", 3}, {"height", 2.5}, {"thickness", 0.1}, {"door", 1},
                               {"door_width", 0.9}, {"door_height", 2.0}, {"door_position", 0.5}};
    const TriangleMesh wall = make_builtin("wall", params);
    expect_size(wall, 0.1f, 3.0f, 2.5f);
    const double centre = 0.5 * (1.5 - 0.1 - 0.45);
    EXPECT_TRUE(ray_hits(wall, {-2, centre, 1.0}, Eigen::Vector3d::UnitX()).empty());
    EXPECT_TRUE(ray_hits(wall, {-2, centre + 0.44, 1.99}, Eigen::Vector3d::UnitX()).empty());
    EXPECT_EQ(ray_hits(wall, {-2, centre, 2.1}, Eigen::Vector3d::UnitX()).size(), 2u);  // lintel
    EXPECT_EQ(ray_hits(wall, {-2, centre + 0.5, 1.0}, Eigen::Vector3d::UnitX()).size(), 2u);
    const auto solid = ray_hits(make_builtin("wall", {{"thickness", 0.1}}), {-2, 0, 1.0}, Eigen::Vector3d::UnitX());
    ASSERT_EQ(solid.size(), 2u);
    EXPECT_NEAR(solid[0], 2 - 0.05, kTol);
    EXPECT_NEAR(signed_volume(wall, all_triangles(wall)), 3 * 2.5 * 0.1 - 0.9 * 2.0 * 0.1, 1e-5);
}

TEST(Furniture, BoxAndBoardSizes) {
    const TriangleMesh box = make_builtin("box", {{"length", 0.6}, {"width", 0.3}, {"height", 0.2}});
    expect_size(box, 0.6f, 0.3f, 0.2f);
    EXPECT_EQ(box.triangle_count(), 12u);
    EXPECT_NEAR(signed_volume(box, all_triangles(box)), 0.6 * 0.3 * 0.2, 1e-6);
    expect_size(make_builtin("board", {{"width", 0.45}, {"height", 0.5}, {"thickness", 0.02}}), 0.02f, 0.45f, 0.5f);
    const double lean = 15 * std::acos(-1.0) / 180;
    const TriangleMesh leaning = make_builtin("board", {{"height", 0.5}, {"thickness", 0.02}, {"lean_deg", 15}});
    EXPECT_NEAR(size(leaning).z(), 0.5 * std::cos(lean) + 0.02 * std::sin(lean), kTol);
}

TEST(Furniture, ShelfHasItsBoards) {
    const TriangleMesh shelf = make_builtin("shelf", {{"width", 0.8}, {"depth", 0.3}, {"height", 1.5}, {"boards", 5}});
    expect_size(shelf, 0.3f, 0.8f, 1.5f);
    EXPECT_EQ(ray_hits(shelf, {0, 0, 3}, -Eigen::Vector3d::UnitZ()).size(), 2u * 5u);  // top and underside of each
    EXPECT_NEAR(drop_height(shelf, 0, 0), 1.5, kTol);
}

TEST(Furniture, PersonHeightAndShoulders) {
    const TriangleMesh person = make_builtin("person", {{"height", 1.8}, {"shoulder_width", 0.46}});
    EXPECT_NEAR(size(person).z(), 1.8, kTol);
    EXPECT_NEAR(size(person).y(), 0.46, kTol);
    // Feet reach 0.20 m forward and the torso 0.12 m back, so the head sits 0.04 m behind the
    // footprint centre.
    EXPECT_NEAR(drop_height(person, -0.04 + 0.001, 0), 1.8, 1e-3);
}

TEST(Furniture, WasteBinIsHollow) {
    const TriangleMesh bin = make_builtin("waste_bin", {{"height", 0.4}, {"top_diameter", 0.3}, {"wall_thickness", 0.01}});
    EXPECT_NEAR(size(bin).z(), 0.4, kTol);
    EXPECT_NEAR(size(bin).x(), 0.3, kTol);
    EXPECT_NEAR(drop_height(bin, 0, 0), 0.01, kTol);  // the inside floor, not a lid
}

TEST(Furniture, PlantPotHeight) {
    const TriangleMesh plant = make_builtin("plant_pot", {{"pot_height", 0.3}, {"plant_height", 0.7}, {"foliage_diameter", 0.6}});
    EXPECT_NEAR(size(plant).z(), 1.0, kTol);
    EXPECT_NEAR(size(plant).x(), 0.6, kTol);
    EXPECT_NEAR(drop_height(plant, 0.001, 0), 1.0, 1e-4);
}

}  // namespace
}  // namespace vpod::scanner
