// vpod's cloud files: reading, encoding into memory and writing to disk (write_cloud, which
// flushes and renames), for two real PCL clouds in every PCD encoding and binary PLY.
//
// office1: 640 x 480 organized RGB-D scan, x y z rgb. cturtle: 167,198 laser points, x y z intensity.

#include "support/scratch_dir.hpp"
#include "vpod/io/cloud_io.hpp"

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace {

namespace fs = std::filesystem;

constexpr std::array<vpod::CloudFormat, 4> kFormats = {
    vpod::CloudFormat::PcdCompressed, vpod::CloudFormat::PcdBinary, vpod::CloudFormat::PcdAscii,
    vpod::CloudFormat::PlyBinary};
constexpr std::array<std::string_view, 2> kStems = {"office1", "cturtle"};

std::string_view extension(vpod::CloudFormat format) {
    return format == vpod::CloudFormat::PlyBinary ? ".ply" : ".pcd";
}

/// The folder the benchmarks read from and write to; removed when the program exits.
class Scratch {
public:
    fs::path file(std::string_view stem, std::string_view role, vpod::CloudFormat format) const {
        return dir_.path() / (std::string(stem) + "_" + std::string(role) + "_" +
                       std::string(vpod::format_name(format)) + std::string(extension(format)));
    }

private:
    vpod::bench::ScratchDir dir_{"vpod_io_bench_"};
};

const Scratch& scratch() {
    static const Scratch instance;
    return instance;
}

/// The original cloud, read once per program.
const vpod::PointCloud& sample_cloud(std::string_view stem) {
    static const vpod::PointCloud office1 = vpod::read_cloud(fs::path(VPOD_DATA_DIR) / "pcl" / "office1.pcd");
    static const vpod::PointCloud cturtle = vpod::read_cloud(fs::path(VPOD_DATA_DIR) / "pcl" / "cturtle.pcd");
    return stem == "office1" ? office1 : cturtle;
}

void count_work(benchmark::State& state, std::int64_t bytes, std::size_t points) {
    state.SetBytesProcessed(state.iterations() * bytes);
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(points));
}

void read_file(benchmark::State& state, std::string_view stem, vpod::CloudFormat format) {
    const vpod::PointCloud& original = sample_cloud(stem);
    const fs::path file = scratch().file(stem, "read", format);
    vpod::write_cloud(file, original, format);
    for (auto _ : state) {
        const vpod::PointCloud cloud = vpod::read_cloud(file);
        benchmark::DoNotOptimize(cloud.points.data());
    }
    count_work(state, static_cast<std::int64_t>(fs::file_size(file)), original.size());
}

void encode_in_memory(benchmark::State& state, std::string_view stem, vpod::CloudFormat format) {
    const vpod::PointCloud& cloud = sample_cloud(stem);
    std::size_t encoded_size = 0;
    for (auto _ : state) {
        const std::string bytes = vpod::encode_cloud(cloud, format);
        encoded_size = bytes.size();
        benchmark::DoNotOptimize(bytes.data());
    }
    count_work(state, static_cast<std::int64_t>(encoded_size), cloud.size());
}

void write_file(benchmark::State& state, std::string_view stem, vpod::CloudFormat format) {
    const vpod::PointCloud& cloud = sample_cloud(stem);
    const fs::path file = scratch().file(stem, "write", format);
    for (auto _ : state) vpod::write_cloud(file, cloud, format);
    count_work(state, static_cast<std::int64_t>(fs::file_size(file)), cloud.size());
}

using Operation = void (*)(benchmark::State&, std::string_view, vpod::CloudFormat);

void register_operation(std::string_view operation_name, Operation operation, std::string_view stem,
                        vpod::CloudFormat format) {
    const std::string name = "BM_" + std::string(operation_name) + "/" + std::string(stem) + "_" +
                             std::string(vpod::format_name(format));
    benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& state) {
        operation(state, stem, format);
    })->Unit(benchmark::kMillisecond);
}

[[maybe_unused]] const bool kRegistered = [] {
    for (std::string_view stem : kStems)
        for (vpod::CloudFormat format : kFormats) {
            register_operation("ReadCloud", &read_file, stem, format);
            register_operation("EncodeCloud", &encode_in_memory, stem, format);
            register_operation("WriteCloud", &write_file, stem, format);
        }
    return true;
}();

}  // namespace
