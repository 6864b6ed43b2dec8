#include "vpod/scanner/mesh_ops.hpp"

#include "vpod/io/mesh.hpp"

#include "../support/box_surface.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod::scanner {
namespace {

const std::filesystem::path kMeshDir = std::filesystem::path(VPOD_DATA_DIR) / "meshes";

// Tetrahedron with its apex 2 m along `up` over a base triangle in the perpendicular plane.
TriangleMesh spike(const Eigen::Vector3f& up, const Eigen::Vector3f& u, const Eigen::Vector3f& v) {
    TriangleMesh mesh;
    mesh.vertices.resize(3, 4);
    mesh.vertices << Eigen::Vector3f::Zero(), u, v, 2 * up + 0.2f * (u + v);
    mesh.triangles.resize(3, 4);
    mesh.triangles << 0, 0, 0, 1, 2, 1, 3, 2, 1, 3, 2, 3;
    return mesh;
}

double signed_volume(const TriangleMesh& mesh) {
    double volume = 0;
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) {
        const Eigen::Vector3d a = mesh.vertices.col(mesh.triangles(0, t)).cast<double>();
        const Eigen::Vector3d b = mesh.vertices.col(mesh.triangles(1, t)).cast<double>();
        const Eigen::Vector3d c = mesh.vertices.col(mesh.triangles(2, t)).cast<double>();
        volume += a.dot(b.cross(c)) / 6;
    }
    return volume;
}

Eigen::Vector3d surface_centroid(const TriangleMesh& mesh) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double area = 0;
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) {
        const Eigen::Vector3d a = mesh.vertices.col(mesh.triangles(0, t)).cast<double>();
        const Eigen::Vector3d b = mesh.vertices.col(mesh.triangles(1, t)).cast<double>();
        const Eigen::Vector3d c = mesh.vertices.col(mesh.triangles(2, t)).cast<double>();
        const double w = 0.5 * (b - a).cross(c - a).norm();
        sum += w * (a + b + c) / 3;
        area += w;
    }
    return sum / area;
}

std::vector<float> sorted_heights(const TriangleMesh& mesh) {
    std::vector<float> z(mesh.vertices.row(2).begin(), mesh.vertices.row(2).end());
    std::sort(z.begin(), z.end());
    return z;
}

std::string thrown_message(const TriangleMesh& mesh, const MeshPlacement& placement) {
    try {
        place_mesh(mesh, placement);
    } catch (const std::invalid_argument& error) {
        return error.what();
    }
    return "(nothing thrown)";
}

struct AxisCase {
    UpAxis up;
    const char* text;
    Eigen::Vector3f direction;
    Eigen::Matrix3f z_to_axis;  // some proper rotation taking +z onto the axis
};

std::vector<AxisCase> axis_cases() {
    constexpr float kQuarter = std::numbers::pi_v<float> / 2;
    auto rotation = [](float angle, const Eigen::Vector3f& axis) {
        return Eigen::AngleAxisf(angle, axis).toRotationMatrix();
    };
    return {{UpAxis::x, "x", Eigen::Vector3f::UnitX(), rotation(kQuarter, Eigen::Vector3f::UnitY())},
            {UpAxis::y, "y", Eigen::Vector3f::UnitY(), rotation(-kQuarter, Eigen::Vector3f::UnitX())},
            {UpAxis::z, "z", Eigen::Vector3f::UnitZ(), Eigen::Matrix3f::Identity()},
            {UpAxis::neg_x, "-x", -Eigen::Vector3f::UnitX(), rotation(-kQuarter, Eigen::Vector3f::UnitY())},
            {UpAxis::neg_y, "-y", -Eigen::Vector3f::UnitY(), rotation(kQuarter, Eigen::Vector3f::UnitX())},
            {UpAxis::neg_z, "-z", -Eigen::Vector3f::UnitZ(), rotation(2 * kQuarter, Eigen::Vector3f::UnitX())}};
}

