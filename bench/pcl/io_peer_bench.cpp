// Loading PCD files with vpod and with PCL 1.13 in the same binary and run, so that the ratios
// compare like with like. Each PCL test cloud is loaded in all three encodings: the compressed
// original, and binary and ascii copies that vpod writes once into a temporary folder.
//
// Pairs share a suffix: BM_LoadPcd/vpod/office1_compressed against
// BM_LoadPcd/pcl_typed/office1_compressed (pcl::io::loadPCDFile<PointT>, what a PCL user writes)
// and BM_LoadPcd/pcl_blob/office1_compressed (pcl::PCLPointCloud2, PCL's reader without the
// conversion to a point type).

#include "../support/scratch_dir.hpp"
#include "vpod/io/cloud_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace {

namespace fs = std::filesystem;

enum class Encoding { Compressed, Binary, Ascii };

constexpr std::array<Encoding, 3> kEncodings = {Encoding::Compressed, Encoding::Binary, Encoding::Ascii};

std::string_view encoding_name(Encoding encoding) {
    switch (encoding) {
        case Encoding::Compressed: return "compressed";
        case Encoding::Binary: return "binary";
        case Encoding::Ascii: return "ascii";
    }
    return "";
}

/// One test cloud in the three encodings; the compressed one is PCL's original file.
struct SampleFiles {
    std::array<fs::path, 3> paths;
    std::int64_t points = 0;

    const fs::path& path(Encoding encoding) const { return paths[static_cast<std::size_t>(encoding)]; }
};

/// Owns the folder of converted copies and removes it when the benchmark program exits.
class ConvertedCopies {
public:
    SampleFiles make(std::string_view stem) const {
        const fs::path original = fs::path(VPOD_DATA_DIR) / "pcl" / (std::string(stem) + ".pcd");
        const vpod::PointCloud cloud = vpod::read_cloud(original);
        SampleFiles files;
        files.points = static_cast<std::int64_t>(cloud.size());
        files.paths[static_cast<std::size_t>(Encoding::Compressed)] = original;
        for (Encoding encoding : {Encoding::Binary, Encoding::Ascii}) {
            const fs::path copy =
                dir_.path() / (std::string(stem) + "_" + std::string(encoding_name(encoding)) + ".pcd");
            vpod::write_cloud(
                copy, cloud,
                encoding == Encoding::Binary ? vpod::CloudFormat::PcdBinary : vpod::CloudFormat::PcdAscii);
            files.paths[static_cast<std::size_t>(encoding)] = copy;
        }
        return files;
    }

private:
    vpod::bench::ScratchDir dir_{"vpod_pcl_bench_"};
};

/// Built on first use, so that listing or filtering benchmarks writes nothing.
const SampleFiles& sample_files(std::string_view stem) {
    static const ConvertedCopies copies;
    static const SampleFiles office1 = copies.make("office1");
    static const SampleFiles cturtle = copies.make("cturtle");
    return stem == "office1" ? office1 : cturtle;
}

void count_work(benchmark::State& state, const fs::path& file, std::int64_t points) {
    state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(fs::file_size(file)));
    state.SetItemsProcessed(state.iterations() * points);
}

void load_with_vpod(benchmark::State& state, std::string_view stem, Encoding encoding) {
    const SampleFiles& files = sample_files(stem);
    const fs::path& file = files.path(encoding);
    for (auto _ : state) {
        const vpod::PointCloud cloud = vpod::read_cloud(file);
        benchmark::DoNotOptimize(cloud.points.data());
    }
    count_work(state, file, files.points);
}

template <class Point>
void load_with_pcl_typed(benchmark::State& state, std::string_view stem, Encoding encoding) {
    const SampleFiles& files = sample_files(stem);
    const std::string file = files.path(encoding).string();
    for (auto _ : state) {
        pcl::PointCloud<Point> cloud;
        if (pcl::io::loadPCDFile<Point>(file, cloud) != 0) {
            state.SkipWithError("PCL cannot load the file");
            return;
        }
        benchmark::DoNotOptimize(cloud.data());
    }
    count_work(state, files.path(encoding), files.points);
}

void load_with_pcl_blob(benchmark::State& state, std::string_view stem, Encoding encoding) {
    const SampleFiles& files = sample_files(stem);
    const std::string file = files.path(encoding).string();
    for (auto _ : state) {
        pcl::PCLPointCloud2 cloud;
        if (pcl::io::loadPCDFile(file, cloud) != 0) {
            state.SkipWithError("PCL cannot load the file");
            return;
        }
        benchmark::DoNotOptimize(cloud.data.data());
    }
    count_work(state, files.path(encoding), files.points);
}

using Loader = void (*)(benchmark::State&, std::string_view, Encoding);

struct Sample {
    std::string_view stem;
    Loader pcl_typed;  ///< loads the point type that matches the file's fields
};

constexpr std::array<Sample, 2> kSamples = {{
    {"office1", &load_with_pcl_typed<pcl::PointXYZRGB>},
    {"cturtle", &load_with_pcl_typed<pcl::PointXYZI>},
}};

void register_loader(std::string_view reader, Loader loader, std::string_view stem, Encoding encoding) {
    const std::string name = "BM_LoadPcd/" + std::string(reader) + "/" + std::string(stem) + "_" +
                             std::string(encoding_name(encoding));
    benchmark::RegisterBenchmark(name.c_str(),
                                 [=](benchmark::State& state) {
                                     loader(state, stem, encoding);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->Threads(1);
}

// Registered file by file and encoding by encoding, so that each pair prints side by side.
[[maybe_unused]] const bool kRegistered = [] {
    for (const Sample& sample : kSamples)
        for (Encoding encoding : kEncodings) {
            register_loader("vpod", &load_with_vpod, sample.stem, encoding);
            register_loader("pcl_typed", sample.pcl_typed, sample.stem, encoding);
            register_loader("pcl_blob", &load_with_pcl_blob, sample.stem, encoding);
        }
    return true;
}();

}  // namespace
