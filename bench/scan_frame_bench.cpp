// prepare_scan (engine/scan_frame.hpp) on real input: PCL's office1.pcd (a 640 x 480 Kinect
// frame, 254,456 valid points) in the camera frame with the floor fitted, and the same frame
// stored twice (508,912 points, half of them duplicates to collapse) as room scans are.
// 1 and 2 threads (support/threaded.hpp).

#include "vpod/engine/scan_frame.hpp"
#include "vpod/io/cloud_io.hpp"

#include "support/threaded.hpp"

#include <benchmark/benchmark.h>

#include <filesystem>

namespace {

const vpod::Points& office1() {
    static const vpod::Points points = vpod::read_cloud(std::filesystem::path(VPOD_DATA_DIR) / "pcl" / "office1.pcd").points;
    return points;
}

vpod::ScanFrameConfig camera_floor_auto() {
    vpod::ScanFrameConfig config;
    config.frame = vpod::CloudFrame::camera;
    config.floor = vpod::FloorMode::fitted;
    return config;
}

void BM_PrepareScanOffice1(benchmark::State& state) {
    const auto cap = vpod::bench::thread_cap(state);
    const vpod::ScanFrameConfig config = camera_floor_auto();
    for (auto _ : state) benchmark::DoNotOptimize(vpod::prepare_scan(office1(), Eigen::Isometry3f::Identity(), config));
}
BENCHMARK(BM_PrepareScanOffice1)->Apply(vpod::bench::one_and_two_threads);

void BM_PrepareScanOffice1Twice(benchmark::State& state) {
    const auto cap = vpod::bench::thread_cap(state);
    vpod::Points twice(3, 2 * office1().cols());
    twice << office1(), office1();
    const vpod::ScanFrameConfig config = camera_floor_auto();
    for (auto _ : state) benchmark::DoNotOptimize(vpod::prepare_scan(twice, Eigen::Isometry3f::Identity(), config));
}
BENCHMARK(BM_PrepareScanOffice1Twice)->Apply(vpod::bench::one_and_two_threads);

}  // namespace
