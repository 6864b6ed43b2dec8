#include "vpod/kernels/outlier_removal.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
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

/// statistical_outlier_removal by definition: every distance, sorted, summed as PCL does.
Indices brute_force_statistical_outliers(const Points& points, std::size_t mean_k, double std_multiplier) {
    const Eigen::Index n = points.cols();
    std::vector<double> mean(static_cast<std::size_t>(n));
    std::vector<float> squared(static_cast<std::size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) {
        for (Eigen::Index j = 0; j < n; ++j) {
            const Eigen::Vector3f d = points.col(i) - points.col(j);
            squared[static_cast<std::size_t>(j)] = (d.x() * d.x() + d.y() * d.y()) + d.z() * d.z();
        }
        std::sort(squared.begin(), squared.end());
        double sum = 0.0;
        for (std::size_t j = 1; j <= mean_k; ++j) sum += std::sqrt(static_cast<double>(squared[j]));
        mean[static_cast<std::size_t>(i)] = static_cast<float>(sum / static_cast<double>(mean_k));
    }
    double sum = 0.0, squares = 0.0;
    for (const double d : mean) {
        sum += d;
        squares += d * d;
    }
    const double count = static_cast<double>(n);
    const double threshold = sum / count + std_multiplier * std::sqrt((squares - sum * sum / count) / (count - 1.0));
    Indices kept;
    for (Eigen::Index i = 0; i < n; ++i)
        if (mean[static_cast<std::size_t>(i)] <= threshold) kept.push_back(static_cast<std::uint32_t>(i));
    return kept;
}

TEST(StatisticalOutlierRemoval, AgreesWithTheDefinitionAcrossDensities) {
    // A dense 1 cm lattice (points on cell faces), a sparse 8 cm patch, a thin line, duplicated
    // points and scattered strays: neighbourhoods of every size, found in the near block, the
    // wide block or the tree.
    std::mt19937 random(3);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<Eigen::Vector3f> cloud;
    for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 40; ++x) cloud.emplace_back(0.01f * static_cast<float>(x), 0.01f * static_cast<float>(y), 0.0f);
    for (int i = 0; i < 600; ++i) cloud.emplace_back(1.0f + 1.6f * unit(random), 2.4f * unit(random), 0.3f);
    for (int i = 0; i < 300; ++i) cloud.emplace_back(-1.0f, 0.005f * static_cast<float>(i), 1.0f);
    for (int i = 0; i < 100; ++i) cloud.push_back(cloud[static_cast<std::size_t>(i * 17)]);
    for (int i = 0; i < 40; ++i) cloud.emplace_back(4.0f * unit(random) - 2.0f, 4.0f * unit(random), 3.0f * unit(random));
    Points points(3, static_cast<Eigen::Index>(cloud.size()));
    for (std::size_t i = 0; i < cloud.size(); ++i) points.col(static_cast<Eigen::Index>(i)) = cloud[i];
    for (const std::uint32_t mean_k : {5u, 20u, 50u}) {
        const Indices expected = brute_force_statistical_outliers(points, mean_k, 0.5);
        EXPECT_EQ(statistical_outlier_removal(points, {.mean_k = mean_k, .std_multiplier = 0.5}), expected) << mean_k;
        EXPECT_LT(expected.size(), cloud.size()) << mean_k;
    }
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
    EXPECT_THROW(statistical_outlier_removal(points, {.mean_k = kMaxMeanK + 1}), std::invalid_argument);
    EXPECT_NO_THROW(statistical_outlier_removal(points, {.mean_k = kMaxMeanK}));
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

/// radius_outlier_removal by definition: every pair compared, as floats.
Indices radius_outliers_brute_force(const Points& points, float radius, std::uint32_t min_neighbors) {
    const auto squared_radius = static_cast<float>(static_cast<double>(radius) * radius);
    Indices kept;
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        if (!points.col(i).allFinite()) continue;
        std::uint32_t others = 0;
        for (Eigen::Index j = 0; j < points.cols(); ++j)
            others += j != i && points.col(j).allFinite() && (points.col(i) - points.col(j)).squaredNorm() < squared_radius;
        if (others >= min_neighbors) kept.push_back(static_cast<std::uint32_t>(i));
    }
    return kept;
}

TEST(RadiusOutlierRemoval, AgreesWithTheDefinitionOnDenseSparseAndWideClouds) {
    // Clumps of every density, some NaN; then the same clumps 100 km apart, too wide a cloud for
    // cells of r (the k-d tree path).
    std::mt19937 random(11);
    std::normal_distribution<float> spread(0.0f, 0.04f);
    Points points(3, 3000);
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const float clump = static_cast<float>(i % 6);
        points.col(i) = Eigen::Vector3f(clump + spread(random) * (1 + clump), spread(random), spread(random));
        if (i % 97 == 0) points(1, i) = kNaN;
    }
    for (const std::uint32_t neighbors : {1u, 4u, 30u})
        EXPECT_EQ(radius_outlier_removal(points, {.radius = 0.03f, .min_neighbors = neighbors}),
                  radius_outliers_brute_force(points, 0.03f, neighbors)) << neighbors;
    Points wide = points;
    for (Eigen::Index i = 0; i < wide.cols(); ++i) wide(0, i) += 100000.0f * static_cast<float>(i % 2);
    EXPECT_EQ(radius_outlier_removal(wide, {.radius = 0.01f, .min_neighbors = 2}),
              radius_outliers_brute_force(wide, 0.01f, 2));
}

