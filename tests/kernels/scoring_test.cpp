#include "vpod/kernels/scoring.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

Points columns(std::initializer_list<Eigen::Vector3f> points) {
    Points result(3, static_cast<Eigen::Index>(points.size()));
    Eigen::Index i = 0;
    for (const Eigen::Vector3f& p : points) result.col(i++) = p;
    return result;
}

TEST(RadiusGrid, TheRadiusIsIncludedAndTheNextFloatIsNot) {
    // r = 0.25 and offsets of 0.25 are exact in float: the squared distance is exactly r².
    const Points world = columns({{1.0f, 2.0f, 0.5f}});
    const RadiusGrid grid(world, 0.25f);
    EXPECT_TRUE(grid.any_within({1.25f, 2.0f, 0.5f}));
    EXPECT_TRUE(grid.any_within({1.0f, 1.75f, 0.5f}));
    EXPECT_TRUE(grid.any_within({1.0f, 2.0f, 0.25f}));
    EXPECT_FALSE(grid.any_within({std::nextafter(1.25f, 2.0f), 2.0f, 0.5f}));
    EXPECT_FALSE(grid.any_within({1.0f, 2.0f, std::nextafter(0.75f, 1.0f)}));
    EXPECT_FALSE(grid.any_within({kNaN, 2.0f, 0.5f}));
}

TEST(RadiusGrid, AgreesWithBruteForceOnRandomPoints) {
    std::mt19937 random(7);
    std::uniform_real_distribution<float> coordinate(-1.0f, 1.0f);
    Points world(3, 3000), queries(3, 3000);
    for (Eigen::Index i = 0; i < 3000; ++i) {
        world.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), coordinate(random));
        queries.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), coordinate(random)) * 1.2f;
    }
    const float r = 0.05f;
    const RadiusGrid grid(world, r);
    int hits = 0;
    for (Eigen::Index q = 0; q < queries.cols(); ++q) {
        bool expected = false;
        for (Eigen::Index i = 0; i < world.cols() && !expected; ++i) {
            const Eigen::Vector3f d = world.col(i) - queries.col(q);
            expected = (d.x() * d.x() + d.y() * d.y()) + d.z() * d.z() <= r * r;
        }
        ASSERT_EQ(grid.any_within(queries.col(q)), expected) << q;
        hits += expected;
    }
    EXPECT_GT(hits, 100);  // both answers are exercised
}

TEST(RadiusGrid, RejectsBadRadiusAndIndices) {
    const Points world = columns({{0, 0, 0}});
    EXPECT_THROW(RadiusGrid(world, 0.0f), std::invalid_argument);
    EXPECT_THROW(RadiusGrid(world, kNaN), std::invalid_argument);
    const Indices bad{1};
    EXPECT_THROW(RadiusGrid(world, 0.1f, &bad), std::invalid_argument);
    const RadiusGrid empty(Points(3, 0), 0.1f);
    EXPECT_EQ(empty.size(), 0u);
    EXPECT_FALSE(empty.any_within({0, 0, 0}));
}

// World: 4 points on a line 1 m apart. Model: 3 points near world points (1 cm away), 1 far,
// 1 NaN, 1 near but hidden.
struct HandMade : ::testing::Test {
    Points world = columns({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}});
    Points model = columns({{0, 0.01f, 0}, {1, 0.01f, 0}, {2.5f, 0, 0}, {kNaN, 0, 0}, {3, 0.01f, 0}, {2, 0, 0.015f}});
    std::vector<std::uint8_t> visible{1, 1, 1, 1, 0, 1};
};

