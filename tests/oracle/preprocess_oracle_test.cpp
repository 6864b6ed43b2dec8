// PCL 1.13 as the oracle for the preprocessing kernels: pcl::VoxelGrid (same centroids in the
// same order, to float precision), StatisticalOutlierRemoval and RadiusOutlierRemoval (the same
// kept indices) and EuclideanClusterExtraction (the same partition, compared as sets of sets), on
// PCL's test clouds with NaN removed and on generated ones. Each test prints its agreement.

#include "vpod/io/cloud_io.hpp"
#include "vpod/kernels/clustering.hpp"
#include "vpod/kernels/outlier_removal.hpp"
#include "vpod/kernels/voxel_grid.hpp"

#include "pcl_test_clouds.hpp"

#include <pcl/filters/radius_outlier_removal.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace vpod {
namespace {

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

PclCloud::Ptr to_pcl(const Points& points, bool is_dense = true) {
    PclCloud::Ptr cloud(new PclCloud);
    cloud->resize(static_cast<std::size_t>(points.cols()));
    for (Eigen::Index i = 0; i < points.cols(); ++i) (*cloud)[static_cast<std::size_t>(i)].getVector3fMap() = points.col(i);
    cloud->width = static_cast<std::uint32_t>(points.cols());
    cloud->height = 1;
    cloud->is_dense = is_dense;
    return cloud;
}

/// Points on the faces of a few boxes with noise and scattered strays: a generated scene.
Points generated_scene(unsigned seed) {
    std::mt19937 random(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::normal_distribution<float> noise(0.0f, 0.003f);
    Points points(3, 60000);
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const int box = static_cast<int>(i % 6);
        const Eigen::Vector3f origin(0.7f * static_cast<float>(box), 0.3f * static_cast<float>(box % 2), 0.0f);
        Eigen::Vector3f p(unit(random) * 0.5f, unit(random) * 0.4f, unit(random) * 0.8f);
        p[static_cast<int>(i % 3)] = (i % 2 == 0) ? 0.0f : p[static_cast<int>(i % 3)];
        if (i % 97 == 0) p += Eigen::Vector3f(unit(random), unit(random), unit(random));
        points.col(i) = origin + p + Eigen::Vector3f(noise(random), noise(random), noise(random));
    }
    return points;
}

std::vector<std::string> real_clouds() { return {"office1", "cturtle", "milk", "five_people", "table_scene_mug_stereo_textured"}; }

Indices to_indices(const pcl::Indices& indices) { return Indices(indices.begin(), indices.end()); }

void expect_same_voxel_grid(const std::string& name, const Points& points, float leaf) {
    pcl::VoxelGrid<pcl::PointXYZ> filter;
    filter.setInputCloud(to_pcl(points));
    filter.setLeafSize(leaf, leaf, leaf);
    PclCloud expected;
    filter.filter(expected);
    if (expected.size() == static_cast<std::size_t>(points.cols())) {
        std::cout << "[oracle] voxel_grid " << name << " leaf " << leaf << ": PCL's 32-bit grid overflowed, skipped\n";
        return;
    }
    const VoxelGridResult result = voxel_grid_labeled(points, {.leaf_size = leaf});
    const Points& actual = result.centroids;
    std::vector<std::size_t> members(static_cast<std::size_t>(actual.cols()), 0);
    for (const std::uint32_t v : result.voxel_of_point) ++members[v];
    ASSERT_EQ(static_cast<std::size_t>(actual.cols()), expected.size()) << name;
    std::size_t identical = 0;
    float worst = 0.0f;
    for (Eigen::Index v = 0; v < actual.cols(); ++v) {
        const Eigen::Vector3f reference = expected[static_cast<std::size_t>(v)].getVector3fMap();
        const float error = (actual.col(v) - reference).cwiseAbs().maxCoeff();
        // PCL sums a voxel's points in the order of its unstable integer sort, vpod in index
        // order: the centroids may differ by the rounding of an n-term float sum.
        const float allowed = 2.0f * static_cast<float>(members[static_cast<std::size_t>(v)]) * 0x1p-24f *
                              std::max(0.01f, reference.cwiseAbs().maxCoeff());
        ASSERT_LE(error, allowed) << name << " voxel " << v;
        worst = std::max(worst, error);
        identical += actual.col(v) == reference ? 1 : 0;
    }
    std::cout << "[oracle] voxel_grid " << name << " (" << points.cols() << " points, leaf " << leaf << "): " << actual.cols()
              << " centroids in PCL's order, " << identical << " bit-identical, max |diff| " << worst << " m\n";
}

TEST(PreprocessOracle, VoxelGridMatchesPcl) {
    for (const std::string& name : real_clouds())
        for (const float leaf : {0.01f, 0.03f}) expect_same_voxel_grid(name, test::finite_pcl_test_cloud(name), leaf);
    expect_same_voxel_grid("generated", generated_scene(1), 0.01f);
}

TEST(PreprocessOracle, StatisticalOutlierRemovalMatchesPcl) {
    for (const std::string& name : real_clouds())
        for (const auto& [k, multiplier] : {std::pair{50u, 1.0}, std::pair{8u, 0.5}}) {
            const Points points = test::finite_pcl_test_cloud(name);
            pcl::StatisticalOutlierRemoval<pcl::PointXYZ> filter;
            filter.setInputCloud(to_pcl(points));
            filter.setMeanK(static_cast<int>(k));
            filter.setStddevMulThresh(multiplier);
            pcl::Indices expected;
            filter.filter(expected);
            const Indices actual = statistical_outlier_removal(points, {.mean_k = k, .std_multiplier = multiplier});
            EXPECT_EQ(actual, to_indices(expected)) << name << " k " << k;
            std::cout << "[oracle] SOR " << name << " (" << points.cols() << " points, k " << k << ", std " << multiplier
                      << "): vpod keeps " << actual.size() << ", PCL keeps " << expected.size() << "\n";
        }
}

TEST(PreprocessOracle, RadiusOutlierRemovalMatchesPclOnNonDenseClouds) {
    std::vector<std::pair<std::string, Points>> clouds;
    for (const std::string& name : real_clouds()) clouds.emplace_back(name, test::finite_pcl_test_cloud(name));
    clouds.emplace_back("generated", generated_scene(2));
    for (const auto& [name, points] : clouds)
        for (const auto& [radius, neighbors] : {std::pair{0.01f, 5u}, std::pair{0.03f, 20u}}) {
            // is_dense = false selects PCL's radius-search rule (strict <), which vpod follows.
            pcl::RadiusOutlierRemoval<pcl::PointXYZ> filter;
            filter.setInputCloud(to_pcl(points, false));
            filter.setRadiusSearch(radius);
            filter.setMinNeighborsInRadius(static_cast<int>(neighbors));
            pcl::Indices expected;
            filter.filter(expected);
            const Indices actual = radius_outlier_removal(points, {.radius = radius, .min_neighbors = neighbors});
            EXPECT_EQ(actual, to_indices(expected)) << name << " r " << radius;
            std::cout << "[oracle] ROR " << name << " (" << points.cols() << " points, r " << radius << ", min " << neighbors
                      << "): vpod keeps " << actual.size() << ", PCL keeps " << expected.size() << "\n";
        }
}

std::set<Indices> pcl_clusters(const Points& points, const ClusteringParams& params) {
    const PclCloud::Ptr cloud = to_pcl(points);
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>(false));
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
    extraction.setClusterTolerance(params.tolerance);
    extraction.setMinClusterSize(static_cast<pcl::uindex_t>(params.min_points));
    extraction.setMaxClusterSize(static_cast<pcl::uindex_t>(std::min<std::size_t>(params.max_points, 0xffffffffu)));
    extraction.setSearchMethod(tree);
    extraction.setInputCloud(cloud);
    std::vector<pcl::PointIndices> found;
    extraction.extract(found);
    std::set<Indices> clusters;
    for (const pcl::PointIndices& cluster : found) clusters.insert(Indices(cluster.indices.begin(), cluster.indices.end()));
    return clusters;
}

void expect_same_clusters(const std::string& name, const Points& points, const ClusteringParams& params) {
    const std::set<Indices> expected = pcl_clusters(points, params);
    const std::vector<Indices> actual = euclidean_clusters(points, params);
    for (std::size_t c = 1; c < actual.size(); ++c) EXPECT_GE(actual[c - 1].size(), actual[c].size());
    EXPECT_EQ(std::set<Indices>(actual.begin(), actual.end()), expected) << name << " tolerance " << params.tolerance;
    std::size_t clustered = 0;
    for (const Indices& cluster : actual) clustered += cluster.size();
    std::cout << "[oracle] clusters " << name << " (" << points.cols() << " points, tol " << params.tolerance << ", min "
              << params.min_points << "): vpod " << actual.size() << " clusters / " << clustered << " points, PCL "
              << expected.size() << " clusters\n";
}

TEST(PreprocessOracle, EuclideanClustersMatchPcl) {
    for (const std::string& name : real_clouds()) {
        const Points downsampled = voxel_grid(test::finite_pcl_test_cloud(name), {.leaf_size = 0.01f});
        expect_same_clusters(name + "_1cm", downsampled, {.tolerance = 0.10f, .min_points = 100});
        expect_same_clusters(name + "_1cm", downsampled, {.tolerance = 0.02f, .min_points = 10, .max_points = 5000});
    }
    expect_same_clusters("milk", test::finite_pcl_test_cloud("milk"), {.tolerance = 0.005f, .min_points = 1});
    expect_same_clusters("generated", generated_scene(3), {.tolerance = 0.01f, .min_points = 1});
    expect_same_clusters("generated", generated_scene(3), {.tolerance = 0.05f, .min_points = 50});
    Points line(3, 5);
    line << 0.0f, 0.5f, 1.0f, 1.5f, 2.0f, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0;
    expect_same_clusters("line", line, {.tolerance = 0.5f, .min_points = 1});
    expect_same_clusters("line", line, {.tolerance = 0.5000001f, .min_points = 1});
}

}  // namespace
}  // namespace vpod
