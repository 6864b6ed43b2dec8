#include "vpod/kernels/clustering.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

Points line(int count, float spacing) {
    Points points(3, count);
    for (int i = 0; i < count; ++i) points.col(i) = Eigen::Vector3f(spacing * static_cast<float>(i), 0.0f, 0.0f);
    return points;
}

/// Single-linkage components by brute force over all pairs, in the same float arithmetic.
std::vector<Indices> brute_force_clusters(const Points& points, float tolerance, std::size_t min_points) {
    const auto n = static_cast<std::uint32_t>(points.cols());
    const float limit = static_cast<float>(static_cast<double>(tolerance) * tolerance);
    std::vector<std::uint32_t> label(n, n);
    std::vector<Indices> clusters;
    for (std::uint32_t seed = 0; seed < n; ++seed) {
        if (label[seed] != n || !points.col(seed).allFinite()) continue;
        Indices members{seed};
        label[seed] = seed;
        for (std::size_t q = 0; q < members.size(); ++q)
            for (std::uint32_t j = 0; j < n; ++j) {
                if (label[j] != n || !points.col(j).allFinite()) continue;
                const Eigen::Vector3f d = points.col(members[q]) - points.col(j);
                float squared = d.x() * d.x() + d.y() * d.y();
                squared += d.z() * d.z();
                if (squared < limit) {
                    label[j] = seed;
                    members.push_back(j);
                }
            }
        std::sort(members.begin(), members.end());
        if (members.size() >= min_points) clusters.push_back(members);
    }
    std::stable_sort(clusters.begin(), clusters.end(), [](const Indices& a, const Indices& b) { return a.size() > b.size(); });
    return clusters;
}

TEST(EuclideanClusters, PointsExactlyOneToleranceApartAreNotLinked) {
    // PCL's verified example: spacing 0.5, tolerance 0.5 gives five clusters; a hair more, one.
    EXPECT_EQ(euclidean_clusters(line(5, 0.5f), {.tolerance = 0.5f, .min_points = 1}).size(), 5u);
    const auto joined = euclidean_clusters(line(5, 0.5f), {.tolerance = 0.5000001f, .min_points = 1});
    ASSERT_EQ(joined.size(), 1u);
    EXPECT_EQ(joined[0], (Indices{0, 1, 2, 3, 4}));
}

TEST(EuclideanClusters, SizeLimitsAreInclusiveAndOrderIsBySizeThenSmallestIndex) {
    // Groups of 3, 2, 3, 1 points, far apart, interleaved in index order.
    Points points(3, 9);
    points << 0.0f, 10.0f, 0.05f, 20.0f, 10.05f, 0.1f, 20.05f, 30.0f, 20.1f,  //
        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0;
    const auto clusters = euclidean_clusters(points, {.tolerance = 0.1f, .min_points = 2, .max_points = 3});
    ASSERT_EQ(clusters.size(), 3u);
    EXPECT_EQ(clusters[0], (Indices{0, 2, 5}));
    EXPECT_EQ(clusters[1], (Indices{3, 6, 8}));
    EXPECT_EQ(clusters[2], (Indices{1, 4}));
    EXPECT_EQ(euclidean_clusters(points, {.tolerance = 0.1f, .min_points = 3, .max_points = 2}).size(), 0u);
    EXPECT_EQ(euclidean_clusters(points, {.tolerance = 0.1f, .min_points = 1}).back(), (Indices{7}));
}

TEST(EuclideanClusters, DegenerateClouds) {
    EXPECT_TRUE(euclidean_clusters(Points(3, 0)).empty());
    EXPECT_TRUE(euclidean_clusters(Points::Constant(3, 5, kNaN), {.min_points = 1}).empty());
    Points one(3, 1);
    one << 1, 2, 3;
    EXPECT_EQ(euclidean_clusters(one, {.min_points = 1}), std::vector<Indices>{Indices{0}});
    EXPECT_TRUE(euclidean_clusters(one).empty());
    Points duplicates = Eigen::Vector3f(1, 1, 1).replicate(1, 150);
    duplicates.col(7).setConstant(kNaN);
    const auto clusters = euclidean_clusters(duplicates);
    ASSERT_EQ(clusters.size(), 1u);
    EXPECT_EQ(clusters[0].size(), 149u);
    EXPECT_THROW(euclidean_clusters(one, {.tolerance = 0.0f}), std::invalid_argument);
    EXPECT_THROW(euclidean_clusters(one, {.tolerance = kNaN}), std::invalid_argument);
}

TEST(EuclideanClusters, AxisSpanPastTheCellKeyIsRefused) {
    Points far(3, 2);
    far << 0.0f, 3e5f, 0, 0, 0, 0;
    EXPECT_THROW(euclidean_clusters(far, {.tolerance = 0.1f}), std::invalid_argument);
    EXPECT_EQ(euclidean_clusters(far, {.tolerance = 1.0f, .min_points = 1}).size(), 2u);
}

TEST(EuclideanClusters, MatchesBruteForceOnRandomBlobs) {
    // Blobs of varying density, so that links run across cell corners and some pairs sit near
    // the tolerance; plus NaN columns.
    std::mt19937 random(11);
    std::normal_distribution<float> spread(0.0f, 0.08f);
    std::uniform_real_distribution<float> centre(-1.5f, 1.5f);
    Points points(3, 2500);
    for (Eigen::Index b = 0; b < 25; ++b) {
        const Eigen::Vector3f c(centre(random), centre(random), centre(random));
        for (Eigen::Index i = 0; i < 100; ++i)
            points.col(b * 100 + i) = c + Eigen::Vector3f(spread(random), spread(random), spread(random)) * static_cast<float>(1 + b % 3);
    }
    points.col(17).setConstant(kNaN);
    for (const float tolerance : {0.03f, 0.05f, 0.1f}) {
        const auto expected = brute_force_clusters(points, tolerance, 2);
        EXPECT_EQ(euclidean_clusters(points, {.tolerance = tolerance, .min_points = 2}), expected) << tolerance;
    }
}

TEST(EuclideanClusters, MatchesBruteForceWithDuplicatePoints) {
    // Blobs, then 1 to 5 more copies of 300 of their points, shuffled so that copies come
    // before their originals too; a NaN.
    std::mt19937 random(12);
    std::normal_distribution<float> spread(0.0f, 0.06f);
    std::uniform_real_distribution<float> centre(-1.0f, 1.0f);
    std::vector<Eigen::Vector3f> cloud;
    for (int b = 0; b < 20; ++b) {
        const Eigen::Vector3f c(centre(random), centre(random), centre(random));
        for (int i = 0; i < 100; ++i) cloud.push_back(c + Eigen::Vector3f(spread(random), spread(random), spread(random)));
    }
    for (std::size_t i = 0; i < 300; ++i)
        for (std::size_t c = 0; c <= i % 5; ++c) cloud.push_back(cloud[i * 6]);
    cloud.emplace_back(kNaN, 0.0f, 0.0f);
    std::shuffle(cloud.begin(), cloud.end(), random);
    Points points(3, static_cast<Eigen::Index>(cloud.size()));
    for (std::size_t i = 0; i < cloud.size(); ++i) points.col(static_cast<Eigen::Index>(i)) = cloud[i];
    for (const float tolerance : {0.02f, 0.05f})
        for (const std::size_t min_points : {std::size_t{1}, std::size_t{4}})
            EXPECT_EQ(euclidean_clusters(points, {.tolerance = tolerance, .min_points = min_points}),
                      brute_force_clusters(points, tolerance, min_points)) << tolerance << " " << min_points;
}

