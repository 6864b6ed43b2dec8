#pragma once
// Benchmarks at 1 and 2 threads ("/threads:N"), the thread cap a tbb::global_control held for
// the whole run. Times are wall clock, and cpu_time is the process's (every thread's) CPU time,
// so that tools/bench-compare's default metric stays meaningful for the 2-thread cases and is
// less disturbed by other jobs on a shared machine. Two forms: BENCHMARK(f)->Apply(
// one_and_two_threads) with thread_cap(state) in f, or register_threaded(name, body).

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cstddef>
#include <string>

namespace vpod::bench {

/// For BENCHMARK(f)->Apply(...): the "threads" argument 1 and 2, milliseconds, wall time and
/// process CPU time.
inline void one_and_two_threads(benchmark::internal::Benchmark* benchmark) {
    benchmark->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
}

/// The thread cap of a benchmark registered with one_and_two_threads; hold it for the run.
inline tbb::global_control thread_cap(const benchmark::State& state) {
    return tbb::global_control(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
}

/// Registers name + "/threads:1" and "/threads:2" running body(state) under the cap.
template <class Body>
void register_threaded(const std::string& name, Body body, benchmark::TimeUnit unit = benchmark::kMillisecond) {
    for (const int threads : {1, 2})
        benchmark::RegisterBenchmark((name + "/threads:" + std::to_string(threads)).c_str(),
                                     [=](benchmark::State& state) {
                                         const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                                                         static_cast<std::size_t>(threads));
                                         body(state);
                                     })
            ->Unit(unit)
            ->MeasureProcessCPUTime()
            ->UseRealTime();
}

}  // namespace vpod::bench
