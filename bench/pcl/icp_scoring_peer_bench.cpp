// ICP and scoring, vpod against PCL 1.13 in the same binary and run.
//
// ICP (support/icp_case.hpp, PCL's milk carton: 10,000 source points onto 13,704, started from
// the centroid alignment): BM_Icp/vpod/milk/threads:1 (vpod::align_icp, every source point,
// target index built inside the timing as PCL builds its tree) against BM_Icp/pcl/milk
// (pcl::IterativeClosestPoint). Both: 5 cm correspondences, at most 50 iterations, converged
// when an update moves less than 0.1 mm and 0.01 degrees (PCL's epsilons are the squared
// translation and the rotation's cosine). One ICP is serial on both sides: the detector runs
// candidates in parallel instead.
//
// Point-to-plane ICP, the same case and limits with the target's normals (1 cm radius, estimated
// once, outside the timing): BM_IcpPointToPlane/vpod/milk/threads:1 (vpod::align_icp,
// IcpMetric::point_to_plane, rigid) against BM_IcpPointToPlane/pcl/milk
// (pcl::IterativeClosestPointWithNormals, TransformationEstimationPointToPlaneLLS).
//
// Scoring (support/occlusion_case.hpp: 19,000 model points against a 32,000-point world, 2 cm):
// BM_ScoreOneWay/vpod/office/threads:N (RadiusGrid, built inside the timing) against
// BM_ScoreOneWay/pcl/office (pcl::KdTreeFLANN over the world, one radiusSearch per model point
// asking for one neighbour, as a PCL user counts matches).

#include "vpod/kernels/icp.hpp"
#include "vpod/kernels/normals.hpp"
#include "vpod/kernels/scoring.hpp"

#include "../support/icp_case.hpp"
#include "../support/occlusion_case.hpp"
#include "../support/threaded.hpp"
#include "pcl_cloud.hpp"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/registration/icp.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace {

using vpod::bench::PclCloud;
using vpod::bench::to_pcl;

constexpr float kCorrespondence = 0.05f;
constexpr int kIterations = 50;
constexpr double kTranslationEpsilon = 1e-4, kRotationEpsilonDeg = 1e-2;
constexpr float kScoreRadius = 0.02f;

void icp_vpod(benchmark::State& state) {
    const vpod::bench::IcpCase& c = vpod::bench::milk_icp_case();
    const vpod::IcpParams params{.max_correspondence_distance = kCorrespondence,
                                 .max_iterations = kIterations,
                                 .translation_epsilon = kTranslationEpsilon,
                                 .rotation_epsilon_deg = kRotationEpsilonDeg,
                                 .max_source_points = static_cast<std::uint32_t>(c.source.cols())};
    vpod::IcpResult result;
    for (auto _ : state) {
        const vpod::PointIndex index(c.target);
        result = vpod::align_icp(c.source, index, c.initial, params);
        benchmark::DoNotOptimize(result);
    }
    state.counters["converged"] = result.converged;
    state.counters["rms_mm"] = 1000.0 * result.rms;
}

/// One PCL ICP of kind `Icp` per iteration, from the case's start, with the shared limits.
template <typename Icp, typename Cloud>
void time_pcl_icp(benchmark::State& state, const typename Cloud::Ptr& source, const typename Cloud::Ptr& target) {
    Cloud aligned;
    double fitness = 0;
    bool converged = false;
    for (auto _ : state) {
        Icp icp;
        icp.setInputSource(source);
        icp.setInputTarget(target);
        icp.setMaxCorrespondenceDistance(kCorrespondence);
        icp.setMaximumIterations(kIterations);
        icp.setTransformationEpsilon(kTranslationEpsilon * kTranslationEpsilon);
        icp.setTransformationRotationEpsilon(std::cos(kRotationEpsilonDeg * std::numbers::pi / 180.0));
        icp.align(aligned, vpod::bench::milk_icp_case().initial);
        fitness = icp.getFitnessScore(kCorrespondence);
        converged = icp.hasConverged();
        benchmark::DoNotOptimize(aligned.data());
    }
    state.counters["converged"] = converged;
    state.counters["rms_mm"] = 1000.0 * std::sqrt(fitness);
}

void icp_pcl(benchmark::State& state) {
    const vpod::bench::IcpCase& c = vpod::bench::milk_icp_case();
    time_pcl_icp<pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>, PclCloud>(state, to_pcl(c.source),
                                                                                     to_pcl(c.target));
}

/// The milk case's target with its normals (1 cm), keeping the points that have one (all but a
/// few edge points) on both sides: vpod would count a point without one point to point, PCL
/// not at all.
struct PlaneTarget {
    vpod::Points points;
    Eigen::Matrix3Xf normals;
};

