#include "vpod/scanner/acquire.hpp"

#include "vpod/scanner/furniture.hpp"
#include "vpod/scanner/mesh_ops.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

namespace vpod::scanner {
namespace {

// The paper claims 9 deg steps; the real elevations of its distances step by 6 deg.
TEST(AcquireGeometry, ThePapersDistancesGiveSixDegreeSteps) {
    const SensorModel sensor;  // 1.5 m high, as in the paper
    for (std::size_t k = 0; k < kPaperDistances.size(); ++k) {
        const double expected = 60.0 - 6.0 * static_cast<double>(k);
        EXPECT_NEAR(viewing_elevation_deg(sensor, kPaperDistances[k]), expected, 0.25) << kPaperDistances[k];
        EXPECT_NEAR(1.5 * std::tan((30.0 + 6.0 * static_cast<double>(k)) * std::numbers::pi / 180.0), kPaperDistances[k], 0.01);
        if (k == 0) continue;
        const double step = viewing_elevation_deg(sensor, kPaperDistances[k - 1]) - viewing_elevation_deg(sensor, kPaperDistances[k]);
        EXPECT_NEAR(step, 6.0, 0.25);
        EXPECT_GT(std::abs(step - 9.0), 2.5);
    }
}

/// The measured elevation of the line of sight to a thin pole's foot, from the lowest pole
/// points of a real scan: the scanner agrees with atan(h / d).
TEST(AcquireGeometry, ScansSeeThePoleFootAtTheStatedElevation) {
    const TriangleMesh pole = make_builtin("box", {{"length", 0.1}, {"width", 0.1}, {"height", 1.0}});
    AcquireConfig config;
    config.sensor.range_noise_sigma = 0;
    config.sensor.angular_jitter_deg = 0;
    config.sensor.dropout_probability = 0;
    config.sensor.mixed_pixel_probability = 0;
    config.sensor.tilt_step_deg = 0.1f;
    config.sensor.fov_deg = 20;
    config.rotations = 1;
    const std::vector<AcquiredView> views = acquire(pole, config);
    ASSERT_EQ(views.size(), 7u);
    for (const AcquiredView& view : views) {
        ASSERT_GT(view.cloud.size(), 0u);
        float lowest = 1e9f;
        Eigen::Vector3f foot = Eigen::Vector3f::Zero();
        for (Eigen::Index i = 0; i < view.cloud.points.cols(); ++i)
            if (view.cloud.points(2, i) < lowest) lowest = view.cloud.points(2, i), foot = view.cloud.points.col(i);
        EXPECT_LT(lowest, 0.03f);  // the scan reaches the pole's foot
        const Eigen::Vector3f sight = foot - config.sensor.position;
        const double measured = std::atan2(-sight.z(), sight.head<2>().norm()) * 180.0 / std::numbers::pi;
        // The front face is 5 cm nearer than the pole's axis, the point a little above the floor.
        EXPECT_NEAR(measured, std::atan2(1.5, view.distance_m - 0.05) * 180.0 / std::numbers::pi, 1.0) << view.distance_m;
        EXPECT_NEAR(view.elevation_deg, viewing_elevation_deg(config.sensor, view.distance_m), 1e-12);
    }
}

TEST(Acquire, ScansTheObjectAloneWithoutTheFloorAtEveryRotation) {
    // A board is thin along x: facing the sensor it spans y, turned 90 deg it spans x.
    const TriangleMesh board = make_builtin("board", {{"width", 0.5}, {"height", 0.6}, {"thickness", 0.02}});
    AcquireConfig config;
    config.distances_m = {1.35, 2.59};
    config.rotations = 4;
    const std::vector<AcquiredView> views = acquire(board, config);
    ASSERT_EQ(views.size(), 8u);
    for (std::size_t v = 0; v < views.size(); ++v) {
        const AcquiredView& view = views[v];
        EXPECT_EQ(view.distance_index, v / 4);
        EXPECT_EQ(view.rotation_index, v % 4);
        EXPECT_DOUBLE_EQ(view.rotation_deg, 90.0 * static_cast<double>(v % 4));
        ASSERT_GT(view.cloud.size(), 20u);
        ASSERT_EQ(view.cloud.label.size(), view.cloud.size());
        for (std::uint32_t label : view.cloud.label) EXPECT_EQ(label, 1u);
        EXPECT_EQ(view.cloud.viewpoint.origin, config.sensor.position.cast<double>());
        Eigen::AlignedBox3f box;
        std::vector<float> x;
        for (Eigen::Index i = 0; i < view.cloud.points.cols(); ++i) {
            box.extend(Eigen::Vector3f(view.cloud.points.col(i)));
            x.push_back(view.cloud.points(0, i));
        }
        // The median, not the box: mixed pixels trail behind the board's edges.
        std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(x.size() / 2), x.end());
        EXPECT_NEAR(box.center().y(), 0.0f, 0.1f);
        if (view.rotation_index % 2 == 0) {  // face on: wide along y, at the stated distance
            EXPECT_GT(box.sizes().y(), 0.45f);
            EXPECT_NEAR(x[x.size() / 2], view.distance_m, 0.03);
        } else {  // edge on: narrow along y, reaching 0.25 m towards the sensor
            EXPECT_LT(box.sizes().y(), 0.1f);
            EXPECT_NEAR(box.min().x(), view.distance_m - 0.25, 0.03);
        }
    }
    // Two views of the same pose differ only by their noise seed.
    EXPECT_NE(views[0].cloud.points, acquire(board, [&] { AcquireConfig c = config; c.sensor.seed = 2; return c; }())[0].cloud.points);
}

TEST(Acquire, RefusesBadInput) {
    const TriangleMesh box = make_builtin("box");
    AcquireConfig config;
    config.rotations = 0;
    EXPECT_THROW(acquire(box, config), std::invalid_argument);
    config = {};
    config.distances_m = {1.0, -1.0};
    EXPECT_THROW(acquire(box, config), std::invalid_argument);
    EXPECT_THROW(acquire(TriangleMesh{}, AcquireConfig{}), std::invalid_argument);
}

TEST(Acquire, PosesFaceTheSensorAtRotationZero) {
    SensorModel sensor;
    const Eigen::Isometry3f pose = acquisition_pose(sensor, 2.0, 0.0);
    EXPECT_TRUE(pose.translation().isApprox(Eigen::Vector3f(2, 0, 0)));
    // The object's front (+x of its frame) points back at the sensor (-x of the world).
    EXPECT_TRUE((pose.linear() * Eigen::Vector3f::UnitX()).isApprox(-Eigen::Vector3f::UnitX(), 1e-6f));
    sensor.yaw_deg = 90;
    EXPECT_TRUE(acquisition_pose(sensor, 2.0, 0.0).translation().isApprox(Eigen::Vector3f(0, 2, 0), 1e-5f));
}

TEST(ViewNames, NameAViewAndReadBack) {
    AcquiredView view;
    view.distance_m = 0.86;
    view.rotation_deg = 22.5;
    EXPECT_EQ(view_name("chair", view), "chair_d086_r0225");
    view.distance_m = 3.37;
    view.rotation_deg = 337.5;
    EXPECT_EQ(view_name("stand_desk_d2", view), "stand_desk_d2_d337_r3375");

    const std::optional<ViewName> parsed = parse_view_name("stand_desk_d2_d337_r3375");
    ASSERT_TRUE(parsed);
    EXPECT_EQ(parsed->object, "stand_desk_d2");
    EXPECT_EQ(parsed->distance_cm, 337);
    EXPECT_EQ(parsed->rotation_decidegrees, 3375);

    // Hand-made model names are no view names.
    for (const char* other : {"chair", "_d086_r0225", "chair_d86_r0225", "chair_d086_r225", "chair_d086_r02250",
                              "chair_d086_r022x", "chair_x086_r0225", "chair_d086-r0225", "chair_d+86_r0225"})
        EXPECT_FALSE(parse_view_name(other)) << other;
}

}  // namespace
}  // namespace vpod::scanner
