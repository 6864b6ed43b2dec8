// The synthetic laser: rays per second of one full default pan-tilt sweep (1081 x 161 =
// 174,041 rays) of an office-like room, on 1 and 2 threads, with and without the mixed-pixel
// edge probe (a second ray per beam). items/s counts beams, not probes. BM_ScanOfficeProfile
// scans data/office30/office_01 with each sensor profile, where the scene's sensor stands.
//
// The room is built here from boxes and faceted cylinders (about 3,100 triangles): walls,
// a desk with side panels, four box "chairs" on posts, a shelf, crates and a bin.

#include "vpod/scanner/scanner.hpp"
#include "vpod/scanner/scene.hpp"
#include "vpod/scanner/sensor_profiles.hpp"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <numbers>
#include <vector>

namespace {

using vpod::TriangleMesh;
using vpod::scanner::LabeledMesh;

/// An axis-aligned closed box, outward winding.
TriangleMesh box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
    TriangleMesh mesh;
    mesh.vertices.resize(3, 8);
    for (int i = 0; i < 8; ++i)
        mesh.vertices.col(i) << (i & 1 ? hi.x() : lo.x()), (i & 2 ? hi.y() : lo.y()),
            (i & 4 ? hi.z() : lo.z());
    mesh.triangles.resize(3, 12);
    mesh.triangles << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
        2, 3, 5, 7, 1, 5, 6, 7, 4, 6, 3, 7,                //
        3, 1, 7, 6, 5, 4, 7, 3, 6, 2, 7, 5;
    return mesh;
}

/// A capped vertical cylinder of `sides` facets standing on z0.
TriangleMesh cylinder(float x, float y, float radius, float z0, float z1, int sides) {
    TriangleMesh mesh;
    mesh.vertices.resize(3, 2 * sides + 2);
    mesh.triangles.resize(3, 4 * sides);
    for (int k = 0; k < sides; ++k) {
        const float angle = 2 * std::numbers::pi_v<float> * float(k) / float(sides);
        const float cx = x + radius * std::cos(angle), cy = y + radius * std::sin(angle);
        mesh.vertices.col(2 * k) << cx, cy, z0;
        mesh.vertices.col(2 * k + 1) << cx, cy, z1;
    }
    const auto bottom = std::uint32_t(2 * sides), top = bottom + 1;
    mesh.vertices.col(bottom) << x, y, z0;
    mesh.vertices.col(top) << x, y, z1;
    for (int k = 0; k < sides; ++k) {
        const auto a = std::uint32_t(2 * k), b = std::uint32_t(2 * ((k + 1) % sides));
        mesh.triangles.col(4 * k) << a, b, a + 1;
        mesh.triangles.col(4 * k + 1) << b, b + 1, a + 1;
        mesh.triangles.col(4 * k + 2) << b, a, bottom;
        mesh.triangles.col(4 * k + 3) << a + 1, b + 1, top;
    }
    return mesh;
}

