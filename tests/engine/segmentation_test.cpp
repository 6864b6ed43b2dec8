// segment_scan: what happens to points no laser can have measured.
#include "vpod/engine/segmentation.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <stdexcept>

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

}  // namespace
}  // namespace vpod
