#include "vpod/kernels/ground_removal.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(AboveGround, KeepsPointsAtOrAboveTheLevelAndDropsNaN) {
    Points points(3, 5);
    points << 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, -0.1f, 0.05f, 0.049f, kNaN, 1.0f;
    EXPECT_EQ(above_ground(points, 0.05f), (Indices{1, 4}));
    EXPECT_TRUE(above_ground(Points(3, 0), 0.0f).empty());
}

/// A floor tilted by `tilt_deg` about the x axis (2 m square, 2 cm grid, 5 mm noise) with a box
/// of points standing 0.3 to 0.8 m above it.
Points tilted_floor_with_box(float tilt_deg, std::size_t& floor_points) {
    std::mt19937 random(3);
    std::normal_distribution<float> noise(0.0f, 0.002f);
    const float tilt = tilt_deg * std::numbers::pi_v<float> / 180.0f;
    std::vector<Eigen::Vector3f> points;
    for (int i = 0; i < 100; ++i)
        for (int j = 0; j < 100; ++j) {
            const float x = -1.0f + 0.02f * static_cast<float>(i), y = -1.0f + 0.02f * static_cast<float>(j);
            points.emplace_back(x, y * std::cos(tilt), y * std::sin(tilt) + noise(random));
        }
    floor_points = points.size();
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (int k = 0; k < 3000; ++k) points.emplace_back(0.4f * unit(random), 0.4f * unit(random), 0.3f + 0.5f * unit(random));
    Points cloud(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) cloud.col(static_cast<Eigen::Index>(i)) = points[i];
    return cloud;
}

TEST(GroundPlane, FindsATiltedFloorAndReturnsWhatIsOffIt) {
    std::size_t floor_points = 0;
    const Points points = tilted_floor_with_box(8.0f, floor_points);
    const GroundPlane plane = fit_ground_plane(points, {.distance_threshold = 0.01f, .iterations = 200, .max_tilt_deg = 15.0f});
    ASSERT_TRUE(plane.found);
    const float tilt = 8.0f * std::numbers::pi_v<float> / 180.0f;
    const Eigen::Vector3f expected_normal(0.0f, -std::sin(tilt), std::cos(tilt));
    EXPECT_GT(plane.coefficients.head<3>().dot(expected_normal), std::cos(0.5f * std::numbers::pi_v<float> / 180.0f));
    EXPECT_NEAR(plane.coefficients[3], 0.0f, 0.005f);
    EXPECT_EQ(plane.inlier_count, floor_points);
    ASSERT_EQ(plane.off_plane.size(), 3000u);
    EXPECT_EQ(plane.off_plane.front(), floor_points);
}

TEST(GroundPlane, RefusesFloorsSteeperThanTheTiltLimit) {
    std::size_t floor_points = 0;
    const Points points = tilted_floor_with_box(30.0f, floor_points);
    const GroundPlane plane = fit_ground_plane(points, {.distance_threshold = 0.01f, .iterations = 200, .max_tilt_deg = 10.0f});
    // The 30 degree floor is not a floor; whatever near-level plane is found is not it.
    EXPECT_LT(plane.inlier_count, floor_points / 4);
}

TEST(GroundPlane, SameSeedSamePlaneOnOneAndTwoThreads) {
    std::size_t floor_points = 0;
    const Points points = tilted_floor_with_box(5.0f, floor_points);
    GroundPlane results[2];
    for (int t = 0; t < 2; ++t) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(t + 1));
        results[t] = fit_ground_plane(points, {.seed = 42});
    }
    EXPECT_EQ(results[0].coefficients, results[1].coefficients);
    EXPECT_EQ(results[0].off_plane, results[1].off_plane);
}

TEST(GroundPlane, DegenerateInputIsNotAPlane) {
    EXPECT_FALSE(fit_ground_plane(Points(3, 0)).found);
    Points two(3, 3);
    two << 0, 1, kNaN, 0, 0, 0, 0, 0, 0;
    const GroundPlane plane = fit_ground_plane(two);
    EXPECT_FALSE(plane.found);
    EXPECT_EQ(plane.off_plane, (Indices{0, 1}));
    EXPECT_FALSE(fit_ground_plane(Eigen::Vector3f(1, 2, 3).replicate(1, 50)).found);
    EXPECT_THROW(fit_ground_plane(two, {.distance_threshold = 0.0f}), std::invalid_argument);
    EXPECT_THROW(fit_ground_plane(two, {.iterations = 0}), std::invalid_argument);
    EXPECT_THROW(fit_ground_plane(two, {.max_tilt_deg = 100.0f}), std::invalid_argument);
}

}  // namespace
}  // namespace vpod
