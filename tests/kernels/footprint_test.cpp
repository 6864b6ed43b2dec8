#include "vpod/kernels/footprint.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

Points columns(const std::vector<Eigen::Vector3f>& points) {
    Points result(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) result.col(static_cast<Eigen::Index>(i)) = points[i];
    return result;
}

TEST(ConvexFootprint, IsTheCounterClockwiseHullOfTheFloorProjection) {
    // A unit square's corners at two heights, its centre, a point on an edge and a NaN point.
    const Points points = columns({{0, 0, 0.7f}, {1, 0, 0.1f}, {1, 1, 0.7f}, {0, 1, 0.2f}, {0.5f, 0.5f, 0.4f},
                                   {0.5f, 0, 0.7f}, {1, 1, 0.0f}, {kNaN, 0, 0}});
    const std::vector<Eigen::Vector2f> hull = convex_footprint(points);
    ASSERT_EQ(hull.size(), 4u);
    EXPECT_EQ(hull[0], Eigen::Vector2f(0, 0));
    EXPECT_EQ(hull[1], Eigen::Vector2f(1, 0));
    EXPECT_EQ(hull[2], Eigen::Vector2f(1, 1));
    EXPECT_EQ(hull[3], Eigen::Vector2f(0, 1));
    // Only the listed columns: a triangle.
    const Indices three{0, 1, 3, 4};
    EXPECT_EQ(convex_footprint(points, &three).size(), 3u);
}

TEST(ConvexFootprint, DegenerateInputsGiveAPointALineOrNothing) {
    EXPECT_TRUE(convex_footprint(Points(3, 0)).empty());
    EXPECT_TRUE(convex_footprint(columns({{kNaN, kNaN, kNaN}})).empty());
    EXPECT_EQ(convex_footprint(columns({{1, 2, 0}, {1, 2, 1}})).size(), 1u);  // one point seen from above
    const std::vector<Eigen::Vector2f> line = convex_footprint(columns({{0, 0, 0}, {1, 1, 0}, {2, 2, 0}}));
    ASSERT_EQ(line.size(), 2u);
    EXPECT_EQ(line[0], Eigen::Vector2f(0, 0));
    EXPECT_EQ(line[1], Eigen::Vector2f(2, 2));
}

TEST(FootprintContains, InsideOnTheEdgeAndWithinTheMargin) {
    const std::vector<Eigen::Vector2f> square = convex_footprint(columns({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
    EXPECT_TRUE(footprint_contains(square, {0.5f, 0.5f}));
    EXPECT_TRUE(footprint_contains(square, {1.0f, 0.5f}));
    EXPECT_FALSE(footprint_contains(square, {1.04f, 0.5f}));
    EXPECT_TRUE(footprint_contains(square, {1.04f, 0.5f}, 0.05f));
    EXPECT_FALSE(footprint_contains(square, {1.04f, 1.04f}, 0.05f));  // 5.7 cm from the corner
    EXPECT_FALSE(footprint_contains({}, {0, 0}, 1.0f));
    const std::vector<Eigen::Vector2f> segment{{0, 0}, {1, 0}};
    EXPECT_TRUE(footprint_contains(segment, {0.5f, 0.02f}, 0.05f));
    EXPECT_FALSE(footprint_contains(segment, {0.5f, 0.02f}));
    EXPECT_TRUE(footprint_contains({{2, 2}}, {2, 2.01f}, 0.05f));
}

TEST(ShareWithinFootprint, CountsTheFiniteListedPointsInside) {
    const std::vector<Eigen::Vector2f> square = convex_footprint(columns({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
    const Points points = columns({{0.5f, 0.5f, 0.3f}, {2, 2, 0.3f}, {0.2f, 0.9f, 0}, {kNaN, 0, 0}, {3, 0, 0}});
    EXPECT_DOUBLE_EQ(share_within_footprint(points, {0, 1, 2, 3}, square), 2.0 / 3.0);
    EXPECT_DOUBLE_EQ(share_within_footprint(points, {1, 4}, square), 0.0);
    EXPECT_DOUBLE_EQ(share_within_footprint(points, {3}, square), 0.0);
    EXPECT_DOUBLE_EQ(share_within_footprint(points, {}, square), 0.0);
}

}  // namespace
}  // namespace vpod
