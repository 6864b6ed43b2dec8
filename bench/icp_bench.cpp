// ICP of a 10,000-point partial model onto its cluster (paper IV-C): PCL's milk carton scan
// (13,704 points) as the target, its first 10,000 points moved by 8 degrees and 2 cm as the
// source, started from the centroid alignment. The target index is built once per cluster.

#include "support/icp_case.hpp"

#include "vpod/kernels/icp.hpp"

#include <benchmark/benchmark.h>

namespace {

using vpod::bench::IcpCase;

void BM_PointIndexBuild(benchmark::State& state) {
    const IcpCase& c = vpod::bench::milk_icp_case();
    for (auto _ : state) {
        vpod::PointIndex index(c.target);
        benchmark::DoNotOptimize(index);
    }
    state.counters["target"] = static_cast<double>(c.target.cols());
}

/// max_source_points as the argument (10000: no subsampling).
void BM_AlignIcp(benchmark::State& state) {
    const IcpCase& c = vpod::bench::milk_icp_case();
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
