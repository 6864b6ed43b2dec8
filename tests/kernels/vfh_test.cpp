// VFH: hand-computed histograms of tiny clusters, the block sums PCL's normalisation implies,
// the f2/f3 range quirk, invalid clusters, batches and thread-count independence.
#include "vpod/kernels/vfh.hpp"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Cluster {
    Points points;
    Eigen::Matrix3Xf normals;
};

/// A noisy half-sphere shell of radius 0.1 m at `centre` with outward normals.
Cluster sphere_shell(int count, const Eigen::Vector3f& centre, std::mt19937& random) {
    std::normal_distribution<float> gaussian(0.0f, 1.0f);
    Cluster cluster{Points(3, count), Eigen::Matrix3Xf(3, count)};
    for (int i = 0; i < count; ++i) {
        Eigen::Vector3f direction(gaussian(random), gaussian(random), gaussian(random));
        direction.normalize();
        direction.x() = -std::abs(direction.x());
        cluster.points.col(i) = centre + 0.1f * direction;
        cluster.normals.col(i) = direction;
    }
    return cluster;
}

float block_sum(const VfhHistogram& histogram, std::size_t first, std::size_t count) {
    return std::accumulate(histogram.begin() + first, histogram.begin() + first + count, 0.0f);
}

void expect_finite(const VfhHistogram& histogram) {
    for (float bin : histogram) EXPECT_TRUE(std::isfinite(bin));
}

/// Two points 1 m apart along x with upward normals, worked out by hand from PCL's formulas:
/// every pair has f1 = f2 = f3 = 0, hence bin 22 of each block (floor(45 * pi / 2pi)).
Cluster two_points() {
    Cluster cluster{Points(3, 2), Eigen::Matrix3Xf(3, 2)};
    cluster.points << 0, 1, 0, 0, 0, 0;
    cluster.normals << 0, 0, 0, 0, 1, 1;
    return cluster;
}

TEST(Vfh, TwoPointsByHand) {
    const Cluster cluster = two_points();
    VfhParams params;
    params.viewpoint = Eigen::Vector3f(0.5f, 0.0f, 1.0f);
    const VfhHistogram histogram = compute_vfh(cluster.points, cluster.normals, params);
    VfhHistogram expected{};
    // Increment 100 / (N - 1) = 100, two pairs.
    expected[22] = expected[45 + 22] = expected[90 + 22] = 200.0f;
    // The computed centroid has w = 1: the view direction (0, 0, 1, -1) / sqrt 2 gives cosine
    // 0.7071, alpha 0.8536, bin floor(109.25); increment 100 / N = 50.
    expected[180 + 109] = 100.0f;
    EXPECT_EQ(histogram, expected);

    // A given centroid has w = 0: cosine 1, alpha 1, bin 128 clamped to 127.
    params.centroid = Eigen::Vector3f(0.5f, 0.0f, 0.0f);
    const VfhHistogram given = compute_vfh(cluster.points, cluster.normals, params);
    expected[180 + 109] = 0.0f;
    expected[307] = 100.0f;
    EXPECT_EQ(given, expected);
}

TEST(Vfh, SizeBlockByHand) {
    const Cluster cluster = two_points();
    VfhParams params;
    params.fill_size_component = true;
    // Both points are 0.5 m from the centroid: 50 cm, clamped to the last bin.
    EXPECT_EQ(compute_vfh(cluster.points, cluster.normals, params)[179], 200.0f);
    // Normalised by the 4-D distance sqrt(0.5^2 + 1) of the w = 1 centroid: bin floor(20.12).
    params.normalize_distances = true;
    EXPECT_EQ(compute_vfh(cluster.points, cluster.normals, params)[135 + 20], 200.0f);
    // With the same centroid given (w = 0) the normaliser is 0.5 m: bin 45, clamped to 44.
    params.centroid = Eigen::Vector3f(0.5f, 0.0f, 0.0f);
    EXPECT_EQ(compute_vfh(cluster.points, cluster.normals, params)[179], 200.0f);
    // Raw counts without bin normalisation.
    params.normalize_bins = false;
    const VfhHistogram counts = compute_vfh(cluster.points, cluster.normals, params);
    EXPECT_EQ(counts[179], 2.0f);
    EXPECT_EQ(counts[22], 2.0f);
    EXPECT_EQ(block_sum(counts, 180, 128), 2.0f);
}

TEST(Vfh, PointAtTheCentroidIsSkippedButStillCounted) {
    // The middle point coincides with the centroid: M = 2 pairs of N = 3 points, so each shape
    // block sums to 100 * 2 / 2 while the viewpoint block still sums to 100.
    Cluster cluster{Points(3, 3), Eigen::Matrix3Xf(3, 3)};
    cluster.points << -1, 0, 1, 0, 0, 0, 0, 0, 0;
    cluster.normals << 0, 0, 0, 0, 0, 0, 1, 1, 1;
    const VfhHistogram histogram = compute_vfh(cluster.points, cluster.normals);
    EXPECT_EQ(histogram[22], 100.0f);
    EXPECT_EQ(block_sum(histogram, 0, 45), 100.0f);
    EXPECT_FLOAT_EQ(block_sum(histogram, 180, 128), 100.0f);
}

TEST(Vfh, BlockSumsAndRanges) {
    std::mt19937 random(1);
    const Cluster cluster = sphere_shell(500, Eigen::Vector3f(1.0f, 0.2f, 0.1f), random);
    for (bool size : {false, true})
        for (bool normalize_distances : {false, true}) {
            VfhParams params;
            params.fill_size_component = size;
            params.normalize_distances = normalize_distances;
            const VfhHistogram histogram = compute_vfh(cluster.points, cluster.normals, params);
            expect_finite(histogram);
            const float shape_mass = 100.0f * 500.0f / 499.0f;
            for (std::size_t block = 0; block < 3; ++block)
                EXPECT_NEAR(block_sum(histogram, 45 * block, 45), shape_mass, 5e-3f) << block;
            EXPECT_NEAR(block_sum(histogram, 135, 45), size ? shape_mass : 0.0f, 5e-3f);
            EXPECT_NEAR(block_sum(histogram, 180, 128), 100.0f, 1e-3f);
            // Cosines mapped as if they were angles reach only bins 15-29 of f2 and f3.
            for (std::size_t block : {1u, 2u})
                for (std::size_t bin = 0; bin < 45; ++bin) {
                    if (bin < 15 || bin > 29) {
                        EXPECT_EQ(histogram[45 * block + bin], 0.0f) << block << " " << bin;
                    }
                }
            if (!size) {
                for (std::size_t bin = 135; bin < 180; ++bin) EXPECT_EQ(histogram[bin], 0.0f);
            }
        }
}

TEST(Vfh, InvalidEntriesAreSkipped) {
    std::mt19937 random(2);
    const Cluster clean = sphere_shell(300, Eigen::Vector3f(0.0f, 0.0f, 1.0f), random);
    Cluster dirty{Points(3, 303), Eigen::Matrix3Xf(3, 303)};
    dirty.points << clean.points, Eigen::Vector3f(kNaN, 0, 0), Eigen::Vector3f(1, 1, 1),
        Eigen::Vector3f(2, 2, 2);
    dirty.normals << clean.normals, Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(kNaN, kNaN, kNaN),
        Eigen::Vector3f::Zero();
    VfhParams params;
    params.fill_size_component = true;
    EXPECT_EQ(compute_vfh(dirty.points, dirty.normals, params),
              compute_vfh(clean.points, clean.normals, params));
}

