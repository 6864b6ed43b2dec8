// segment_scan: what happens to points no laser can have measured; stacked_cluster_pairs.
#include "vpod/engine/segmentation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

/// A 30 cm cube of 2,000 random points standing on the floor, then `extra` columns.
Points box_on_the_floor(Eigen::Index extra) {
    std::mt19937 random(4);
    std::uniform_real_distribution<float> coordinate(0.0f, 0.3f);
    Points points(3, 2000 + extra);
    for (Eigen::Index i = 0; i < 2000; ++i)
        points.col(i) = Eigen::Vector3f(1.0f + coordinate(random), coordinate(random), 0.06f + coordinate(random));
    return points;
}

TEST(SegmentScan, FarPointsAreDroppedAndCounted) {
    // Strays a voxel index or a cluster cell could not hold (9.2e16 m, FLT_MAX sentinels),
    // others merely non-physical (50 km), one just inside the bound, and a NaN.
    constexpr float kMax = std::numeric_limits<float>::max();
    Points scan = box_on_the_floor(7);
    scan.col(2000) = Eigen::Vector3f(9.2e16f, 0.0f, 1.0f);
    scan.col(2001) = Eigen::Vector3f(0.0f, -9.2e16f, 1.0f);
    scan.col(2002) = Eigen::Vector3f(1.0f, 1.0f, 9.2e16f);
    scan.col(2003) = Eigen::Vector3f(kMax, kMax, kMax);
    scan.col(2004) = Eigen::Vector3f(5e4f, 1.0f, 1.0f);
    scan.col(2005) = Eigen::Vector3f(kMaxCoordinate, 1.0f, 1.0f);
    scan.col(2006) = Eigen::Vector3f(std::numeric_limits<float>::quiet_NaN(), 1.0f, 1.0f);
    SegmentationConfig config;
    config.statistical_outliers.reset();
    config.clustering.min_points = 1;
    const SegmentedScan segmented = segment_scan(scan, config);
    EXPECT_EQ(segmented.far_points, 5u);
    for (const std::size_t i : {2000u, 2001u, 2002u, 2003u, 2004u, 2006u})
        EXPECT_EQ(segmented.segmented_of_input[i], kNotSegmented) << i;
    // The point at the bound is kept (a cluster of its own), the box is one cluster.
    ASSERT_EQ(segmented.clusters.size(), 2u);
    EXPECT_EQ(segmented.clusters[1].indices.size(), 1u);
    EXPECT_EQ(segmented.points.col(segmented.segmented_of_input[2005]), scan.col(2005));
    EXPECT_TRUE(segmented.clusters[0].box.max().maxCoeff() < 2.0f);

    // With the statistical filter (its k-d tree and cell grid) the strays are dropped too.
    const SegmentedScan filtered = segment_scan(scan);
    EXPECT_EQ(filtered.far_points, 5u);
    EXPECT_EQ(filtered.clusters.size(), 1u);
}

TEST(SegmentScan, OrdinaryScansDropNothing) {
    EXPECT_EQ(segment_scan(box_on_the_floor(0)).far_points, 0u);
}

TEST(SegmentScan, NonFiniteGroundHeightIsRefused) {
    SegmentationConfig config;
    for (const float z : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        config.ground_z = z;
        EXPECT_THROW(segment_scan(box_on_the_floor(0), config), std::invalid_argument) << z;
    }
}

/// A round table's parts as a scan's clusters: a disc top (radius 0.45 m, z 0.70-0.74) and the
/// foot its shadow cut off (a 4 cm column from 0.05 to 0.55 m on a 25 cm base disc), at (2, 1);
/// a chair-sized box beside them (0.6 m away, 0-0.9 m high); and a lamp shade above the box
/// but off its footprint. Points every 2 cm.
struct StackedScene {
    Points points;
    std::vector<SegmentedCluster> clusters;

    StackedScene() {
        std::vector<std::vector<Eigen::Vector3f>> parts(4);
        const auto disc = [&](std::size_t part, float radius, float z) {
            for (float x = -radius; x <= radius; x += 0.02f)
                for (float y = -radius; y <= radius; y += 0.02f)
                    if (x * x + y * y <= radius * radius) parts[part].emplace_back(2 + x, 1 + y, z);
        };
        for (float z = 0.70f; z <= 0.741f; z += 0.02f) disc(0, 0.45f, z);
        disc(1, 0.25f, 0.06f);
        for (float z = 0.08f; z <= 0.55f; z += 0.02f)
            for (int k = 0; k < 8; ++k) {
                const float angle = static_cast<float>(k) * std::numbers::pi_v<float> / 4;
                parts[1].emplace_back(2 + 0.02f * std::cos(angle), 1 + 0.02f * std::sin(angle), z);
            }
        for (float x = 0; x <= 0.4f; x += 0.02f)
            for (float z = 0.05f; z <= 0.9f; z += 0.02f) parts[2].emplace_back(2.95f + x, 1.0f, z);
        for (float x = 0; x <= 0.3f; x += 0.02f) parts[3].emplace_back(3.6f + x, 1.0f, 1.2f);
        std::size_t total = 0;
        for (const auto& part : parts) total += part.size();
        points.resize(3, static_cast<Eigen::Index>(total));
        Eigen::Index next = 0;
        for (const auto& part : parts) {
            SegmentedCluster& cluster = clusters.emplace_back();
            for (const Eigen::Vector3f& p : part) {
                points.col(next) = p;
                cluster.indices.push_back(static_cast<std::uint32_t>(next++));
                cluster.box.extend(p);
            }
        }
        BoxPrefilterParams prefilter;
        prefilter.max_bottom_above_floor = 0.75f;
        for (SegmentedCluster& cluster : clusters) cluster.verdict = prefilter_box(cluster.box, prefilter);
    }
};

