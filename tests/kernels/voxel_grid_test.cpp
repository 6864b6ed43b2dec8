#include "vpod/kernels/voxel_grid.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <array>
#include <cmath>
#include <map>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

Points random_cloud(std::size_t n, float extent, unsigned seed) {
    std::mt19937 random(seed);
    std::uniform_real_distribution<float> coordinate(-extent, extent);
    Points points(3, static_cast<Eigen::Index>(n));
    for (Eigen::Index i = 0; i < points.cols(); ++i) points.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), coordinate(random));
    return points;
}

TEST(VoxelGrid, EmptyAndAllNaNGiveNoCentroids) {
    EXPECT_EQ(voxel_grid(Points(3, 0)).cols(), 0);
    Points nan_cloud = Points::Constant(3, 4, kNaN);
    const VoxelGridResult result = voxel_grid_labeled(nan_cloud);
    EXPECT_EQ(result.centroids.cols(), 0);
    EXPECT_EQ(result.voxel_of_point, std::vector<std::uint32_t>(4, kNoVoxel));
}

TEST(VoxelGrid, OnePointIsItsOwnCentroid) {
    Points one(3, 1);
    one << 1.234f, -5.5f, 0.001f;
    const Points out = voxel_grid(one);
    ASSERT_EQ(out.cols(), 1);
    EXPECT_EQ(out.col(0), one.col(0));
}

TEST(VoxelGrid, CentroidsOnAKnownGridInXFastestOrder) {
    // Two points in each of four voxels of a 0.5 m grid, listed in scrambled order.
    Points points(3, 8);
    points << 0.6f, 0.1f, 0.2f, 0.7f, 0.1f, 0.3f, 0.1f, 0.3f,  //
        0.1f, 0.1f, 0.6f, 0.1f, 0.1f, 0.6f, 0.1f, 0.1f,         //
        0.1f, 0.1f, 0.1f, 0.1f, 0.6f, 0.1f, 0.8f, 0.1f;
    const VoxelGridResult result = voxel_grid_labeled(points, {.leaf_size = 0.5f});
    ASSERT_EQ(result.centroids.cols(), 4);
    // Voxels (0,0,0), (1,0,0), (0,1,0), (0,0,1) in ascending linear index.
    EXPECT_TRUE(result.centroids.col(0).isApprox(Eigen::Vector3f(0.2f, 0.1f, 0.1f)));
    EXPECT_TRUE(result.centroids.col(1).isApprox(Eigen::Vector3f(0.65f, 0.1f, 0.1f)));
    EXPECT_TRUE(result.centroids.col(2).isApprox(Eigen::Vector3f(0.25f, 0.6f, 0.1f)));
    EXPECT_TRUE(result.centroids.col(3).isApprox(Eigen::Vector3f(0.1f, 0.1f, 0.7f)));
    EXPECT_EQ(result.voxel_of_point, (std::vector<std::uint32_t>{1, 0, 2, 1, 3, 2, 3, 0}));
}

TEST(VoxelGrid, NaNPointsAreSkippedAndUnlabelled) {
    Points points(3, 3);
    points << 0.1f, kNaN, 0.3f, 0.1f, 0.0f, 0.1f, 0.1f, 0.0f, 0.1f;
    const VoxelGridResult result = voxel_grid_labeled(points, {.leaf_size = 1.0f});
    ASSERT_EQ(result.centroids.cols(), 1);
    EXPECT_TRUE(result.centroids.col(0).isApprox(Eigen::Vector3f(0.2f, 0.1f, 0.1f)));
    EXPECT_EQ(result.voxel_of_point, (std::vector<std::uint32_t>{0, kNoVoxel, 0}));
}

TEST(VoxelGrid, DuplicatesCollapseToOnePoint) {
    const Points points = Eigen::Vector3f(2.0f, 3.0f, 4.0f).replicate(1, 10);
    const Points out = voxel_grid(points);
    ASSERT_EQ(out.cols(), 1);
    EXPECT_EQ(out.col(0), Eigen::Vector3f(2.0f, 3.0f, 4.0f));
}

TEST(VoxelGrid, MinPointsPerVoxelDropsSparseVoxels) {
    Points points(3, 4);
    points << 0.1f, 0.2f, 0.3f, 5.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f;
    const VoxelGridResult result = voxel_grid_labeled(points, {.leaf_size = 1.0f, .min_points_per_voxel = 2});
    ASSERT_EQ(result.centroids.cols(), 1);
    EXPECT_EQ(result.voxel_of_point[3], kNoVoxel);
}

TEST(VoxelGrid, BoundaryPointGoesToTheFloorOfItsScaledCoordinate) {
    // 0.3f * (1 / 0.1f) rounds to exactly 3, so 0.3 is in cell 3 with 0.35, not with 0.25.
    Points points(3, 3);
    points << 0.25f, 0.3f, 0.35f, 0, 0, 0, 0, 0, 0;
    const VoxelGridResult result = voxel_grid_labeled(points, {.leaf_size = 0.1f});
    ASSERT_EQ(result.centroids.cols(), 2);
    EXPECT_EQ(result.voxel_of_point, (std::vector<std::uint32_t>{0, 1, 1}));
}

