// Detect time against scan size and against database size (issue 7's scaling study), written
// as CSV for tools/scaling-study.sh. Not a Google Benchmark: each point needs its own scan or
// database, minutes of setup in all, and the stage times come from DetectionResult::timing.
//
// Scan size: office_05 (support/detect_setup.hpp) scanned with the laser's pan and tilt steps
// scaled by sqrt(points at the default step / target), so the same room is sampled more or
// less densely; the default database. Database size: the default office scan against the
// default database's entries (5,358) thinned evenly to the target, or above it repeated in
// order (a repeated entry is searched again and can fill several of a cluster's top-k slots,
// so verification stays the same work while the search grows). Every full model is kept.
//
// Usage: vpod_scaling_study OUT.csv [--threads N] [--repeats R]  (defaults 1 and 3). Each row
// is the run with the median total (wall) time of R detect calls; cpu_ms is that run's process
// CPU time, the other times are DetectionResult::timing's wall-clock milliseconds.

#include "vpod/engine/detector.hpp"

#include "../support/detect_setup.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace {

/// One detect call and the process CPU time it took (every thread's; on a shared machine less
/// disturbed by other jobs than the wall-clock stage times).
struct Run {
    vpod::DetectionResult result;
    double cpu_ms = 0;
};

/// The run with the median total time of `repeats` detect calls.
Run median_detect(const vpod::Detector& detector, const vpod::bench::OfficeScan& scan, int repeats) {
    std::vector<Run> runs;
    for (int r = 0; r < repeats; ++r) {
        const std::clock_t start = std::clock();
        vpod::DetectionResult result = detector.detect(scan.points, scan.sensor_pose);
        runs.push_back({std::move(result), 1000.0 * static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC});
    }
    std::sort(runs.begin(), runs.end(),
              [](const Run& a, const Run& b) { return a.result.timing.total_ms < b.result.timing.total_ms; });
    return runs[runs.size() / 2];
}

struct Row {
    std::string sweep;
    std::size_t target = 0, scan_points = 0, db_entries = 0;
    Run run;
};

/// `size` entries of `full`: evenly spaced below its size, repeated in order above it.
vpod::ModelDatabase resized(const vpod::ModelDatabase& full, std::size_t size) {
    vpod::ModelDatabase db;
    db.classes = full.classes;
    db.full_models = full.full_models;
    db.config = full.config;
    const std::size_t n = full.entries.size();
    for (std::size_t i = 0; i < size; ++i) {
        const std::size_t e = size <= n ? i * n / size : i % n;
        db.entries.push_back(full.entries[e]);
        db.vfh.append(full.vfh.row(e));
    }
    return db;
}

void write_row(std::ostream& out, const Row& row, int threads) {
    const vpod::DetectionResult& result = row.run.result;
    const vpod::DetectionTimings& t = result.timing;
    std::size_t candidates = 0;
    for (const vpod::Detection& detection : result.detections) candidates += detection.candidates.size();
    out << row.sweep << ',' << row.target << ',' << row.scan_points << ',' << result.segmented_points << ','
        << row.db_entries << ',' << result.detections.size() << ',' << candidates << ',' << threads << ','
        << row.run.cpu_ms << ',' << t.total_ms << ',' << t.segmentation_ms << ',' << t.features_ms << ',' << t.world_ms << ','
        << t.verification_ms << ',' << t.icp_ms << ',' << t.occlusion_ms << ',' << t.scoring_ms << '\n';
    out.flush();
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::cerr << "usage: vpod_scaling_study OUT.csv [--threads N] [--repeats R]\n";
        return 1;
    }
    int threads = 1, repeats = 3;
    for (int a = 2; a + 1 < argc; a += 2) {
        const std::string option = argv[a];
        if (option == "--threads") threads = std::max(1, std::atoi(argv[a + 1]));
        else if (option == "--repeats") repeats = std::max(1, std::atoi(argv[a + 1]));
        else {
            std::cerr << "vpod_scaling_study: unknown option " << option << "\n";
            return 1;
        }
    }
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    std::ofstream out(argv[1]);
    if (!out) {
        std::cerr << argv[1] << ": cannot be written\n";
        return 2;
    }
    out << "sweep,target,scan_points,segmented_points,db_entries,clusters,candidates,threads,cpu_ms,total_ms,"
           "segmentation_ms,features_ms,world_ms,verification_ms,icp_sum_ms,occlusion_sum_ms,scoring_sum_ms\n";

    std::cerr << "building the default database\n";
    const vpod::ModelDatabase database = vpod::bench::default_database();
    const vpod::bench::OfficeScan office = vpod::bench::office_scan();
    const double default_points = static_cast<double>(office.points.cols());

    {
        const vpod::Detector detector(database);
        for (const std::size_t target : {10'000, 30'000, 100'000, 300'000, 1'000'000}) {
            const auto scale = static_cast<float>(std::sqrt(default_points / static_cast<double>(target)));
            const vpod::bench::OfficeScan scan = vpod::bench::office_scan("office_05", scale);
            std::cerr << "scan " << target << ": " << scan.points.cols() << " points\n";
            write_row(out, {"scan", target, static_cast<std::size_t>(scan.points.cols()), database.entries.size(),
                            median_detect(detector, scan, repeats)},
                      threads);
        }
    }
    for (const std::size_t target : {100, 300, 1'000, 3'000, 10'000}) {
        const vpod::Detector detector(resized(database, target));
        std::cerr << "database " << target << "\n";
        write_row(out, {"database", target, static_cast<std::size_t>(office.points.cols()), target,
                        median_detect(detector, office, repeats)},
                  threads);
    }
    return 0;
}
