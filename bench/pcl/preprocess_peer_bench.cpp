// The preprocessing kernels against their PCL 1.13 peers in the same binary and run: voxel grid
// (1 cm), statistical and radius outlier removal, Euclidean clustering (10 cm, at least 100
// points). vpod runs at 1 and 2 threads, PCL single-threaded. Pairs share a suffix:
// BM_VoxelGrid/vpod/office1/threads:1 against BM_VoxelGrid/pcl/office1. office1 is PCL's Kinect
// scan with its NaN points removed (254k points); synthetic is the seeded office laser scan
// (~170k points, floor and walls included); *_1cm is the cloud after the 1 cm voxel grid.

#include "vpod/io/cloud_io.hpp"
#include "vpod/kernels/clustering.hpp"
#include "vpod/kernels/outlier_removal.hpp"
#include "vpod/kernels/voxel_grid.hpp"

#include "../support/synthetic_office.hpp"
#include "pcl_cloud.hpp"

#include <pcl/filters/radius_outlier_removal.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace {

using vpod::Points;
using vpod::bench::PclCloud;

constexpr float kLeaf = 0.01f;
const vpod::StatisticalOutlierParams kSor{.mean_k = 50, .std_multiplier = 1.0};
const vpod::RadiusOutlierParams kRor{.radius = 0.02f, .min_neighbors = 5};
const vpod::ClusteringParams kClusters{.tolerance = 0.10f, .min_points = 100};

Points finite_office1() {
    const Points all = vpod::read_cloud(std::filesystem::path(VPOD_DATA_DIR) / "pcl" / "office1.pcd").points;
    vpod::Indices finite;
    for (Eigen::Index i = 0; i < all.cols(); ++i)
        if (all.col(i).allFinite()) finite.push_back(static_cast<std::uint32_t>(i));
    return vpod::select_points(all, finite);
}

/// Each data set once, with its PCL copy (unorganized, no NaN).
struct DataSet {
    Points points;
    PclCloud::Ptr cloud;
};

const DataSet& data(const std::string& name) {
    static std::map<std::string, DataSet> cache;
    if (auto found = cache.find(name); found != cache.end()) return found->second;
    Points points;
    if (name == "office1") points = finite_office1();
    else if (name == "synthetic") points = vpod::bench::synthetic_office_scan();
    else if (name == "office1_1cm") points = vpod::voxel_grid(data("office1").points, {.leaf_size = kLeaf});
    else points = vpod::voxel_grid(data("synthetic").points, {.leaf_size = kLeaf});
    PclCloud::Ptr cloud = vpod::bench::to_pcl(points);
    return cache.emplace(name, DataSet{std::move(points), cloud}).first->second;
}

void register_pair(const std::string& kernel, const std::string& set, std::function<std::size_t(const DataSet&)> vpod_run,
                   std::function<std::size_t(const DataSet&)> pcl_run, int pcl_iterations = 0) {
    for (const int threads : {1, 2}) {
        benchmark::RegisterBenchmark(("BM_" + kernel + "/vpod/" + set + "/threads:" + std::to_string(threads)).c_str(),
                                     [=](benchmark::State& state) {
                                         const DataSet& input = data(set);
                                         tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                                                   static_cast<std::size_t>(threads));
                                         std::size_t out = 0;
                                         for (auto _ : state) benchmark::DoNotOptimize(out = vpod_run(input));
                                         state.counters["points"] = static_cast<double>(input.points.cols());
                                         state.counters["out"] = static_cast<double>(out);
                                     })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    }
    auto* pcl_bench = benchmark::RegisterBenchmark(("BM_" + kernel + "/pcl/" + set).c_str(), [=](benchmark::State& state) {
        const DataSet& input = data(set);
        std::size_t out = 0;
        for (auto _ : state) benchmark::DoNotOptimize(out = pcl_run(input));
        state.counters["points"] = static_cast<double>(input.points.cols());
        state.counters["out"] = static_cast<double>(out);
    });
    pcl_bench->Unit(benchmark::kMillisecond)->UseRealTime();
    if (pcl_iterations > 0) pcl_bench->Iterations(pcl_iterations);
}

std::size_t vpod_voxel_grid(const DataSet& d) { return static_cast<std::size_t>(vpod::voxel_grid(d.points, {.leaf_size = kLeaf}).cols()); }

std::size_t pcl_voxel_grid(const DataSet& d) {
    pcl::VoxelGrid<pcl::PointXYZ> filter;
    filter.setInputCloud(d.cloud);
    filter.setLeafSize(kLeaf, kLeaf, kLeaf);
    PclCloud out;
    filter.filter(out);
    return out.size();
}

std::size_t vpod_sor(const DataSet& d) { return vpod::statistical_outlier_removal(d.points, kSor).size(); }

std::size_t pcl_sor(const DataSet& d) {
    pcl::StatisticalOutlierRemoval<pcl::PointXYZ> filter;
    filter.setInputCloud(d.cloud);
    filter.setMeanK(static_cast<int>(kSor.mean_k));
    filter.setStddevMulThresh(kSor.std_multiplier);
    pcl::Indices kept;
    filter.filter(kept);
    return kept.size();
}

std::size_t vpod_ror(const DataSet& d) { return vpod::radius_outlier_removal(d.points, kRor).size(); }

std::size_t pcl_ror(const DataSet& d) {
    // A non-dense copy selects PCL's radius-search rule, the one vpod implements.
    PclCloud::Ptr cloud(new PclCloud(*d.cloud));
    cloud->is_dense = false;
    pcl::RadiusOutlierRemoval<pcl::PointXYZ> filter;
    filter.setInputCloud(cloud);
    filter.setRadiusSearch(kRor.radius);
    filter.setMinNeighborsInRadius(static_cast<int>(kRor.min_neighbors));
    pcl::Indices kept;
    filter.filter(kept);
    return kept.size();
}

std::size_t vpod_clusters(const DataSet& d) { return vpod::euclidean_clusters(d.points, kClusters).size(); }

std::size_t pcl_clusters(const DataSet& d) {
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>(false));
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
    extraction.setClusterTolerance(kClusters.tolerance);
    extraction.setMinClusterSize(static_cast<pcl::uindex_t>(kClusters.min_points));
    extraction.setSearchMethod(tree);
    extraction.setInputCloud(d.cloud);
    std::vector<pcl::PointIndices> clusters;
    extraction.extract(clusters);
    return clusters.size();
}

const bool registered = [] {
    for (const std::string set : {"office1", "synthetic"}) {
        register_pair("VoxelGrid", set, vpod_voxel_grid, pcl_voxel_grid);
        register_pair("StatisticalOutlierRemoval", set, vpod_sor, pcl_sor);
        register_pair("RadiusOutlierRemoval", set, vpod_ror, pcl_ror);
    }
    for (const std::string set : {"office1_1cm", "synthetic_1cm"}) register_pair("EuclideanClusters", set, vpod_clusters, pcl_clusters);
    // PCL's radius search per point on the raw dense scans takes seconds: one iteration each.
    for (const std::string set : {"office1", "synthetic"}) register_pair("EuclideanClusters", set, vpod_clusters, pcl_clusters, 1);
    return true;
}();

}  // namespace
