// ICP of a 10,000-point partial model onto its cluster (paper IV-C): PCL's milk carton scan
// (13,704 points) as the target, its first 10,000 points moved by 8 degrees and 2 cm as the
// source, started from the centroid alignment. The target index is built once per cluster.

#include "vpod/kernels/icp.hpp"

#include "vpod/io/cloud_io.hpp"

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

namespace {

struct IcpCase {
    vpod::Points target, source;
    Eigen::Matrix4f initial = Eigen::Matrix4f::Identity();
};

const IcpCase& milk_case() {
    static const IcpCase c = [] {
        IcpCase made;
        made.target = vpod::read_cloud(VPOD_DATA_DIR "/pcl/milk.pcd").points;
        Eigen::Matrix4f moved = Eigen::Matrix4f::Identity();
        moved.topLeftCorner<3, 3>() = Eigen::AngleAxisf(0.14f, Eigen::Vector3f(0.1f, 0.2f, 1.0f).normalized()).toRotationMatrix();
        moved.topRightCorner<3, 1>() = Eigen::Vector3f(0.02f, -0.01f, 0.01f);
        const vpod::Points first = made.target.leftCols(10000);
        made.source = (moved.topLeftCorner<3, 3>() * first).colwise() + moved.topRightCorner<3, 1>();
        made.initial.topRightCorner<3, 1>() = made.target.rowwise().mean() - made.source.rowwise().mean();
        return made;
    }();
    return c;
}

void BM_PointIndexBuild(benchmark::State& state) {
    const IcpCase& c = milk_case();
    for (auto _ : state) {
        vpod::PointIndex index(c.target);
        benchmark::DoNotOptimize(index);
    }
    state.counters["target"] = static_cast<double>(c.target.cols());
}

/// max_source_points as the argument (10000: no subsampling).
void BM_AlignIcp(benchmark::State& state) {
    const IcpCase& c = milk_case();
    const vpod::PointIndex index(c.target);
    const vpod::IcpParams params{.max_correspondence_distance = 0.05f,
                                 .max_source_points = static_cast<std::uint32_t>(state.range(0))};
    vpod::IcpResult result;
    for (auto _ : state) {
        result = vpod::align_icp(c.source, index, c.initial, params);
        benchmark::DoNotOptimize(result);
    }
    state.counters["source"] = static_cast<double>(c.source.cols());
    state.counters["iterations"] = result.iterations;
    state.counters["rms_mm"] = 1000.0 * result.rms;
    state.counters["converged"] = result.converged;
}

BENCHMARK(BM_PointIndexBuild)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AlignIcp)->ArgName("max_source_points")->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace
