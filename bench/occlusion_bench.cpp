// Occlusion and scoring of one verification candidate (paper IV-D, IV-E), the paper's case of
// support/occlusion_case.hpp: a world of about 32,000 points, a full model of 19,000. Embree
// beside the brute-force cone, and the verification the paper timed at 3.3 s on average
// (BM_OcclusionPlusScoring: occlusion, one-way and two-way score). 1 and 2 threads.

#include "vpod/kernels/occlusion.hpp"
#include "vpod/kernels/scoring.hpp"

#include "support/occlusion_case.hpp"
#include "support/threaded.hpp"

#include <benchmark/benchmark.h>

#include <numeric>
#include <vector>

namespace {

using vpod::bench::kOfficeSensor;
using vpod::bench::occlusion_case;
using vpod::bench::OcclusionCase;

void counters(benchmark::State& state, const OcclusionCase& c) {
    state.counters["world"] = static_cast<double>(c.world.cols());
    state.counters["model"] = static_cast<double>(c.model.cols());
    state.counters["cluster"] = static_cast<double>(c.clusters[0].size());
}

void count_visible(benchmark::State& state, const std::vector<std::uint8_t>& mask) {
    state.counters["visible"] = static_cast<double>(std::accumulate(mask.begin(), mask.end(), 0));
}

void BM_OcclusionSceneBuild(benchmark::State& state) {
    const auto cap = vpod::bench::thread_cap(state);
    const OcclusionCase& c = occlusion_case();
    for (auto _ : state) {
        vpod::OcclusionScene scene(c.world, c.clusters, kOfficeSensor);
        benchmark::DoNotOptimize(scene);
    }
    counters(state, c);
}

void BM_OcclusionVisible(benchmark::State& state) {
    const auto cap = vpod::bench::thread_cap(state);
    const OcclusionCase& c = occlusion_case();
    const vpod::OcclusionScene scene(c.world, c.clusters, kOfficeSensor);
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(c.model.cols()));
    for (auto _ : state) {
        scene.visible(c.model, 0, mask);
        benchmark::DoNotOptimize(mask.data());
    }
    counters(state, c);
    count_visible(state, mask);
}

void BM_OcclusionBruteForce(benchmark::State& state) {
    const auto cap = vpod::bench::thread_cap(state);
    const OcclusionCase& c = occlusion_case();
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(c.model.cols()));
    for (auto _ : state) {
        vpod::visible_brute_force(c.world, c.clusters, kOfficeSensor, {}, c.model, 0, mask);
        benchmark::DoNotOptimize(mask.data());
    }
    counters(state, c);
    count_visible(state, mask);
}

void BM_RadiusGridBuild(benchmark::State& state) {
    const auto cap = vpod::bench::thread_cap(state);
    const OcclusionCase& c = occlusion_case();
    for (auto _ : state) {
        vpod::RadiusGrid grid(c.world, 0.02f);
        benchmark::DoNotOptimize(grid);
    }
    counters(state, c);
}

void BM_ScoreOneWay(benchmark::State& state) {
    const auto cap = vpod::bench::thread_cap(state);
    const OcclusionCase& c = occlusion_case();
    const vpod::RadiusGrid world(c.world, 0.02f);
    vpod::MatchCount one;
    for (auto _ : state) {
        one = vpod::score_one_way(world, c.model);
        benchmark::DoNotOptimize(one);
    }
    counters(state, c);
    state.counters["one_way"] = one.fraction();
}

/// One candidate's verification: occlusion, the one-way and the two-way score.
void BM_OcclusionPlusScoring(benchmark::State& state) {
    const auto cap = vpod::bench::thread_cap(state);
    const OcclusionCase& c = occlusion_case();
    const vpod::OcclusionScene scene(c.world, c.clusters, kOfficeSensor);
    const vpod::RadiusGrid world(c.world, 0.02f);
    const vpod::Points cluster = vpod::select_points(c.world, c.clusters[0]);
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(c.model.cols()));
    vpod::MatchCount one, two;
    for (auto _ : state) {
        scene.visible(c.model, 0, mask);
        one = vpod::score_one_way(world, c.model, mask);
        two = vpod::score_two_way(cluster, 0.02f, c.model, mask);
        benchmark::DoNotOptimize(one);
        benchmark::DoNotOptimize(two);
    }
    counters(state, c);
    state.counters["one_way"] = one.fraction();
    state.counters["two_way"] = two.fraction();
}

BENCHMARK(BM_OcclusionSceneBuild)->Apply(vpod::bench::one_and_two_threads);
BENCHMARK(BM_OcclusionVisible)->Apply(vpod::bench::one_and_two_threads);
BENCHMARK(BM_OcclusionBruteForce)->Apply(vpod::bench::one_and_two_threads);
BENCHMARK(BM_RadiusGridBuild)->Apply(vpod::bench::one_and_two_threads);
BENCHMARK(BM_ScoreOneWay)->Apply(vpod::bench::one_and_two_threads);
BENCHMARK(BM_OcclusionPlusScoring)->Apply(vpod::bench::one_and_two_threads);

}  // namespace