TEST(Vfh, RefusesInvalidClusters) {
    const Cluster cluster = two_points();
    EXPECT_THROW(compute_vfh(Points(3, 0), Eigen::Matrix3Xf(3, 0)), std::invalid_argument);
    EXPECT_THROW(compute_vfh(cluster.points, cluster.normals, Indices{1}), std::invalid_argument);
    EXPECT_THROW(compute_vfh(cluster.points, cluster.normals, Indices{0, 2}), std::out_of_range);
    EXPECT_THROW(compute_vfh(cluster.points, cluster.normals.leftCols(1)), std::invalid_argument);
    Eigen::Matrix3Xf nan_normal = cluster.normals;
    nan_normal(1, 1) = kNaN;
    try {
        compute_vfh(cluster.points, nan_normal);
        ADD_FAILURE() << "a cluster with one valid point was accepted";
    } catch (const std::invalid_argument& error) {
        EXPECT_NE(std::string(error.what()).find("VFH of an invalid cluster"), std::string::npos)
            << error.what();
    }
    EXPECT_THROW(compute_vfh(Points::Constant(3, 10, kNaN), Eigen::Matrix3Xf::Constant(3, 10, 1.0f)),
                 std::invalid_argument);
    EXPECT_THROW(compute_vfh(cluster.points, Eigen::Matrix3Xf::Zero(3, 2)), std::invalid_argument);
    VfhParams bad;
    bad.centroid = Eigen::Vector3f(kNaN, 0, 0);
    EXPECT_THROW(compute_vfh(cluster.points, cluster.normals, bad), std::invalid_argument);
    bad = {};
    bad.viewpoint.z() = std::numeric_limits<float>::infinity();
    EXPECT_THROW(compute_vfh(cluster.points, cluster.normals, bad), std::invalid_argument);
}

TEST(Vfh, DuplicatePointsAndOpposedNormalsStayFinite) {
    // All points equal: every pair is degenerate, only the viewpoint block is filled.
    const Points same = Points::Constant(3, 10, 0.5f);
    Eigen::Matrix3Xf up = Eigen::Matrix3Xf::Zero(3, 10);
    up.row(2).setOnes();
    const VfhHistogram flat = compute_vfh(same, up);
    expect_finite(flat);
    EXPECT_EQ(block_sum(flat, 0, 180), 0.0f);
    EXPECT_FLOAT_EQ(block_sum(flat, 180, 128), 100.0f);
    // Opposed normals average to a zero centroid normal.
    Eigen::Matrix3Xf opposed = up;
    opposed.row(2).tail(5).setConstant(-1.0f);
    Points spread = same;
    spread.row(0).setLinSpaced(0.0f, 1.0f);
    expect_finite(compute_vfh(spread, opposed));
}

TEST(Vfh, BatchMatchesSinglesForAnyThreadCount) {
    std::mt19937 random(4);
    const Cluster big = sphere_shell(60000, Eigen::Vector3f(1, 2, 0.5f), random);
    std::vector<Indices> clusters(7);
    for (std::uint32_t i = 0; i < 60000; ++i) clusters[i % 7 == 0 ? 0 : 1 + i % 6].push_back(i);
    VfhParams params;
    params.fill_size_component = true;
    params.normalize_distances = true;

    std::vector<VfhHistogram> one, two;
    VfhHistogram whole_one, whole_two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = compute_vfhs(big.points, big.normals, clusters, params);
        whole_one = compute_vfh(big.points, big.normals, params);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = compute_vfhs(big.points, big.normals, clusters, params);
        whole_two = compute_vfh(big.points, big.normals, params);
    }
    EXPECT_EQ(one, two);
    EXPECT_EQ(whole_one, whole_two);
    ASSERT_EQ(one.size(), clusters.size());
    for (std::size_t i = 0; i < clusters.size(); ++i)
        EXPECT_EQ(one[i], compute_vfh(big.points, big.normals, clusters[i], params)) << i;

    clusters[3] = {5};
    try {
        compute_vfhs(big.points, big.normals, clusters, params);
        ADD_FAILURE() << "a one-point cluster was accepted";
    } catch (const std::invalid_argument& error) {
        EXPECT_NE(std::string(error.what()).find("cluster 3"), std::string::npos) << error.what();
    }
}

}  // namespace
}  // namespace vpod
