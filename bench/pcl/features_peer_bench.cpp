// Normals and VFH, vpod against PCL 1.13 in the same binary and run.
//
// Normals: BM_Normals/vpod/<set>/threads:{1,2} against BM_Normals/pcl/<set> (pcl::NormalEstimation,
// single-threaded, its default unsorted kd-tree) and BM_Normals/pcl_omp/<set>/threads:2
// (NormalEstimationOMP). Sets: office1 (NaN removed, full resolution, 254k points) and the
// synthetic office scan (~170k points), each with k = 10 and with radius 3 cm.
//
// ESF: BM_Esf/{vpod,pcl}/<set> over the VFH sets' clusters (points only, one thread each).
//
// VFH: BM_Vfh/... of one cluster (cturtle's octant below its mean, ~19k points, our radius-3-cm
// normals on both sides) and BM_Vfhs/... of many clusters (office1 cut into 25 cm cells with at
// least 100 points, our k = 10 normals). PCL's side extracts nothing inside the timing: each
// cluster is a ready PointCloud, as after pcl::ExtractIndices; its time includes the kd-tree
// VFHEstimation builds on every input although VFH never searches it.

#include "vpod/io/cloud_io.hpp"
#include "vpod/kernels/esf.hpp"
#include "vpod/kernels/normals.hpp"
#include "vpod/kernels/vfh.hpp"

#include "../support/synthetic_office.hpp"
#include "pcl_cloud.hpp"

#include <pcl/features/esf.h>
#include <pcl/features/normal_3d.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/features/vfh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace {

using vpod::Points;
using vpod::bench::PclCloud;
using vpod::bench::to_pcl;
using PclNormals = pcl::PointCloud<pcl::Normal>;

Points finite_points(const std::string& stem) {
    const Points all =
        vpod::read_cloud(std::filesystem::path(VPOD_DATA_DIR) / "pcl" / (stem + ".pcd")).points;
    vpod::Indices finite;
    for (Eigen::Index i = 0; i < all.cols(); ++i)
        if (all.col(i).allFinite()) finite.push_back(static_cast<std::uint32_t>(i));
    return vpod::select_points(all, finite);
}

PclNormals::Ptr to_pcl_normals(const Eigen::Matrix3Xf& normals) {
    PclNormals::Ptr cloud(new PclNormals);
    cloud->resize(static_cast<std::size_t>(normals.cols()));
    for (Eigen::Index i = 0; i < normals.cols(); ++i)
        (*cloud)[static_cast<std::size_t>(i)] = pcl::Normal(normals(0, i), normals(1, i), normals(2, i));
    cloud->width = static_cast<std::uint32_t>(normals.cols());
    cloud->height = 1;
    cloud->is_dense = true;
    return cloud;
}

// ---- normals ---------------------------------------------------------------------------------

struct NormalSet {
    Points points;
    PclCloud::Ptr cloud;
    vpod::NormalParams params;
};

const NormalSet& normal_set(const std::string& name) {
    static std::map<std::string, NormalSet> cache;
    if (auto found = cache.find(name); found != cache.end()) return found->second;
    const bool office1 = name.starts_with("office1");
    Points points = office1 ? finite_points("office1") : vpod::bench::synthetic_office_scan();
    vpod::NormalParams params;
    params.viewpoint = office1 ? Eigen::Vector3f::Zero() : Eigen::Vector3f(0.0f, 0.0f, 1.5f);
    if (name.ends_with("_k10"))
        params.k = 10;
    else
        params.radius = 0.03f;
    PclCloud::Ptr cloud = to_pcl(points);
    return cache.emplace(name, NormalSet{std::move(points), cloud, params}).first->second;
}

template <class Estimation>
std::size_t pcl_normals(const NormalSet& set, Estimation& estimation) {
    estimation.setInputCloud(set.cloud);
    if (set.params.k > 0)
        estimation.setKSearch(static_cast<int>(set.params.k));
    else
        estimation.setRadiusSearch(static_cast<double>(set.params.radius));
    estimation.setViewPoint(set.params.viewpoint.x(), set.params.viewpoint.y(), set.params.viewpoint.z());
    PclNormals normals;
    estimation.compute(normals);
    std::size_t valid = 0;
    for (const pcl::Normal& normal : normals) valid += std::isfinite(normal.normal_x);
    return valid;
}