TEST(MeshOps, ParsesUpAxesAndOrigins) {
    for (const AxisCase& c : axis_cases()) EXPECT_EQ(parse_up_axis(c.text), c.up) << c.text;
    for (const char* bad : {"", "Y", "+y", "up", "xy"}) EXPECT_FALSE(parse_up_axis(bad)) << bad;
    EXPECT_EQ(parse_mesh_origin("base_center"), MeshOrigin::base_center);
    EXPECT_EQ(parse_mesh_origin("centroid"), MeshOrigin::centroid);
    EXPECT_EQ(parse_mesh_origin("keep"), MeshOrigin::keep);
    for (const char* bad : {"", "center", "base_centre", "Keep"}) EXPECT_FALSE(parse_mesh_origin(bad)) << bad;
}

TEST(MeshOps, EveryUpAxisEndsPointingUpWithWindingKept) {
    for (const AxisCase& c : axis_cases()) {
        const Eigen::Vector3f u = c.z_to_axis * Eigen::Vector3f::UnitX(), v = c.z_to_axis * Eigen::Vector3f::UnitY();
        ASSERT_TRUE((c.z_to_axis * Eigen::Vector3f::UnitZ()).isApprox(c.direction));
        const TriangleMesh mesh = spike(c.direction, u, v);
        const TriangleMesh placed = place_mesh(mesh, {.up = c.up, .origin = MeshOrigin::keep});
        EXPECT_NEAR(placed.vertices(2, 3), 2.0f, 1e-6f) << c.text;  // the apex is on top
        EXPECT_NEAR(placed.vertices.row(2).head(3).cwiseAbs().maxCoeff(), 0.0f, 1e-6f) << c.text;
        EXPECT_NEAR(signed_volume(placed), signed_volume(mesh), 1e-6) << c.text;  // no mirroring
    }
}

TEST(MeshOps, BaseCenterPutsTheFootprintOnTheOrigin) {
    const TriangleMesh placed = place_mesh(test::box_mesh({1, 2, 3}, {1.4f, 2.2f, 3.9f}), {});
    const Eigen::AlignedBox3f box = mesh_bounds(placed);
    EXPECT_TRUE(box.min().isApprox(Eigen::Vector3f(-0.2f, -0.1f, 0), 1e-5f)) << box.min().transpose();
    EXPECT_TRUE(box.max().isApprox(Eigen::Vector3f(0.2f, 0.1f, 0.9f), 1e-5f)) << box.max().transpose();
}

TEST(MeshOps, CentroidIsAreaWeighted) {
    // A unit cube (area 6) and a cube of side 2 (area 24): the surface centroid is pulled four
    // times harder towards the big one than the bounding-box centre would be.
    const std::vector<TriangleMesh> parts{test::box_mesh({0, 0, 0}, {1, 1, 1}), test::box_mesh({3, 0, 0}, {5, 2, 2})};
    const TriangleMesh placed = place_mesh(merged(parts), {.origin = MeshOrigin::centroid});
    const Eigen::Vector3f expected_shift(-(6 * 0.5f + 24 * 4.0f) / 30, -(6 * 0.5f + 24 * 1.0f) / 30,
                                         -(6 * 0.5f + 24 * 1.0f) / 30);
    EXPECT_TRUE(placed.vertices.col(0).isApprox(expected_shift, 1e-5f)) << placed.vertices.col(0).transpose();
    EXPECT_LT(surface_centroid(placed).norm(), 1e-5);
}

TEST(MeshOps, KeepOnlyRotatesAndScales) {
    const TriangleMesh mesh = test::box_mesh({1, 2, 3}, {2, 4, 6});
    const TriangleMesh kept = place_mesh(mesh, {.scale = 0.5, .origin = MeshOrigin::keep});
    EXPECT_TRUE(kept.vertices.isApprox(0.5f * mesh.vertices));
    EXPECT_EQ(kept.triangles, mesh.triangles);
    // y up: the point (0, 1, 0) of the file goes to (0, 0, 1).
    const TriangleMesh y_up = place_mesh(mesh, {.up = UpAxis::y, .origin = MeshOrigin::keep});
    EXPECT_NEAR(mesh_bounds(y_up).min().z(), 2, 1e-6);
    EXPECT_NEAR(mesh_bounds(y_up).max().z(), 4, 1e-6);
}