std::vector<LabeledMesh> office() {
    std::vector<LabeledMesh> objects;
    std::uint32_t label = 1;
    const auto add = [&](TriangleMesh mesh) { objects.push_back({std::move(mesh), label}); };
    // The room: four walls 2.8 m high and no ceiling, so upward rays leave the world.
    add(box({-4.1f, -3.1f, 0}, {4.1f, -3, 2.8f}));
    add(box({-4.1f, 3, 0}, {4.1f, 3.1f, 2.8f}));
    add(box({-4.1f, -3, 0}, {-4, 3, 2.8f}));
    add(box({4, -3, 0}, {4.1f, 3, 2.8f}));
    ++label;
    add(box({1.5f, -1, 0.72f}, {2.3f, 0.6f, 0.75f}));  // desk: top and side panels
    add(box({1.5f, -1, 0}, {2.3f, -0.97f, 0.72f}));
    add(box({1.5f, 0.57f, 0}, {2.3f, 0.6f, 0.72f}));
    const float chairs[4][2] = {{1.1f, -0.2f}, {-1.5f, 1.8f}, {-2, -1.5f}, {2.8f, 2}};
    for (const auto& c : chairs) {
        ++label;
        add(box({c[0] - 0.22f, c[1] - 0.22f, 0.43f}, {c[0] + 0.22f, c[1] + 0.22f, 0.48f}));
        add(box({c[0] - 0.24f, c[1] - 0.22f, 0.48f}, {c[0] - 0.2f, c[1] + 0.22f, 0.95f}));
        add(cylinder(c[0], c[1], 0.03f, 0.05f, 0.43f, 32));
        for (int leg = 0; leg < 5; ++leg) {
            const float angle = 2 * std::numbers::pi_v<float> * float(leg) / 5;
            add(cylinder(c[0] + 0.28f * std::cos(angle), c[1] + 0.28f * std::sin(angle), 0.025f,
                         0, 0.05f, 16));
        }
    }
    ++label;
    add(box({-3.9f, -2.9f, 0}, {-3.5f, -1.2f, 1.8f}));  // shelf
    for (int level = 0; level < 4; ++level) {
        const float z = 0.45f * float(level + 1);
        add(box({-3.95f, -2.95f, z - 0.02f}, {-3.45f, -1.15f, z}));
    }
    ++label;
    add(box({0.5f, 1.8f, 0}, {1.1f, 2.4f, 0.5f}));  // crates
    add(box({0.6f, 1.9f, 0.5f}, {1.0f, 2.3f, 0.8f}));
    ++label;
    add(cylinder(-0.8f, -2.4f, 0.15f, 0, 0.35f, 128));  // waste bin
    ++label;
    add(cylinder(3.3f, -2.3f, 0.2f, 0, 0.4f, 128));  // plant pot
    return objects;
}

void BM_ScanOffice(benchmark::State& state) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                    std::size_t(state.range(0)));
    const std::vector<LabeledMesh> objects = office();
    const vpod::scanner::ScanWorld world(objects);
    vpod::scanner::SensorModel sensor;
    sensor.position = {-0.5f, 0.3f, 1.5f};
    sensor.yaw_deg = 10;
    if (state.range(1) == 0) sensor.mixed_pixel_probability = 0;  // no edge probe
    std::size_t rays = 0, points = 0;
    for (auto _ : state) {
        const vpod::scanner::Scan result = vpod::scanner::scan(world, sensor);
        benchmark::DoNotOptimize(result.cloud.points.data());
        rays += result.rays_cast;
        points = result.cloud.size();
    }
    state.SetItemsProcessed(std::int64_t(rays));
    state.counters["points"] = double(points);
    state.counters["triangles"] = double(world.triangle_count());
}
BENCHMARK(BM_ScanOffice)
    ->ArgNames({"threads", "probe"})
    ->ArgsProduct({{1, 2}, {1, 0}})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_ScanOfficeProfile(benchmark::State& state) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(1)));
    static const vpod::scanner::LoadedScene scene =
        vpod::scanner::load_scene(std::filesystem::path(VPOD_DATA_DIR) / "office30" / "office_01.json");
    const vpod::scanner::ScanWorld world(scene.world, scene.scene.floor);
    const vpod::scanner::SensorProfile& profile = vpod::scanner::sensor_profiles()[std::size_t(state.range(0))];
    vpod::scanner::SensorModel sensor = profile.sensor;
    sensor.position.head<2>() = scene.scene.sensor.position.head<2>();
    sensor.yaw_deg = scene.scene.sensor.yaw_deg;
    sensor.seed = scene.scene.sensor.seed;
    state.SetLabel(std::string(profile.name));
    std::size_t rays = 0, points = 0;
    for (auto _ : state) {
        const vpod::scanner::Scan result = vpod::scanner::scan(world, sensor);
        benchmark::DoNotOptimize(result.cloud.points.data());
        rays += result.rays_cast;
        points = result.cloud.size();
    }
    state.SetItemsProcessed(std::int64_t(rays));
    state.counters["points"] = double(points);
}
BENCHMARK(BM_ScanOfficeProfile)
    ->ArgNames({"profile", "threads"})
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace
