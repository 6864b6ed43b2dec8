// Evaluation throughput (issue 7: `vpod eval` in scans per second): the per-scan work of a
// batch evaluation, i.e. detect with report_prefiltered, the evaluation record, and its results
// line, over four office scans (data/office30 office_01..04, scanned once outside the timed
// loop), the scans in parallel as `vpod eval` runs them; items/s is scans per second. Reading
// scans from disk and the synthetic scanning itself are not included, and every object's
// heading counts as asymmetric (that changes only the object-level check, not the work).

#include "support/detect_setup.hpp"
#include "support/threaded.hpp"

#include "vpod/engine/detector.hpp"
#include "vpod/engine/evaluation.hpp"
#include "vpod/eval_record.hpp"

#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>

#include <numbers>
#include <string>
#include <vector>

namespace {

struct LabeledScan {
    vpod::Points points;
    std::vector<std::uint32_t> labels;
    std::vector<vpod::TruthObject> objects;
    Eigen::Isometry3f sensor_pose = Eigen::Isometry3f::Identity();
};

struct EvalSetup {
    vpod::Detector detector{vpod::bench::default_database(), [] {
                                vpod::DetectorConfig config;
                                config.report_prefiltered = true;
                                return config;
                            }()};
    std::vector<LabeledScan> scans;
};

const EvalSetup& eval_setup() {
    static const EvalSetup setup = [] {
        EvalSetup made;
        for (const char* stem : {"office_01", "office_02", "office_03", "office_04"}) {
            const vpod::scanner::LoadedScene office =
                vpod::scanner::load_scene(vpod::bench::kDataDir / "office30" / (std::string(stem) + ".json"));
            vpod::scanner::Scan scan =
                vpod::scanner::scan(vpod::scanner::ScanWorld(office.world, office.scene.floor), office.scene.sensor);
            LabeledScan labeled;
            labeled.points = std::move(scan.cloud.points);
            labeled.labels = std::move(scan.cloud.label);
            const vpod::Viewpoint viewpoint = vpod::scanner::sensor_viewpoint(office.scene.sensor);
            labeled.sensor_pose = Eigen::Translation3f(viewpoint.origin.cast<float>()) * viewpoint.orientation.cast<float>();
            for (std::size_t i = 0; i < office.scene.objects.size(); ++i) {
                const vpod::scanner::SceneObject& object = office.scene.objects[i];
                labeled.objects.push_back({static_cast<std::uint32_t>(i + 1),
                                           std::string(vpod::scanner::class_name(object.object_class)),
                                           {object.position, object.yaw_deg * std::numbers::pi_v<float> / 180},
                                           1});
            }
            made.scans.push_back(std::move(labeled));
        }
        return made;
    }();
    return setup;
}

void BM_EvalThroughput(benchmark::State& state) {
    const EvalSetup& s = eval_setup();
    const auto cap = vpod::bench::thread_cap(state);
    std::vector<std::size_t> line_bytes(s.scans.size());
    for (auto _ : state) {
        tbb::parallel_for(std::size_t{0}, s.scans.size(), [&](std::size_t i) {
            const LabeledScan& scan = s.scans[i];
            const vpod::DetectionResult result = s.detector.detect(scan.points, scan.sensor_pose);
            const vpod::ScanRecord record = vpod::make_scan_record(s.detector, result, scan.labels, scan.objects);
            line_bytes[i] = vpod::cli::scan_record_json(record).dump().size();
        });
        benchmark::DoNotOptimize(line_bytes.data());
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.scans.size()));
    std::size_t bytes = 0;
    for (const std::size_t b : line_bytes) bytes += b;
    state.counters["scans"] = static_cast<double>(s.scans.size());
    state.counters["line_bytes_per_scan"] = static_cast<double>(bytes) / static_cast<double>(s.scans.size());
}
BENCHMARK(BM_EvalThroughput)->Apply(vpod::bench::one_and_two_threads);

}  // namespace