TEST(MeshOps, ScaleAndHeightAreUniform) {
    const TriangleMesh mesh = test::box_mesh({0, 0, 0}, {40, 50, 90});  // centimetres
    EXPECT_TRUE(mesh_bounds(place_mesh(mesh, {.scale = 0.01})).sizes().isApprox(Eigen::Vector3f(0.4f, 0.5f, 0.9f)));
    const Eigen::Vector3f sized = mesh_bounds(place_mesh(mesh, {.height_m = 0.45})).sizes();
    EXPECT_TRUE(sized.isApprox(Eigen::Vector3f(0.2f, 0.25f, 0.45f))) << sized.transpose();
    // height_m measures along the up axis the file declares.
    const Eigen::Vector3f y_up = mesh_bounds(place_mesh(mesh, {.up = UpAxis::y, .height_m = 1.0})).sizes();
    EXPECT_NEAR(y_up.z(), 1.0f, 1e-6f);
    EXPECT_NEAR(y_up.x(), 0.8f, 1e-6f);
    EXPECT_NEAR(y_up.y(), 1.8f, 1e-6f);
}

TEST(MeshOps, BadPlacementsAreRejectedWithTheirName) {
    const TriangleMesh mesh = test::box_mesh({0, 0, 0}, {1, 1, 1});
    EXPECT_NE(thrown_message(mesh, {.scale = 2, .height_m = 1}).find("exclude"), std::string::npos);
    for (const double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
        EXPECT_NE(thrown_message(mesh, {.scale = bad}).find("scale"), std::string::npos) << bad;
        EXPECT_NE(thrown_message(mesh, {.height_m = bad}).find("height_m"), std::string::npos) << bad;
    }
    TriangleMesh flat = test::box_mesh({0, 0, 0}, {1, 1, 0});
    EXPECT_NE(thrown_message(flat, {.height_m = 1}).find("zero height"), std::string::npos);
    EXPECT_NO_THROW(place_mesh(flat, {.up = UpAxis::x, .height_m = 1}));
    EXPECT_NE(thrown_message(TriangleMesh{}, {}).find("no vertices"), std::string::npos);
    flat.vertices(0, 0) = std::numeric_limits<float>::quiet_NaN();
    EXPECT_NE(thrown_message(flat, {}).find("non-finite"), std::string::npos);
}

TEST(MeshOps, ObjectPoseRotatesThenTranslates) {
    const Eigen::Isometry3f pose = object_pose({1, 2, 0.5f}, 90);
    EXPECT_TRUE((pose * Eigen::Vector3f(1, 0, 0)).isApprox(Eigen::Vector3f(1, 3, 0.5f)));
    EXPECT_TRUE((pose * Eigen::Vector3f(0, 0, 1)).isApprox(Eigen::Vector3f(1, 2, 1.5f)));
    const TriangleMesh moved = transformed(test::box_mesh({-1, -0.5f, 0}, {1, 0.5f, 1}), object_pose({3, 0, 0}, 90));
    const Eigen::AlignedBox3f box = mesh_bounds(moved);
    EXPECT_TRUE(box.min().isApprox(Eigen::Vector3f(2.5f, -1, 0), 1e-5f)) << box.min().transpose();
    EXPECT_TRUE(box.max().isApprox(Eigen::Vector3f(3.5f, 1, 1), 1e-5f)) << box.max().transpose();
    EXPECT_NEAR(signed_volume(moved), 2.0, 1e-5);
}