TEST(StackedClusterPairs, ATablesTopAndFootArePairedAndNeighboursAreNot) {
    StackedScene scene;
    BoxPrefilterParams prefilter;
    prefilter.max_bottom_above_floor = 0.75f;
    const std::vector<ClusterPair> pairs = stacked_cluster_pairs(scene.points, scene.clusters, {}, prefilter);
    // Not the box and the shade: the shade hangs above the box's height, but apart from it on the floor.
    ASSERT_EQ(pairs, (std::vector<ClusterPair>{{0, 1}}));

    // Overlapping heights: side by side, not stacked.
    scene.clusters[1].box.extend(Eigen::Vector3f(2, 1, 0.8f));
    EXPECT_TRUE(stacked_cluster_pairs(scene.points, scene.clusters, {}, prefilter).empty());
    // A foot mostly outside the top's footprint.
    StackedScene moved;
    for (const std::uint32_t i : moved.clusters[1].indices) moved.points(0, i) += 0.7f;
    for (SegmentedCluster& cluster : moved.clusters) {
        cluster.box = Eigen::AlignedBox3f();
        for (const std::uint32_t i : cluster.indices) cluster.box.extend(Eigen::Vector3f(moved.points.col(i)));
    }
    EXPECT_TRUE(stacked_cluster_pairs(moved.points, moved.clusters, {}, prefilter).empty());
    // A pair the prefilter would not keep together: 0.9 m across, past a 0.8 m limit (the parts'
    // own verdicts, from the scene's prefilter, still say kept: the pair's box is what is tested).
    prefilter.max_extent = 0.8f;
    EXPECT_TRUE(stacked_cluster_pairs(scene.points, scene.clusters, {}, prefilter).empty());
    // A part too large alone is never paired.
    StackedScene large;
    large.clusters[0].verdict = PrefilterVerdict::TooLarge;
    BoxPrefilterParams roomy = prefilter;
    roomy.max_extent = 3.0f;
    EXPECT_TRUE(stacked_cluster_pairs(large.points, large.clusters, {}, roomy).empty());
}

TEST(SplitCluster, AClusterFallsIntoThePiecesATighterToleranceFinds) {
    // Three walls of 1 cm points in one 10 cm cluster: two 7 cm apart, the third 12 cm high and
    // 30 cm long, standing 3 cm from the second; a stray row 7 cm from the third.
    const auto grid = [](float x0, float x1, float z0, float z1, float y) {
        std::vector<Eigen::Vector3f> points;
        for (float x = x0; x <= x1 + 1e-4f; x += 0.01f)
            for (float z = z0; z <= z1 + 1e-4f; z += 0.01f) points.emplace_back(x, y, z);
        return points;
    };
    std::vector<Eigen::Vector3f> all;
    for (const auto& part : {grid(0, 0.3f, 0, 0.5f, 0), grid(0.37f, 0.67f, 0, 0.5f, 0), grid(0.7f, 1.0f, 0, 0.12f, 0),
                             grid(1.07f, 1.07f, 0, 0.05f, 0)})
        all.insert(all.end(), part.begin(), part.end());
    Points points(3, static_cast<Eigen::Index>(all.size()));
    for (std::size_t i = 0; i < all.size(); ++i) points.col(static_cast<Eigen::Index>(i)) = all[i];
    SegmentedCluster cluster;
    for (std::uint32_t i = 0; i < all.size(); ++i) cluster.indices.push_back(i);

    ClusteringParams tighter;
    tighter.tolerance = 0.05f;
    tighter.min_points = 100;
    BoxPrefilterParams prefilter;
    const std::vector<SegmentedCluster> pieces = split_cluster(points, cluster, tighter, prefilter);
    // The first wall, and the second with the third; the stray row is under 100 points.
    ASSERT_EQ(pieces.size(), 2u);
    const std::size_t first_wall = 31 * 51, second_and_third = 31 * 51 + 31 * 13;
    EXPECT_EQ(pieces[0].indices.size() + pieces[1].indices.size(), first_wall + second_and_third);
    EXPECT_EQ(std::max(pieces[0].indices.size(), pieces[1].indices.size()), second_and_third);
    for (const SegmentedCluster& piece : pieces) {
        EXPECT_TRUE(std::is_sorted(piece.indices.begin(), piece.indices.end()));
        EXPECT_EQ(piece.verdict, PrefilterVerdict::Kept);
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        for (const std::uint32_t i : piece.indices) {
            sum += points.col(i);
            EXPECT_TRUE(piece.box.contains(Eigen::Vector3f(points.col(i))));
        }
        EXPECT_TRUE(piece.centroid.isApprox(sum / static_cast<float>(piece.indices.size()), 1e-5f));
    }
    // Pieces the prefilter drops are left out: the first wall's largest side is 0.5 m, under a
    // 0.55 m minimum.
    prefilter.min_extent = 0.55f;
    const std::vector<SegmentedCluster> large = split_cluster(points, cluster, tighter, prefilter);
    ASSERT_EQ(large.size(), 1u);
    EXPECT_EQ(large[0].indices.size(), second_and_third);
    // A tolerance that keeps the walls together leaves one piece: no split.
    tighter.tolerance = 0.08f;
    EXPECT_TRUE(split_cluster(points, cluster, tighter, BoxPrefilterParams{}).empty());
}

