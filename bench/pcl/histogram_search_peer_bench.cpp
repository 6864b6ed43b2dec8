// Chi-squared top-k search of VFH-sized histograms (308 bins): vpod at 1 and 2 threads against
// the peer PCL's VFH tutorial uses, a FLANN linear index with flann::ChiSquareDistance<float>
// (single-threaded, exact, reading the same padded rows through its byte stride).
//
// The paper's database is 224 + 1,068 model views, about 1,300 histograms; 10,000 rows shows how
// the search scales. 50 queries, top 5. Data: VFH-shaped histograms (five blocks of 45, 45, 45,
// 45 and 128 bins, each a noisy peak normalised to sum 100); queries are noisy copies of rows.
// Names: BM_HistogramTopK/vpod/<rows>/<threads> and BM_HistogramTopK/flann/<rows>.

#include "../support/histogram_search_cases.hpp"

#include <benchmark/benchmark.h>
#include <flann/flann.hpp>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace {

using vpod::bench::make_data;
using vpod::bench::SearchData;
using vpod::bench::kTopK;
using vpod::bench::kQueryCount;
using vpod::bench::kHistogramBins;

void top_k_flann(benchmark::State& state, std::size_t rows) {
    const SearchData data = make_data(rows);
    auto& database = data.database;
    auto& queries = data.queries;
    flann::Matrix<float> database_rows(const_cast<float*>(database.data()), database.rows(), kHistogramBins,
                                       database.stride() * sizeof(float));
    flann::Matrix<float> query_rows(const_cast<float*>(queries.data()), queries.rows(), kHistogramBins,
                                    queries.stride() * sizeof(float));
    flann::Index<flann::ChiSquareDistance<float>> index(database_rows, flann::LinearIndexParams());
    index.buildIndex();
    std::vector<std::vector<std::size_t>> indices;
    std::vector<std::vector<float>> distances;
    for (auto _ : state) {
        index.knnSearch(query_rows, indices, distances, static_cast<int>(kTopK), flann::SearchParams());
        benchmark::DoNotOptimize(indices.data());
    }
    state.counters["queries/s"] =
        benchmark::Counter(static_cast<double>(kQueryCount), benchmark::Counter::kIsIterationInvariantRate);
}

const bool registered = [] {
    vpod::bench::register_vpod_top_k_benchmarks();
    for (const std::size_t rows : {std::size_t{1300}, std::size_t{10000}})
        benchmark::RegisterBenchmark(("BM_HistogramTopK/flann/" + std::to_string(rows)).c_str(), top_k_flann,
                                     rows)
            ->Unit(benchmark::kMicrosecond)
            ->UseRealTime();
    return true;
}();

}  // namespace