TEST(MeshOps, MergedKeepsOrderAndOffsetsIndices) {
    const std::vector<TriangleMesh> meshes{test::box_mesh({0, 0, 0}, {1, 1, 1}), TriangleMesh{}, test::box_mesh({5, 0, 0}, {6, 1, 1})};
    const TriangleMesh all = merged(meshes);
    ASSERT_EQ(all.vertex_count(), 16u);
    ASSERT_EQ(all.triangle_count(), 24u);
    EXPECT_EQ(all.triangles.leftCols(12), meshes[0].triangles);
    EXPECT_EQ(all.triangles.rightCols(12), (meshes[2].triangles.array() + 8u).matrix());
    EXPECT_EQ(all.vertices.rightCols(8), meshes[2].vertices);
    EXPECT_NEAR(signed_volume(all), 2.0, 1e-6);
    EXPECT_EQ(merged({}).vertex_count(), 0u);
    EXPECT_TRUE(mesh_bounds(TriangleMesh{}).isEmpty());
}

// The shipped chair is z up (see data/meshes/SOURCES.md). Turned to each other up axis the way
// an exporter would write it, placing it with that axis restores the upright chair.
TEST(MeshOps, RealChairComesBackUprightFromEveryUpAxis) {
    const TriangleMesh chair = read_mesh(kMeshDir / "aws_ChairA_01.obj");
    const TriangleMesh upright = place_mesh(chair, {});
    const Eigen::Vector3f size = mesh_bounds(upright).sizes();
    EXPECT_NEAR(size.x(), 0.437246f, 1e-5f);
    EXPECT_NEAR(size.y(), 0.473526f, 1e-5f);
    EXPECT_NEAR(size.z(), 0.913194f, 1e-5f);
    const std::vector<float> heights = sorted_heights(upright);
    for (const AxisCase& c : axis_cases()) {
        TriangleMesh exported = chair;
        exported.vertices = c.z_to_axis * chair.vertices;
        const TriangleMesh placed = place_mesh(exported, {.up = c.up});
        const Eigen::AlignedBox3f box = mesh_bounds(placed);
        EXPECT_NEAR(box.min().z(), 0, 1e-5f) << c.text;
        EXPECT_NEAR(box.center().x(), 0, 1e-5f) << c.text;
        EXPECT_NEAR(box.center().y(), 0, 1e-5f) << c.text;
        // Same vertical profile (not upside down), footprint at most turned about z.
        const std::vector<float> placed_heights = sorted_heights(placed);
        float worst = 0;
        for (std::size_t i = 0; i < heights.size(); ++i) worst = std::max(worst, std::abs(placed_heights[i] - heights[i]));
        EXPECT_LT(worst, 1e-5f) << c.text;
        const float short_side = std::min(box.sizes().x(), box.sizes().y());
        const float long_side = std::max(box.sizes().x(), box.sizes().y());
        EXPECT_NEAR(short_side, 0.437246f, 1e-5f) << c.text;
        EXPECT_NEAR(long_side, 0.473526f, 1e-5f) << c.text;
        EXPECT_NEAR(signed_volume(placed), signed_volume(upright), 1e-6) << c.text;
    }
}

TEST(MeshOps, RealTableScaledToAHeight) {
    const TriangleMesh table = read_mesh(kMeshDir / "aws_KitchenTable_01.obj");
    const float factor = 0.75f / 0.801357f;
    const Eigen::Vector3f size = mesh_bounds(place_mesh(table, {.height_m = 0.75})).sizes();
    EXPECT_NEAR(size.z(), 0.75f, 1e-5f);
    EXPECT_NEAR(size.x(), 0.70f * factor, 1e-5f);
    EXPECT_NEAR(size.y(), 1.80f * factor, 1e-5f);
    // Read as if its file were in centimetres and y up: 100 times larger, the 0.7 m side up.
    const Eigen::Vector3f centimetres = mesh_bounds(place_mesh(table, {.up = UpAxis::y, .scale = 100})).sizes();
    EXPECT_NEAR(centimetres.z(), 180.0f, 1e-3f);
    EXPECT_NEAR(centimetres.x(), 70.0f, 1e-3f);
    const TriangleMesh centred = place_mesh(table, {.origin = MeshOrigin::centroid});
    EXPECT_LT(surface_centroid(centred).norm(), 1e-5);
}

}  // namespace
}  // namespace vpod::scanner