TEST(RadiusOutlierRemoval, DegenerateCloudsAndParameters) {
    EXPECT_TRUE(radius_outlier_removal(Points(3, 0)).empty());
    EXPECT_TRUE(radius_outlier_removal(Points::Constant(3, 4, kNaN)).empty());
    EXPECT_EQ(radius_outlier_removal(Eigen::Vector3f(1, 1, 1).replicate(1, 3), {.radius = 0.01f, .min_neighbors = 2}), first_n(3));
    EXPECT_TRUE(radius_outlier_removal(Eigen::Vector3f(1, 1, 1).replicate(1, 2), {.radius = 0.01f, .min_neighbors = 2}).empty());
    EXPECT_THROW(radius_outlier_removal(Points(3, 0), {.radius = 0.0f}), std::invalid_argument);
    EXPECT_THROW(radius_outlier_removal(Points(3, 0), {.radius = -1.0f}), std::invalid_argument);
}

/// Random points in a 20 cm cube, then copies of some of them: ten of one point, three of
/// another, (0, 0, 0) thirty times, and pairs; a NaN among them.
Points cloud_with_duplicates(unsigned seed) {
    std::mt19937 random(seed);
    std::uniform_real_distribution<float> coordinate(0.0f, 0.2f);
    std::vector<Eigen::Vector3f> points;
    for (int i = 0; i < 400; ++i) points.emplace_back(coordinate(random), coordinate(random), coordinate(random));
    const Eigen::Vector3f often = points[7], thrice = points[100];
    for (int c = 0; c < 10; ++c) points.push_back(often);
    for (int c = 0; c < 3; ++c) points.push_back(thrice);
    for (int c = 0; c < 30; ++c) points.emplace_back(c % 2 == 0 ? 0.0f : -0.0f, 0.0f, 0.0f);
    for (int c = 0; c < 20; ++c) points.push_back(points[static_cast<std::size_t>(200 + c)]);
    points.emplace_back(kNaN, 0.0f, 0.0f);
    std::shuffle(points.begin(), points.end(), random);
    Points result(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) result.col(static_cast<Eigen::Index>(i)) = points[i];
    return result;
}

TEST(StatisticalOutlierRemoval, AgreesWithTheDefinitionOnDuplicatePoints) {
    const Points points = cloud_with_duplicates(3);
    Points finite(3, 0);
    Indices finite_columns;
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (points.col(i).allFinite()) finite_columns.push_back(static_cast<std::uint32_t>(i));
    finite = select_points(points, finite_columns);
    for (const std::uint32_t mean_k : {2u, 5u, 12u, 40u})
        for (const double multiplier : {-0.5, 0.5}) {
            Indices expected;
            for (const std::uint32_t i : brute_force_statistical_outliers(finite, mean_k, multiplier))
                expected.push_back(finite_columns[i]);
            EXPECT_EQ(statistical_outlier_removal(points, {.mean_k = mean_k, .std_multiplier = multiplier}), expected)
                << mean_k << " " << multiplier;
        }
}

/// `copies` copies of (0, 0, 0), then `spread` points on a 1 cm grid beside them: a search
/// that visits every copy per copy would take minutes.
Points many_copies_and_a_plane(int copies, int side) {
    Points points = Points::Zero(3, copies + side * side);
    for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x)
            points.col(copies + y * side + x) = Eigen::Vector3f(0.5f + 0.01f * static_cast<float>(x), 0.01f * static_cast<float>(y), 0.0f);
    return points;
}

TEST(StatisticalOutlierRemoval, ManyCopiesOfOnePointStayLinear) {
    // 200,000 "no return" points at the origin: each one's 21 nearest are copies (distance 0).
    const Points points = many_copies_and_a_plane(200000, 20);
    const Indices kept = statistical_outlier_removal(points, {.mean_k = 20, .std_multiplier = 1.0});
    // Mean distance 0 for the copies, over 1 cm for the plane: the mean and sigma are tiny, so
    // the copies stay and the plane goes.
    EXPECT_EQ(kept, first_n(200000));
}

TEST(RadiusOutlierRemoval, AgreesWithTheDefinitionOnDuplicatePoints) {
    const Points points = cloud_with_duplicates(4);
    for (const std::uint32_t neighbors : {0u, 1u, 2u, 3u, 9u, 10u, 11u, 29u, 30u})
        for (const float radius : {0.01f, 0.04f})
            EXPECT_EQ(radius_outlier_removal(points, {.radius = radius, .min_neighbors = neighbors}),
                      radius_outliers_brute_force(points, radius, neighbors)) << neighbors << " " << radius;
    // More neighbours than there are other points: nothing can be kept (and nothing is
    // allocated per neighbour).
    EXPECT_TRUE(radius_outlier_removal(points, {.radius = 1.0f, .min_neighbors = 4000000000u}).empty());
}

TEST(RadiusOutlierRemoval, ManyCopiesOfTwoPointsStayLinear) {
    // Two piles of 100,000 copies 3.5 cm apart, inside one another's cells of 3 cm: counting
    // copy by copy would test 10^10 pairs.
    Points points = Points::Zero(3, 200001);
    points.middleCols(100000, 100000).colwise() = Eigen::Vector3f(0.035f, 0.0f, 0.0f);
    points.col(200000) = Eigen::Vector3f(0.0f, 0.0f, 0.02f);
    const Indices kept = radius_outlier_removal(points, {.radius = 0.03f, .min_neighbors = 5});
    EXPECT_EQ(kept, first_n(200001));
    // The first pile and the point above it have 100,000 others within 3 cm, the second pile
    // 99,999: counting every copy must not cost a test per copy either.
    Indices first_pile = first_n(100000);
    first_pile.push_back(200000);
    EXPECT_EQ(radius_outlier_removal(points, {.radius = 0.03f, .min_neighbors = 100000}), first_pile);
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
