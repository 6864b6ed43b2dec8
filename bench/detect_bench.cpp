// The whole detector (issue 5's target: <= 150 ms per scan on 2 cores): `Detector::detect` of
// one office scan (data/office30/office_05.json, scanned by the synthetic laser) against the
// default database (the reference chair and table, 7 x 16 views each, as `vpod db build
// --default` makes it), on 1 and 2 threads. Counters give the milliseconds per stage (the
// last iteration's; icp/occlusion/scoring are summed over candidates and threads), the
// clusters kept and the candidates verified. Setup (acquiring and building the database,
// about 224 scans, and the office scan) runs once, outside the timed loop.

#include "support/detect_setup.hpp"

#include "vpod/engine/detector.hpp"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

namespace {

struct Setup {
    vpod::Detector detector{vpod::bench::default_database()};
    vpod::bench::OfficeScan office = vpod::bench::office_scan();
};

const Setup& setup() {
    static const Setup data;
    return data;
}

void BM_DetectOfficeScan(benchmark::State& state) {
    const Setup& s = setup();
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
    vpod::DetectionResult result;
    for (auto _ : state) {
        result = s.detector.detect(s.office.points, s.office.sensor_pose);
        benchmark::DoNotOptimize(result.detections.data());
    }
    const vpod::DetectionTimings& t = result.timing;
    std::size_t candidates = 0, classified = 0;
    for (const vpod::Detection& detection : result.detections) {
        candidates += detection.candidates.size();
        classified += detection.object_class.has_value();
    }
    state.counters["scan_points"] = static_cast<double>(s.office.points.cols());
    state.counters["clusters_kept"] = static_cast<double>(result.detections.size());
    state.counters["classified"] = static_cast<double>(classified);
    state.counters["candidates"] = static_cast<double>(candidates);
    state.counters["segmentation_ms"] = t.segmentation_ms;
    state.counters["features_ms"] = t.features_ms;
    state.counters["world_ms"] = t.world_ms;
    state.counters["verification_ms"] = t.verification_ms;
    state.counters["icp_sum_ms"] = t.icp_ms;
    state.counters["occlusion_sum_ms"] = t.occlusion_ms;
    state.counters["scoring_sum_ms"] = t.scoring_ms;
}
BENCHMARK(BM_DetectOfficeScan)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