const PlaneTarget& milk_plane_target() {
    static const PlaneTarget target = [] {
        const vpod::Points& all = vpod::bench::milk_icp_case().target;
        const vpod::SurfaceNormals estimated = vpod::estimate_normals(all, vpod::NormalParams{0, 0.01f, Eigen::Vector3f::Zero()});
        std::vector<Eigen::Index> kept;
        for (Eigen::Index i = 0; i < all.cols(); ++i)
            if (estimated.valid[static_cast<std::size_t>(i)]) kept.push_back(i);
        PlaneTarget made{vpod::Points(3, static_cast<Eigen::Index>(kept.size())),
                         Eigen::Matrix3Xf(3, static_cast<Eigen::Index>(kept.size()))};
        for (Eigen::Index j = 0; j < made.points.cols(); ++j) {
            made.points.col(j) = all.col(kept[static_cast<std::size_t>(j)]);
            made.normals.col(j) = estimated.normals.col(kept[static_cast<std::size_t>(j)]);
        }
        return made;
    }();
    return target;
}

void icp_plane_vpod(benchmark::State& state) {
    const vpod::bench::IcpCase& c = vpod::bench::milk_icp_case();
    const PlaneTarget& target = milk_plane_target();
    const vpod::IcpParams params{.max_correspondence_distance = kCorrespondence,
                                 .max_iterations = kIterations,
                                 .translation_epsilon = kTranslationEpsilon,
                                 .rotation_epsilon_deg = kRotationEpsilonDeg,
                                 .max_source_points = static_cast<std::uint32_t>(c.source.cols()),
                                 .metric = vpod::IcpMetric::point_to_plane};
    vpod::IcpResult result;
    for (auto _ : state) {
        const vpod::PointIndex index(target.points, target.normals);
        result = vpod::align_icp(c.source, index, c.initial, params);
        benchmark::DoNotOptimize(result);
    }
    state.counters["converged"] = result.converged;
    state.counters["iterations"] = result.iterations;
    state.counters["rms_mm"] = 1000.0 * result.rms;
}

void icp_plane_pcl(benchmark::State& state) {
    const vpod::bench::IcpCase& c = vpod::bench::milk_icp_case();
    const PlaneTarget& plane = milk_plane_target();
    const auto with_normals = [](const vpod::Points& points, const Eigen::Matrix3Xf* normals) {
        pcl::PointCloud<pcl::PointNormal>::Ptr cloud(new pcl::PointCloud<pcl::PointNormal>);
        for (Eigen::Index i = 0; i < points.cols(); ++i) {
            pcl::PointNormal p;
            p.getVector3fMap() = points.col(i);
            p.getNormalVector3fMap() = normals ? Eigen::Vector3f(normals->col(i)) : Eigen::Vector3f::Zero();
            cloud->push_back(p);
        }
        return cloud;
    };
    using Cloud = pcl::PointCloud<pcl::PointNormal>;
    time_pcl_icp<pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal>, Cloud>(
        state, with_normals(c.source, nullptr), with_normals(plane.points, &plane.normals));
}

void score_vpod(benchmark::State& state) {
    const vpod::bench::OcclusionCase& c = vpod::bench::occlusion_case();
    vpod::MatchCount count;
    for (auto _ : state) {
        const vpod::RadiusGrid world(c.world, kScoreRadius);
        count = vpod::score_one_way(world, c.model);
        benchmark::DoNotOptimize(count);
    }
    state.counters["one_way"] = count.fraction();
}

void score_pcl(benchmark::State& state) {
    const vpod::bench::OcclusionCase& c = vpod::bench::occlusion_case();
    const PclCloud::Ptr world = to_pcl(c.world), model = to_pcl(c.model);
    std::size_t matched = 0;
    for (auto _ : state) {
        pcl::KdTreeFLANN<pcl::PointXYZ> tree;
        tree.setInputCloud(world);
        pcl::Indices found;
        std::vector<float> distances;
        matched = 0;
        for (const pcl::PointXYZ& point : *model)
            matched += tree.radiusSearch(point, kScoreRadius, found, distances, 1) > 0;
        benchmark::DoNotOptimize(matched);
    }
    state.counters["one_way"] = static_cast<double>(matched) / static_cast<double>(model->size());
}

const bool registered = [] {
    benchmark::RegisterBenchmark("BM_Icp/vpod/milk/threads:1", icp_vpod)->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark("BM_Icp/pcl/milk", icp_pcl)->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark("BM_IcpPointToPlane/vpod/milk/threads:1", icp_plane_vpod)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("BM_IcpPointToPlane/pcl/milk", icp_plane_pcl)->Unit(benchmark::kMillisecond)->UseRealTime();
    vpod::bench::register_threaded("BM_ScoreOneWay/vpod/office", score_vpod);
    benchmark::RegisterBenchmark("BM_ScoreOneWay/pcl/office", score_pcl)->Unit(benchmark::kMillisecond)->UseRealTime();
    return true;
}();

}  // namespace
