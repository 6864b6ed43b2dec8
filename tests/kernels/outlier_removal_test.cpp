#include "vpod/kernels/outlier_removal.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <limits>
#include <random>
#include <stdexcept>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// A 1 cm grid of size x size points on z = 0, followed by `outliers` points 0.5 m or more off it.
Points plane_with_outliers(int size, int outliers, unsigned seed) {
    std::mt19937 random(seed);
    std::uniform_real_distribution<float> coordinate(0.0f, static_cast<float>(size) * 0.01f);
    Points points(3, size * size + outliers);
    Eigen::Index column = 0;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) points.col(column++) = Eigen::Vector3f(0.01f * static_cast<float>(x), 0.01f * static_cast<float>(y), 0.0f);
    for (int o = 0; o < outliers; ++o) points.col(column++) = Eigen::Vector3f(coordinate(random), coordinate(random), 0.5f + 0.1f * static_cast<float>(o));
    return points;
}

Indices first_n(std::uint32_t n) {
    Indices indices(n);
    for (std::uint32_t i = 0; i < n; ++i) indices[i] = i;
    return indices;
}

TEST(StatisticalOutlierRemoval, RemovesPlantedOutliersFromAPlane) {
    const Points points = plane_with_outliers(60, 8, 1);
    const Indices kept = statistical_outlier_removal(points, {.mean_k = 8, .std_multiplier = 3.0});
    // Every outlier goes; the plane's interior stays (its border points have larger mean distances
    // but stay far below mean + 3 sigma, which the outliers inflate).
    for (std::uint32_t o = 3600; o < 3608; ++o) EXPECT_FALSE(std::binary_search(kept.begin(), kept.end(), o)) << o;
    EXPECT_EQ(kept, first_n(3600));
}

TEST(StatisticalOutlierRemoval, NaNPointsAreDroppedNotKept) {
    Points points = plane_with_outliers(10, 0, 1);
    points.col(5).setConstant(kNaN);
    const Indices kept = statistical_outlier_removal(points, {.mean_k = 4, .std_multiplier = 10.0});
    EXPECT_EQ(kept.size(), 99u);
    EXPECT_FALSE(std::binary_search(kept.begin(), kept.end(), 5u));
}

TEST(StatisticalOutlierRemoval, TinyCloudsAreDefined) {
    EXPECT_TRUE(statistical_outlier_removal(Points(3, 0)).empty());
    EXPECT_TRUE(statistical_outlier_removal(Points::Constant(3, 3, kNaN)).empty());
    Points one(3, 1);
    one << 1, 2, 3;
    EXPECT_EQ(statistical_outlier_removal(one), Indices{0});
    // Fewer points than mean_k: each averages over the others; the far one goes.
    Points three(3, 3);
    three << 0.0f, 0.1f, 5.0f, 0, 0, 0, 0, 0, 0;
    EXPECT_EQ(statistical_outlier_removal(three, {.mean_k = 50, .std_multiplier = 0.0}), (Indices{0, 1}));
    // Duplicates: all distances zero, so no point is above the mean.
    EXPECT_EQ(statistical_outlier_removal(Eigen::Vector3f(1, 1, 1).replicate(1, 20)), first_n(20));
}

TEST(StatisticalOutlierRemoval, BadParametersAreRefused) {
    const Points points = plane_with_outliers(5, 0, 1);
    EXPECT_THROW(statistical_outlier_removal(points, {.mean_k = 0}), std::invalid_argument);
    EXPECT_THROW(statistical_outlier_removal(points, {.mean_k = 5, .std_multiplier = std::numeric_limits<double>::infinity()}),
                 std::invalid_argument);
}

TEST(RadiusOutlierRemoval, RemovesPlantedOutliersFromAPlane) {
    const Points points = plane_with_outliers(40, 6, 2);
    EXPECT_EQ(radius_outlier_removal(points, {.radius = 0.015f, .min_neighbors = 2}), first_n(1600));
}

TEST(RadiusOutlierRemoval, NeighboursExactlyAtTheRadiusDoNotCount) {
    // Five points 0.5 apart: with r = 0.5 nobody has a neighbour strictly inside (PCL's
    // non-dense rule); a hair more and the inner ones have two, the ends one.
    Points points(3, 5);
    points << 0.0f, 0.5f, 1.0f, 1.5f, 2.0f, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0;
    EXPECT_TRUE(radius_outlier_removal(points, {.radius = 0.5f, .min_neighbors = 1}).empty());
    EXPECT_EQ(radius_outlier_removal(points, {.radius = 0.5001f, .min_neighbors = 1}).size(), 5u);
    EXPECT_EQ(radius_outlier_removal(points, {.radius = 0.5001f, .min_neighbors = 2}), (Indices{1, 2, 3}));
    EXPECT_EQ(radius_outlier_removal(points, {.radius = 0.1f, .min_neighbors = 0}).size(), 5u);
}

TEST(RadiusOutlierRemoval, DegenerateCloudsAndParameters) {
    EXPECT_TRUE(radius_outlier_removal(Points(3, 0)).empty());
    EXPECT_TRUE(radius_outlier_removal(Points::Constant(3, 4, kNaN)).empty());
    EXPECT_EQ(radius_outlier_removal(Eigen::Vector3f(1, 1, 1).replicate(1, 3), {.radius = 0.01f, .min_neighbors = 2}), first_n(3));
    EXPECT_TRUE(radius_outlier_removal(Eigen::Vector3f(1, 1, 1).replicate(1, 2), {.radius = 0.01f, .min_neighbors = 2}).empty());
    EXPECT_THROW(radius_outlier_removal(Points(3, 0), {.radius = 0.0f}), std::invalid_argument);
    EXPECT_THROW(radius_outlier_removal(Points(3, 0), {.radius = -1.0f}), std::invalid_argument);
}

TEST(OutlierRemoval, SameResultOnOneAndTwoThreads) {
    std::mt19937 random(5);
    std::normal_distribution<float> coordinate(0.0f, 1.0f);
    Points points(3, 60000);
    for (Eigen::Index i = 0; i < points.cols(); ++i) points.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), coordinate(random));
    Indices sor[2], ror[2];
    for (int t = 0; t < 2; ++t) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(t + 1));
        sor[t] = statistical_outlier_removal(points, {.mean_k = 20, .std_multiplier = 1.0});
        ror[t] = radius_outlier_removal(points, {.radius = 0.1f, .min_neighbors = 3});
    }
    EXPECT_EQ(sor[0], sor[1]);
    EXPECT_EQ(ror[0], ror[1]);
    EXPECT_LT(sor[0].size(), 60000u);
    EXPECT_LT(ror[0].size(), 60000u);
}

}  // namespace
}  // namespace vpod