void register_normals(const std::string& set) {
    for (const int threads : {1, 2}) {
        benchmark::RegisterBenchmark(
            ("BM_Normals/vpod/" + set + "/threads:" + std::to_string(threads)).c_str(),
            [=](benchmark::State& state) {
                const NormalSet& input = normal_set(set);
                tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                          static_cast<std::size_t>(threads));
                std::size_t valid = 0;
                for (auto _ : state) {
                    const vpod::SurfaceNormals normals = vpod::estimate_normals(input.points, input.params);
                    valid = 0;
                    for (std::uint8_t flag : normals.valid) valid += flag;
                    benchmark::DoNotOptimize(valid);
                }
                state.counters["points"] = static_cast<double>(input.points.cols());
                state.counters["valid"] = static_cast<double>(valid);
            })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    }
    benchmark::RegisterBenchmark(("BM_Normals/pcl/" + set).c_str(),
                                 [=](benchmark::State& state) {
                                     const NormalSet& input = normal_set(set);
                                     std::size_t valid = 0;
                                     for (auto _ : state) {
                                         pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimation;
                                         benchmark::DoNotOptimize(valid = pcl_normals(input, estimation));
                                     }
                                     state.counters["points"] = static_cast<double>(input.points.cols());
                                     state.counters["valid"] = static_cast<double>(valid);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_Normals/pcl_omp/" + set + "/threads:2").c_str(),
                                 [=](benchmark::State& state) {
                                     const NormalSet& input = normal_set(set);
                                     std::size_t valid = 0;
                                     for (auto _ : state) {
                                         pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> estimation(2);
                                         benchmark::DoNotOptimize(valid = pcl_normals(input, estimation));
                                     }
                                     state.counters["points"] = static_cast<double>(input.points.cols());
                                     state.counters["valid"] = static_cast<double>(valid);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
}

// ---- VFH -------------------------------------------------------------------------------------

/// Clusters with valid normals: vpod's view (one cloud, index lists) and PCL's (one cloud each).
struct VfhSet {
    Points points;
    Eigen::Matrix3Xf normals;
    std::vector<vpod::Indices> clusters;
    std::vector<PclCloud::Ptr> pcl_clouds;
    std::vector<PclNormals::Ptr> pcl_normals;
    std::size_t point_count = 0;
};

/// Keeps the points with a valid normal.
void keep_valid(Points& points, Eigen::Matrix3Xf& normals, const vpod::SurfaceNormals& estimated) {
    vpod::Indices valid;
    for (std::size_t i = 0; i < estimated.size(); ++i)
        if (estimated.valid[i]) valid.push_back(static_cast<std::uint32_t>(i));
    points = vpod::select_points(points, valid);
    normals = vpod::select_points(estimated.normals, valid);
}

std::vector<vpod::Indices> grid_cells(const Points& points, float cell, std::size_t min_points) {
    std::map<std::array<long, 3>, vpod::Indices> cells;
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const std::array<long, 3> key{std::lround(std::floor(points(0, i) / cell)),
                                      std::lround(std::floor(points(1, i) / cell)),
                                      std::lround(std::floor(points(2, i) / cell))};
        cells[key].push_back(static_cast<std::uint32_t>(i));
    }
    std::vector<vpod::Indices> kept;
    for (auto& [key, members] : cells)
        if (members.size() >= min_points) kept.push_back(std::move(members));
    return kept;
}

const VfhSet& vfh_set(const std::string& name) {
    static std::map<std::string, VfhSet> cache;
    if (auto found = cache.find(name); found != cache.end()) return found->second;
    VfhSet set;
    if (name == "cturtle_octant0") {
        const Points all = finite_points("cturtle");
        const Eigen::Vector3f mean = all.rowwise().mean();
        vpod::Indices below;
        for (Eigen::Index i = 0; i < all.cols(); ++i)
            if ((all.col(i).array() <= mean.array()).all()) below.push_back(static_cast<std::uint32_t>(i));
        set.points = vpod::select_points(all, below);
        keep_valid(set.points, set.normals,
                   vpod::estimate_normals(set.points, {0, 0.03f, Eigen::Vector3f::Zero()}));
        set.clusters.push_back(vpod::Indices(static_cast<std::size_t>(set.points.cols())));
        for (std::size_t i = 0; i < set.clusters[0].size(); ++i)
            set.clusters[0][i] = static_cast<std::uint32_t>(i);
    } else {
        set.points = finite_points("office1");
        keep_valid(set.points, set.normals,
                   vpod::estimate_normals(set.points, {10, 0.0f, Eigen::Vector3f::Zero()}));
        set.clusters = grid_cells(set.points, 0.25f, 100);
    }
    for (const vpod::Indices& cluster : set.clusters) {
        set.pcl_clouds.push_back(to_pcl(vpod::select_points(set.points, cluster)));
        set.pcl_normals.push_back(to_pcl_normals(vpod::select_points(set.normals, cluster)));
        set.point_count += cluster.size();
    }
    return cache.emplace(name, std::move(set)).first->second;
}

void register_vfh(const std::string& kernel, const std::string& set) {
    for (const int threads : {1, 2}) {
        benchmark::RegisterBenchmark(
            ("BM_" + kernel + "/vpod/" + set + "/threads:" + std::to_string(threads)).c_str(),
            [=](benchmark::State& state) {
                const VfhSet& input = vfh_set(set);
                tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                          static_cast<std::size_t>(threads));
                for (auto _ : state)
                    benchmark::DoNotOptimize(vpod::compute_vfhs(input.points, input.normals, input.clusters));
                state.counters["clusters"] = static_cast<double>(input.clusters.size());
                state.counters["points"] = static_cast<double>(input.point_count);
            })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    }
    benchmark::RegisterBenchmark(
        ("BM_" + kernel + "/pcl/" + set).c_str(),
        [=](benchmark::State& state) {
            const VfhSet& input = vfh_set(set);
            for (auto _ : state) {
                for (std::size_t i = 0; i < input.pcl_clouds.size(); ++i) {
                    pcl::VFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308> estimation;
                    estimation.setInputCloud(input.pcl_clouds[i]);
                    estimation.setInputNormals(input.pcl_normals[i]);
                    pcl::PointCloud<pcl::VFHSignature308> output;
                    estimation.compute(output);
                    benchmark::DoNotOptimize(output);
                }
            }
            state.counters["clusters"] = static_cast<double>(input.clusters.size());
            state.counters["points"] = static_cast<double>(input.point_count);
        })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
}

// ---- ESF -------------------------------------------------------------------------------------

/// ESF of the VFH sets' clusters (points only), one thread on each side: ESF is a serial kernel
/// per cluster, which the engine runs in parallel across clusters.
void register_esf(const std::string& set) {
    benchmark::RegisterBenchmark(("BM_Esf/vpod/" + set).c_str(), [=](benchmark::State& state) {
        const VfhSet& input = vfh_set(set);
        for (auto _ : state)
            for (const vpod::Indices& cluster : input.clusters)
                benchmark::DoNotOptimize(vpod::compute_esf(input.points, cluster));
        state.counters["clusters"] = static_cast<double>(input.clusters.size());
        state.counters["points"] = static_cast<double>(input.point_count);
    })->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark(("BM_Esf/pcl/" + set).c_str(), [=](benchmark::State& state) {
        const VfhSet& input = vfh_set(set);
        for (auto _ : state)
            for (const PclCloud::Ptr& cloud : input.pcl_clouds) {
                pcl::ESFEstimation<pcl::PointXYZ, pcl::ESFSignature640> estimation;
                estimation.setInputCloud(cloud);
                pcl::PointCloud<pcl::ESFSignature640> output;
                estimation.compute(output);
                benchmark::DoNotOptimize(output);
            }
        state.counters["clusters"] = static_cast<double>(input.clusters.size());
        state.counters["points"] = static_cast<double>(input.point_count);
    })->Unit(benchmark::kMillisecond)->UseRealTime();
}

const bool registered = [] {
    for (const char* set : {"office1_k10", "office1_r3cm", "synthetic_k10", "synthetic_r3cm"})
        register_normals(set);
    register_vfh("Vfh", "cturtle_octant0");
    register_vfh("Vfhs", "office1_cells25cm");
    register_esf("cturtle_octant0");
    register_esf("office1_cells25cm");
    return true;
}();

}  // namespace