TEST(VoxelGrid, KilometreCloudsAtOneCentimetreDoNotOverflow) {
    // 2 km x 2 km x 100 m at 1 cm is 4e12 voxels: past PCL's 32-bit index, fine in 64 bits.
    Points points(3, 4);
    points << 0.0f, 2000.0f, 0.005f, 1000.0f, 0.0f, 2000.0f, 0.0f, 1000.0f, 0.0f, 100.0f, 0.0f, 50.0f;
    const VoxelGridResult result = voxel_grid_labeled(points);
    ASSERT_EQ(result.centroids.cols(), 3);
    EXPECT_EQ(result.voxel_of_point, (std::vector<std::uint32_t>{0, 2, 0, 1}));
    EXPECT_TRUE(result.centroids.col(0).isApprox(Eigen::Vector3f(0.0025f, 0.0f, 0.0f)));
    EXPECT_EQ(result.centroids.col(2), Eigen::Vector3f(2000.0f, 2000.0f, 100.0f));
}

TEST(VoxelGrid, GridsPastSixtyFourBitsAreRefused) {
    Points points(3, 2);
    points << -3e7f, 3e7f, -3e7f, 3e7f, -3e7f, 3e7f;
    EXPECT_THROW(voxel_grid(points, {.leaf_size = 1e-4f}), std::invalid_argument);
}

TEST(VoxelGrid, CoordinatesPastTheIntegerRangeAreRefusedNotWrapped) {
    // Voxel indices up to 2^62 in magnitude work, even from -4e16 to 4e16 m at 1 cm (8e18
    // voxels along x, near int64's end); strays past them (9.2e16 m, FLT_MAX sentinels) are a
    // clear error, never a wrapped index.
    Points near(3, 2);
    near << -4e16f, 4e16f, 0.0f, 0.0f, 0.0f, 0.0f;
    EXPECT_EQ(voxel_grid_labeled(near).voxel_of_point, (std::vector<std::uint32_t>{0, 1}));
    for (const float far : {9.2e16f, -9.2e16f, std::numeric_limits<float>::max(), -std::numeric_limits<float>::max()}) {
        Points points = Points::Zero(3, 3);
        points(0, 1) = far;
        EXPECT_THROW(voxel_grid(points), std::invalid_argument) << far;
        points(0, 1) = 0.0f;
        points(2, 2) = far;
        EXPECT_THROW(voxel_grid_labeled(points), std::invalid_argument) << far;
    }
}

TEST(VoxelGrid, BadLeafSizesAreRefused) {
    const Points points = random_cloud(10, 1.0f, 1);
    EXPECT_THROW(voxel_grid(points, {.leaf_size = 0.0f}), std::invalid_argument);
    EXPECT_THROW(voxel_grid(points, {.leaf_size = -1.0f}), std::invalid_argument);
    EXPECT_THROW(voxel_grid(points, {.leaf_size = kNaN}), std::invalid_argument);
}

TEST(VoxelGrid, EveryPointIsInsideItsVoxel) {
    const Points points = random_cloud(50000, 2.0f, 7);
    const VoxelGridResult result = voxel_grid_labeled(points, {.leaf_size = 0.05f});
    std::vector<std::size_t> members(static_cast<std::size_t>(result.centroids.cols()), 0);
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const std::uint32_t v = result.voxel_of_point[static_cast<std::size_t>(i)];
        ASSERT_NE(v, kNoVoxel);
        ++members[v];
        // A point and its voxel's centroid share the voxel, so they are less than a leaf apart per axis.
        EXPECT_LT((points.col(i) - result.centroids.col(v)).cwiseAbs().maxCoeff(), 0.05f);
    }
    for (std::size_t count : members) EXPECT_GT(count, 0u);
}

TEST(VoxelGrid, AgreesWithTheDefinitionWhateverTheLanesHold) {
    // Non-finite coordinates scattered one at a time through the groups of four points the key
    // pass reads together, negative coordinates, and a count that is not a multiple of four.
    Points points = random_cloud(4003, 0.2f, 7);
    std::mt19937 random(8);
    std::uniform_int_distribution<Eigen::Index> column(0, points.cols() - 1);
    std::uniform_int_distribution<int> axis(0, 2);
    for (int i = 0; i < 300; ++i) points(axis(random), column(random)) = i % 3 == 0 ? std::numeric_limits<float>::infinity() : kNaN;
    const float leaf = 0.01f, inverse_leaf = 1.0f / leaf;
    // Voxels ordered z, then y, then x (PCL's linear index order); points summed in index order.
    std::map<std::array<std::int64_t, 3>, std::pair<Eigen::Vector3f, int>> voxels;
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const Eigen::Vector3f p = points.col(i);
        if (!p.allFinite()) continue;
        const std::array<std::int64_t, 3> zyx{static_cast<std::int64_t>(std::floor(p.z() * inverse_leaf)),
                                              static_cast<std::int64_t>(std::floor(p.y() * inverse_leaf)),
                                              static_cast<std::int64_t>(std::floor(p.x() * inverse_leaf))};
        auto& [sum, count] = voxels.try_emplace(zyx, Eigen::Vector3f::Zero(), 0).first->second;
        sum += p;
        ++count;
    }
    const Points centroids = voxel_grid(points, {.leaf_size = leaf});
    ASSERT_EQ(static_cast<std::size_t>(centroids.cols()), voxels.size());
    Eigen::Index v = 0;
    for (const auto& [cell, voxel] : voxels) {
        const Eigen::Vector3f expected = voxel.first / static_cast<float>(voxel.second);
        EXPECT_EQ(centroids.col(v), expected) << "voxel " << v;
        ++v;
    }
}

TEST(VoxelGrid, SameResultOnOneAndTwoThreads) {
    const Points points = random_cloud(200000, 3.0f, 3);
    VoxelGridResult one, two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = voxel_grid_labeled(points);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = voxel_grid_labeled(points);
    }
    EXPECT_EQ(one.voxel_of_point, two.voxel_of_point);
    EXPECT_TRUE(one.centroids == two.centroids);
}

}  // namespace
}  // namespace vpod