TEST(NeighbouringClusterPairs, ClustersSideBySideArePairedWithinTheGap) {
    const auto cluster = [](Eigen::Vector3f low, Eigen::Vector3f high, PrefilterVerdict verdict) {
        SegmentedCluster made;
        made.box = Eigen::AlignedBox3f(low, high);
        made.verdict = verdict;
        return made;
    };
    const std::vector<SegmentedCluster> clusters{
        cluster({0, 0, 0}, {0.4f, 0.4f, 0.75f}, PrefilterVerdict::Kept),           // a chair's back
        cluster({0.55f, 0, 0}, {0.9f, 0.4f, 0.5f}, PrefilterVerdict::Kept),        // its seat, 15 cm away
        cluster({2.0f, 0, 0}, {2.4f, 0.4f, 0.5f}, PrefilterVerdict::Kept),         // 1.1 m away
        cluster({0, 0.5f, 0}, {0.1f, 0.6f, 0.1f}, PrefilterVerdict::TooSmall),     // a stray, 10 cm from the back
        cluster({0.15f, 0.5f, 0}, {0.25f, 0.6f, 0.1f}, PrefilterVerdict::TooSmall),  // another, 5 cm from it
        cluster({-4.0f, -2.0f, 0}, {-0.2f, 0, 2.5f}, PrefilterVerdict::TooLarge)}; // a wall 20 cm behind
    const BoxPrefilterParams prefilter;
    EXPECT_EQ(neighbouring_cluster_pairs(clusters, 0.2f, prefilter),
              (std::vector<ClusterPair>{{0, 1}, {0, 3}, {0, 4}}));
    // Two clusters the prefilter drops alone are not paired with each other, a wall never.
    EXPECT_EQ(neighbouring_cluster_pairs(clusters, 0.05f, prefilter), std::vector<ClusterPair>{});
    // A pair whose joint box the prefilter would drop: 0.9 m across, past a 0.8 m limit.
    BoxPrefilterParams narrow;
    narrow.max_extent = 0.8f;
    EXPECT_EQ(neighbouring_cluster_pairs(clusters, 0.2f, narrow), (std::vector<ClusterPair>{{0, 3}, {0, 4}}));
    EXPECT_THROW(neighbouring_cluster_pairs(clusters, -0.1f, prefilter), std::invalid_argument);
    EXPECT_THROW(neighbouring_cluster_pairs(clusters, std::numeric_limits<float>::quiet_NaN(), prefilter),
                 std::invalid_argument);
}

TEST(StackedClusterPairs, BadParamsAreRefusedNamingThem) {
    const StackedScene scene;
    for (const auto& [params, name] : std::vector<std::pair<StackingParams, std::string>>{
             {{-0.01f, 0.5, 0.05f}, "max_height_overlap"},
             {{0.05f, 0.0, 0.05f}, "min_share_within"},
             {{0.05f, 1.5, 0.05f}, "min_share_within"},
             {{0.05f, 0.5, std::numeric_limits<float>::quiet_NaN()}, "footprint_margin"}}) {
        try {
            stacked_cluster_pairs(scene.points, scene.clusters, params, {});
            ADD_FAILURE() << name;
        } catch (const std::invalid_argument& error) {
            EXPECT_NE(std::string(error.what()).find(name), std::string::npos) << error.what();
        }
    }
}

}  // namespace
}  // namespace vpod