TEST(EuclideanClusters, PilesOfCopiesInNeighbouringCellsStayLinear) {
    // 100,000 copies of P; beside its cell, 100,000 copies of R and one S, whose cell's box
    // comes within 10 cm of P while R and S stay farther: testing copy against copy would be
    // 10^10 distances.
    Points points(3, 200001);
    points.leftCols(100000).colwise() = Eigen::Vector3f(0.0f, 0.0285f, 0.0285f);
    points.middleCols(100000, 100000).colwise() = Eigen::Vector3f(0.095f, 0.0f, 0.0f);
    points.col(200000) = Eigen::Vector3f(0.095f, 0.057f, 0.057f);
    Indices pile(100000), pile_and_s(100001);
    std::iota(pile.begin(), pile.end(), 0u);
    std::iota(pile_and_s.begin(), pile_and_s.end(), 100000u);
    EXPECT_EQ(euclidean_clusters(points, {.tolerance = 0.1f, .min_points = 1}), (std::vector<Indices>{pile_and_s, pile}));
}

TEST(EuclideanClusters, SameResultOnOneAndTwoThreads) {
    std::mt19937 random(2);
    std::uniform_real_distribution<float> coordinate(0.0f, 4.0f);
    Points points(3, 100000);
    for (Eigen::Index i = 0; i < points.cols(); ++i) points.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), coordinate(random) * 0.05f);
    std::vector<Indices> results[2];
    for (int t = 0; t < 2; ++t) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(t + 1));
        results[t] = euclidean_clusters(points, {.tolerance = 0.012f, .min_points = 5});
    }
    EXPECT_GT(results[0].size(), 10u);
    EXPECT_EQ(results[0], results[1]);
}

TEST(BoxPrefilter, VerdictsAndReasons) {
    const BoxPrefilterParams params;
    EXPECT_EQ(prefilter_box(Eigen::AlignedBox3f(Eigen::Vector3f(0, 0, 0.02f), Eigen::Vector3f(0.5f, 0.5f, 0.9f)), params), PrefilterVerdict::Kept);
    EXPECT_EQ(prefilter_box(Eigen::AlignedBox3f(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(6.0f, 0.1f, 2.5f)), params), PrefilterVerdict::TooLarge);
    EXPECT_EQ(prefilter_box(Eigen::AlignedBox3f(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0.05f, 0.05f, 0.1f)), params), PrefilterVerdict::TooSmall);
    EXPECT_EQ(prefilter_box(Eigen::AlignedBox3f(Eigen::Vector3f(0, 0, 1.2f), Eigen::Vector3f(0.5f, 0.5f, 1.6f)), params),
              PrefilterVerdict::NotNearGround);
    EXPECT_EQ(prefilter_box(Eigen::AlignedBox3f(), params), PrefilterVerdict::TooSmall);
    EXPECT_EQ(prefilter_reason(PrefilterVerdict::Kept), "kept");
    EXPECT_EQ(prefilter_reason(PrefilterVerdict::TooLarge), "too_large");
    EXPECT_EQ(prefilter_reason(PrefilterVerdict::TooSmall), "too_small");
    EXPECT_EQ(prefilter_reason(PrefilterVerdict::NotNearGround), "not_near_ground");
}

TEST(BoxPrefilter, ClusterBoxIgnoresNaNAndHonoursTheFloorLevel) {
    Points points(3, 3);
    points << 0.0f, kNaN, 0.4f, 0.0f, 0.0f, 0.4f, 1.0f, 0.0f, 1.5f;
    EXPECT_EQ(prefilter_cluster(points, {0, 1, 2}), PrefilterVerdict::NotNearGround);
    EXPECT_EQ(prefilter_cluster(points, {0, 1, 2}, {.floor_z = 0.9f}), PrefilterVerdict::Kept);
    EXPECT_EQ(prefilter_cluster(points, {1}), PrefilterVerdict::TooSmall);
}

}  // namespace
}  // namespace vpod
