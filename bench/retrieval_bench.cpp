// The retrieve stage as the detector runs it: the fused ranking of the office scan's clusters
// (data/office30/office_05.json; their VFH and ESF from one detection) against the benchmark
// database (VPOD_BENCH_DATABASE, else `vpod db build --default`'s), the top 8 (the default) and
// the top 32, on 1 and 2 threads. Setup, including the detection, runs once, outside the loop.

#include "support/detect_setup.hpp"

#include "vpod/engine/detector.hpp"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

namespace {

struct Setup {
    vpod::Detector detector{vpod::bench::default_database()};
    std::vector<vpod::ClusterDescriptors> queries;
};

const Setup& setup() {
    static const Setup data = [] {
        Setup s;
        const vpod::bench::OfficeScan office = vpod::bench::office_scan();
        const vpod::DetectionResult result = s.detector.detect(office.points, office.sensor_pose);
        for (const vpod::Detection& detection : result.detections)
            if (detection.prefilter == vpod::PrefilterVerdict::Kept) s.queries.push_back({detection.vfh, detection.esf});
        return s;
    }();
    return data;
}

void BM_RetrieveOfficeClusters(benchmark::State& state) {
    const Setup& s = setup();
    const auto depth = static_cast<std::size_t>(state.range(0));
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(1)));
    for (auto _ : state) benchmark::DoNotOptimize(s.detector.retrieval().search(s.queries, depth).data());
    state.counters["clusters"] = static_cast<double>(s.queries.size());
    state.counters["database_rows"] = static_cast<double>(s.detector.database().entries.size());
}
BENCHMARK(BM_RetrieveOfficeClusters)
    ->ArgNames({"top_k", "threads"})
    ->ArgsProduct({{8, 32}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