TEST_F(HandMade, OneWayCountsVisibleFiniteModelPoints) {
    const RadiusGrid grid(world, 0.02f);
    const MatchCount all = score_one_way(grid, model);
    EXPECT_EQ(all.matched, 4u);  // 0, 1, 4, 5
    EXPECT_EQ(all.total, 5u);    // NaN left out
    EXPECT_DOUBLE_EQ(all.fraction(), 0.8);
    const MatchCount seen = score_one_way(grid, model, visible);
    EXPECT_EQ(seen.matched, 3u);
    EXPECT_EQ(seen.total, 4u);
    EXPECT_DOUBLE_EQ(seen.fraction(), 0.75);
    EXPECT_DOUBLE_EQ(seen.fraction(4), 0.75);
    EXPECT_DOUBLE_EQ(seen.fraction(5), 0.0);  // too little evidence
    EXPECT_DOUBLE_EQ(MatchCount{}.fraction(), 0.0);
}

TEST_F(HandMade, TwoWayCountsClusterPointsExplained) {
    // The cluster is world points 1, 2, 3; model point 4 (near world 3) is hidden.
    const Points cluster = select_points(world, Indices{1, 2, 3});
    const MatchCount count = score_two_way(cluster, 0.02f, model, visible);
    EXPECT_EQ(count.matched, 2u);  // world 1 and world 2
    EXPECT_EQ(count.total, 3u);
    EXPECT_DOUBLE_EQ(count.fraction(), 2.0 / 3.0);
    EXPECT_EQ(score_two_way(cluster, 0.02f, model).matched, 3u);
}

TEST(Scoring, TwoWayCountsModelPointsRightAtTheClustersEdge) {
    // Model points exactly r beyond the cluster's outermost points on each axis (exact in
    // float: the squared distance is r²) explain them; the next float out does not.
    const float r = 0.25f;
    const Points cluster = columns({{1.0f, 2.0f, 0.5f}, {1.5f, 2.5f, 1.0f}});
    const Points touching = columns({{0.75f, 2.0f, 0.5f}, {1.5f, 2.75f, 1.0f}});
    EXPECT_EQ(score_two_way(cluster, r, touching).matched, 2u);
    const Points beyond = columns({{std::nextafter(0.75f, 0.0f), 2.0f, 0.5f}, {1.5f, 2.5f, std::nextafter(1.25f, 2.0f)}});
    EXPECT_EQ(score_two_way(cluster, r, beyond).matched, 0u);
}

TEST(Scoring, TwoWayAgreesWithBruteForceOnRandomPoints) {
    std::mt19937 random(5);
    std::uniform_real_distribution<float> coordinate(-1.0f, 1.0f);
    Points cluster(3, 800), model(3, 4000);
    for (Eigen::Index i = 0; i < cluster.cols(); ++i)
        cluster.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), coordinate(random)) * 0.5f;
    for (Eigen::Index i = 0; i < model.cols(); ++i)
        model.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), coordinate(random));
    const float r = 0.06f;
    std::uint32_t expected = 0;
    for (Eigen::Index j = 0; j < cluster.cols(); ++j) {
        bool explained = false;
        for (Eigen::Index i = 0; i < model.cols() && !explained; ++i) {
            const Eigen::Vector3f d = model.col(i) - cluster.col(j);
            explained = (d.x() * d.x() + d.y() * d.y()) + d.z() * d.z() <= r * r;
        }
        expected += explained;
    }
    const MatchCount count = score_two_way(cluster, r, model);
    EXPECT_EQ(count.matched, expected);
    EXPECT_EQ(count.total, 800u);
    EXPECT_GT(expected, 100u);
    EXPECT_LT(expected, 800u);
}

TEST_F(HandMade, RejectsAMaskOfTheWrongSize) {
    const RadiusGrid grid(world, 0.02f);
    const std::vector<std::uint8_t> short_mask{1, 1};
    EXPECT_THROW(score_one_way(grid, model, short_mask), std::invalid_argument);
    EXPECT_THROW(score_two_way(world, 0.02f, model, short_mask), std::invalid_argument);
}

