// Occlusion and scoring of one verification candidate (paper IV-D, IV-E), the paper's case: a
// world of about 32,000 points and a full model of 19,000. The world is the synthetic office
// (bench/support/synthetic_office.hpp) at a coarser step; the model is 19,000 points sampled on
// every face of the table at (2.2, 0.4) (hidden faces too), in 2 cm cell order, whose cluster
// is excluded; a chair stands between it and the sensor. Embree beside the brute-force cone.

#include "vpod/kernels/occlusion.hpp"
#include "vpod/kernels/scoring.hpp"

#include "support/synthetic_office.hpp"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <tuple>
#include <vector>

namespace {

using vpod::Indices;
using vpod::Points;

const Eigen::Vector3f kSensor(0, 0, 1.5f);

struct Case {
    Points world, model;
    std::vector<Indices> clusters;  // the table, then the four chairs' boxes
};

/// The points in the box not yet in another cluster (the chair beside the table overlaps it).
Indices inside(const Points& points, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, std::vector<bool>& taken) {
    Indices found;
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (!taken[static_cast<std::size_t>(i)] && (points.col(i).array() >= lo.array()).all() &&
            (points.col(i).array() <= hi.array()).all()) {
            found.push_back(static_cast<std::uint32_t>(i));
            taken[static_cast<std::size_t>(i)] = true;
        }
    return found;
}

const Case& office_case() {
    static const Case c = [] {
        Case made;
        // 0.5 x 1.25 degree steps: about 32,000 returns of the 170,000 at full resolution.
        made.world = vpod::bench::synthetic_office_scan({.horizontal_step_deg = 0.5, .tilt_step_deg = 1.25});
        std::vector<bool> taken(static_cast<std::size_t>(made.world.cols()), false);
        const Eigen::Vector3f margin = Eigen::Vector3f::Constant(0.03f);
        made.clusters.push_back(inside(made.world, Eigen::Vector3f(1.4f, 0.0f, 0.01f) - margin, Eigen::Vector3f(3.0f, 0.8f, 0.74f) + margin, taken));
        for (const auto& [x, y] : {std::pair{1.2f, 0.3f}, {2.9f, 1.2f}, {-0.9f, -1.5f}, {-2.6f, 1.8f}})
            made.clusters.push_back(inside(made.world, Eigen::Vector3f(x - 0.22f, y - 0.22f, 0.01f) - margin,
                                           Eigen::Vector3f(x + 0.22f, y + 0.22f, 0.95f) + margin, taken));
        // The table's boxes (top and four legs), sampled by area.
        std::vector<vpod::bench::detail::Box> table;
        vpod::bench::detail::add_table(table, 2.2, 0.4, 1.6, 0.8);
        std::vector<double> area;
        for (const auto& box : table) {
            const Eigen::Vector3d e = box.max - box.min;
            area.push_back(2 * (e.x() * e.y() + e.y() * e.z() + e.x() * e.z()));
        }
        std::mt19937 random(5);
        std::discrete_distribution<int> pick_box(area.begin(), area.end());
        std::uniform_real_distribution<double> unit(0, 1);
        std::vector<std::tuple<std::int64_t, std::int64_t, std::int64_t, Eigen::Vector3f>> samples;
        for (int n = 0; n < 19000; ++n) {
            const auto& box = table[static_cast<std::size_t>(pick_box(random))];
            Eigen::Vector3d p = box.min + (box.max - box.min).cwiseProduct(Eigen::Vector3d(unit(random), unit(random), unit(random)));
            const int axis = static_cast<int>(unit(random) * 3) % 3;
            p[axis] = unit(random) < 0.5 ? box.min[axis] : box.max[axis];
            const auto cell = [&](int a) { return static_cast<std::int64_t>(std::floor(p[a] / 0.02)); };
            samples.emplace_back(cell(0), cell(1), cell(2), p.cast<float>());
        }
        std::sort(samples.begin(), samples.end(), [](const auto& a, const auto& b) {
            return std::tie(std::get<0>(a), std::get<1>(a), std::get<2>(a)) < std::tie(std::get<0>(b), std::get<1>(b), std::get<2>(b));
        });
        made.model.resize(3, static_cast<Eigen::Index>(samples.size()));
        for (std::size_t i = 0; i < samples.size(); ++i) made.model.col(static_cast<Eigen::Index>(i)) = std::get<3>(samples[i]);
        return made;
    }();
    return c;
}

void counters(benchmark::State& state, const Case& c) {
    state.counters["world"] = static_cast<double>(c.world.cols());
    state.counters["model"] = static_cast<double>(c.model.cols());
    state.counters["cluster"] = static_cast<double>(c.clusters[0].size());
}

void BM_OcclusionSceneBuild(benchmark::State& state) {
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
    const Case& c = office_case();
    for (auto _ : state) {
        vpod::OcclusionScene scene(c.world, c.clusters, kSensor);
        benchmark::DoNotOptimize(scene);
    }
    counters(state, c);
}

void BM_OcclusionVisible(benchmark::State& state) {
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
    const Case& c = office_case();
    const vpod::OcclusionScene scene(c.world, c.clusters, kSensor);
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(c.model.cols()));
    for (auto _ : state) {
        scene.visible(c.model, 0, mask);
        benchmark::DoNotOptimize(mask.data());
    }
    counters(state, c);
    state.counters["visible"] = static_cast<double>(std::accumulate(mask.begin(), mask.end(), 0));
}

void BM_OcclusionBruteForce(benchmark::State& state) {
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
    const Case& c = office_case();
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(c.model.cols()));
    for (auto _ : state) {
        vpod::visible_brute_force(c.world, c.clusters, kSensor, {}, c.model, 0, mask);
        benchmark::DoNotOptimize(mask.data());
    }
    counters(state, c);
    state.counters["visible"] = static_cast<double>(std::accumulate(mask.begin(), mask.end(), 0));
}

void BM_RadiusGridBuild(benchmark::State& state) {
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
    const Case& c = office_case();
    for (auto _ : state) {
        vpod::RadiusGrid grid(c.world, 0.02f);
        benchmark::DoNotOptimize(grid);
    }
    counters(state, c);
}

/// One candidate's verification: occlusion, the one-way and the two-way score.
void BM_OcclusionPlusScoring(benchmark::State& state) {
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
    const Case& c = office_case();
    const vpod::OcclusionScene scene(c.world, c.clusters, kSensor);
    const vpod::RadiusGrid world(c.world, 0.02f), cluster(c.world, 0.02f, &c.clusters[0]);
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(c.model.cols()));
    vpod::MatchCount one, two;
    for (auto _ : state) {
        scene.visible(c.model, 0, mask);
        one = vpod::score_one_way(world, c.model, mask);
        two = vpod::score_two_way(cluster, c.model, mask);
        benchmark::DoNotOptimize(one);
        benchmark::DoNotOptimize(two);
    }
    counters(state, c);
    state.counters["one_way"] = one.fraction();
    state.counters["two_way"] = two.fraction();
}

void BM_ScoreOneWay(benchmark::State& state) {
    const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
    const Case& c = office_case();
    const vpod::RadiusGrid world(c.world, 0.02f);
    vpod::MatchCount one;
    for (auto _ : state) {
        one = vpod::score_one_way(world, c.model);
        benchmark::DoNotOptimize(one);
    }
    counters(state, c);
    state.counters["one_way"] = one.fraction();
}

BENCHMARK(BM_OcclusionSceneBuild)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OcclusionVisible)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OcclusionBruteForce)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RadiusGridBuild)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ScoreOneWay)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OcclusionPlusScoring)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
