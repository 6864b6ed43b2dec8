#pragma once
// Chi-squared top-k search of VFH-sized histograms (308 bins), shared by the vpod-only and the
// PCL peer benchmarks so that both time exactly the same vpod call on the same data.
//
// The paper's database is 224 + 1,068 model views, about 1,300 histograms; 10,000 rows shows how
// the search scales. 50 queries, top 5. Data: VFH-shaped histograms (five blocks of 45, 45, 45,
// 45 and 128 bins, each a noisy peak normalised to sum 100); queries are noisy copies of rows.

#include "vpod/kernels/histogram_search.hpp"
#include "../../tests/support/vfh_like_histograms.hpp"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace vpod::bench {

using vpod::test::vfh_like;


constexpr std::size_t kHistogramBins = 308;
constexpr std::size_t kQueryCount = 50;
constexpr std::size_t kTopK = 5;


struct SearchData {
    vpod::HistogramMatrix database{kHistogramBins};
    vpod::HistogramMatrix queries{kHistogramBins};
};

inline SearchData make_data(std::size_t rows) {
    SearchData data;
    std::mt19937 generator(7);
    for (std::size_t r = 0; r < rows; ++r)
        data.database.append(vfh_like(generator));
    std::uniform_int_distribution<std::size_t> pick(0, rows - 1);
    std::normal_distribution<float> noise(0.0f, 0.3f);
    for (std::size_t q = 0; q < kQueryCount; ++q) {
        const auto source = data.database.row(pick(generator));
        std::vector<float> query(source.begin(), source.end());
        for (float& value : query)
            value = value > 0.0f ? std::max(0.0f, value + noise(generator)) : 0.0f;
        data.queries.append(query);
    }
    return data;
}

inline void top_k_vpod(benchmark::State& state, std::size_t rows, int threads) {
    const SearchData data = make_data(rows);
    const tbb::global_control control(tbb::global_control::max_allowed_parallelism,
                                      static_cast<std::size_t>(threads));
    for (auto _ : state)
        benchmark::DoNotOptimize(vpod::top_k_batch(data.database.view(), data.queries.view(), kTopK));
    state.counters["queries/s"] =
        benchmark::Counter(static_cast<double>(kQueryCount), benchmark::Counter::kIsIterationInvariantRate);
}

/// Registers BM_HistogramTopK/vpod/<rows>/<threads> for 1,300 and 10,000 rows, 1 and 2 threads.
inline void register_vpod_top_k_benchmarks() {
    for (const std::size_t rows : {std::size_t{1300}, std::size_t{10000}})
        for (const int threads : {1, 2})
            benchmark::RegisterBenchmark(
                ("BM_HistogramTopK/vpod/" + std::to_string(rows) + "/" + std::to_string(threads)).c_str(),
                top_k_vpod, rows, threads)
                ->Unit(benchmark::kMicrosecond)
                ->UseRealTime();
}

}  // namespace vpod::bench