TEST(Scoring, SameCountsOnOneAndTwoThreads) {
    std::mt19937 random(11);
    std::uniform_real_distribution<float> coordinate(0.0f, 2.0f);
    Points world(3, 20000), model(3, 20000);
    for (Eigen::Index i = 0; i < world.cols(); ++i) {
        world.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), 0.0f);
        model.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), 0.005f);
    }
    const RadiusGrid grid(world, 0.01f);
    MatchCount one, two, one_back, two_back;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = score_one_way(grid, model);
        one_back = score_two_way(world, 0.01f, model);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = score_one_way(grid, model);
        two_back = score_two_way(world, 0.01f, model);
    }
    EXPECT_EQ(one.matched, two.matched);
    EXPECT_EQ(one_back.matched, two_back.matched);
    EXPECT_GT(one.matched, 0u);
    EXPECT_LT(one.matched, one.total);
}

/// A square grid of rows x rows points `step` apart in the plane z = 0.
Points plane_grid(int rows, float step) {
    Points grid(3, rows * rows);
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < rows; ++j)
            grid.col(i * rows + j) = Eigen::Vector3f(step * static_cast<float>(i), step * static_cast<float>(j), 0.0f);
    return grid;
}

TEST(MedianSpacing, IsTheGridStepOfAGrid) {
    EXPECT_NEAR(median_spacing(plane_grid(20, 0.05f)), 0.05f, 1e-6f);
    EXPECT_NEAR(median_spacing(plane_grid(20, 0.01f)), 0.01f, 1e-6f);
    EXPECT_NEAR(median_spacing(plane_grid(100, 0.02f)), 0.02f, 1e-6f);  // a sample of its 10,000 points
}

TEST(MedianSpacing, TakesTheMedianNotTheMean) {
    // 40 points 1 cm apart in a row and 9 stragglers a metre from anything: the median stays 1 cm.
    Points points(3, 49);
    for (int i = 0; i < 40; ++i) points.col(i) = Eigen::Vector3f(0.01f * static_cast<float>(i), 0, 0);
    for (int i = 0; i < 9; ++i) points.col(40 + i) = Eigen::Vector3f(0, 0, 1.0f + static_cast<float>(i));
    EXPECT_NEAR(median_spacing(points), 0.01f, 1e-6f);
}

TEST(MedianSpacing, SkipsNonFinitePointsAndIsZeroBelowTwo) {
    EXPECT_EQ(median_spacing(Points(3, 0)), 0.0f);
    EXPECT_EQ(median_spacing(columns({{1, 2, 3}})), 0.0f);
    EXPECT_EQ(median_spacing(columns({{1, 2, 3}, {kNaN, 0, 0}})), 0.0f);
    EXPECT_FLOAT_EQ(median_spacing(columns({{0, 0, 0}, {kNaN, 0, 0}, {0, 0.25f, 0}})), 0.25f);
}

TEST(MedianSpacing, OfASubsetIsThatOfItsPointsAlone) {
    // A 5 cm grid with a 1 cm grid beside it: the subset of the coarse grid's columns measures 5 cm.
    const Points coarse = plane_grid(10, 0.05f), fine = plane_grid(10, 0.01f);
    Points both(3, coarse.cols() + fine.cols());
    both << coarse, (fine.colwise() + Eigen::Vector3f(2, 0, 0));
    Indices first(static_cast<std::size_t>(coarse.cols()));
    for (std::size_t i = 0; i < first.size(); ++i) first[i] = static_cast<std::uint32_t>(i);
    EXPECT_EQ(median_spacing(both, &first), median_spacing(coarse));
    EXPECT_NEAR(median_spacing(both, &first), 0.05f, 1e-6f);
    const Indices outside{0, static_cast<std::uint32_t>(both.cols())};
    EXPECT_THROW(median_spacing(both, &outside), std::invalid_argument);
}

TEST(MedianSpacing, SameOnOneAndTwoThreads) {
    std::mt19937 random(5);
    std::uniform_real_distribution<float> coordinate(0.0f, 1.0f);
    Points points(3, 30000);
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        points.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), coordinate(random));
    float one = 0, two = 0;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = median_spacing(points);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = median_spacing(points);
    }
    EXPECT_EQ(one, two);
    EXPECT_GT(one, 0.0f);
}

}  // namespace
}  // namespace vpod
