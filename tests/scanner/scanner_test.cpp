#include "vpod/scanner/scanner.hpp"
#include "vpod/scanner/scene.hpp"

#include "../support/box_surface.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace vpod::scanner {
namespace {

constexpr float kDeg = std::numbers::pi_v<float> / 180.0f;

/// The laser with every error switched off: rays land exactly on the surfaces.
SensorModel ideal_sensor() {
    SensorModel s;
    s.range_noise_sigma = 0;
    s.angular_jitter_deg = 0;
    s.mixed_pixel_probability = 0;
    s.dropout_probability = 0;
    s.max_incidence_deg = 90;
    return s;
}

Eigen::Vector3f point(const Scan& scan, std::size_t i) {
    return scan.cloud.points.col(Eigen::Index(i));
}

/// A closed room of 10 x 8 x 3 m around the origin, seen from inside (label 1).
LabeledMesh room() { return {test::box_mesh({-5, -4, 0}, {5, 4, 3}), 1}; }

TEST(ScanWorld, FirstHitMeetsABoxAtItsRangeAndLabel) {
    const std::vector<LabeledMesh> objects{{test::box_mesh({2, -0.5f, 0}, {3, 0.5f, 2}), 7}};
    const ScanWorld world(objects);
    EXPECT_EQ(world.triangle_count(), 14u);  // the box and the floor's two triangles
    const Eigen::Vector3f eye(0, 0, 1.5f);
    const auto front = world.first_hit(eye, {4, 0, 0});
    ASSERT_TRUE(front);
    EXPECT_NEAR(front->range, 2.0f, 1e-5f);
    EXPECT_EQ(front->label, 7u);
    const auto floor = world.first_hit(eye, {0, 0, -1});
    ASSERT_TRUE(floor);
    EXPECT_NEAR(floor->range, 1.5f, 1e-5f);
    EXPECT_EQ(floor->label, 0u);
    EXPECT_FALSE(world.first_hit(eye, {-1, 0, 0}));
    EXPECT_FALSE(world.first_hit(eye, {1, 0, 0}, 0, 1.9f));
    const ScanWorld no_floor(objects, false);
    EXPECT_FALSE(no_floor.first_hit(eye, {0, 0, -1}));
    EXPECT_THROW((void)world.first_hit(eye, {0, 0, 0}), std::invalid_argument);
}

TEST(ScanWorld, RefusesBadMeshes) {
    std::vector<LabeledMesh> objects{{test::box_mesh({0, 0, 0}, {1, 1, 1}), 1}};
    objects[0].mesh.triangles(2, 5) = 8;
    EXPECT_THROW(ScanWorld{objects}, std::invalid_argument);
    objects[0] = {test::box_mesh({0, 0, 0}, {1, 1, 1}), 1};
    objects[0].mesh.vertices(1, 3) = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(ScanWorld{objects}, std::invalid_argument);
    objects[0] = {TriangleMesh{}, 1};  // no triangles: allowed, never hit
    EXPECT_EQ(ScanWorld{objects}.triangle_count(), 2u);
}

TEST(SensorModel, ValidateNamesTheBadField) {
    EXPECT_NO_THROW(validate(SensorModel{}));
    const auto message = [](SensorModel s) {
        try {
            validate(s);
        } catch (const std::invalid_argument& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    SensorModel s;
    s.step_deg = 0;
    EXPECT_NE(message(s).find("step_deg"), std::string::npos);
    s = {};
    s.fov_deg = 400;
    EXPECT_NE(message(s).find("fov_deg"), std::string::npos);
    s = {};
    s.position.x() = std::numeric_limits<float>::infinity();
    EXPECT_NE(message(s).find("position"), std::string::npos);
    s = {};
    s.dropout_probability = 1.5f;
    EXPECT_NE(message(s).find("dropout_probability"), std::string::npos);
    s = {};
    s.max_range = 0.05f;
    EXPECT_NE(message(s).find("max_range"), std::string::npos);
    s = {};
    s.step_deg = 1e-4f;  // billions of rays: refused rather than exhausting memory
    EXPECT_NE(message(s).find("20 million"), std::string::npos);
    const ScanWorld world(std::span<const LabeledMesh>{});
    EXPECT_THROW(scan(world, s), std::invalid_argument);
}

// Embree aborts on a ray from beyond ~1.8e18 m: such a sensor must be an error, not a crash.
TEST(SensorModel, AFarPositionIsRefusedBeforeEmbreeSeesIt) {
    SensorModel s;
    s.position = {0, 0, max_scan_coordinate};
    EXPECT_NO_THROW(validate(s));
    const ScanWorld world(std::span<const LabeledMesh>{});
    for (const float far : {2e6f, 2e18f, -1e30f}) {
        s.position = {far, 0, 1.5f};
        EXPECT_THROW(validate(s), std::invalid_argument) << far;
        try {
            (void)scan(world, s);
            ADD_FAILURE() << "scanned from " << far;
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find("position"), std::string::npos) << e.what();
        }
        EXPECT_THROW((void)world.first_hit(s.position, {1, 0, 0}), std::invalid_argument) << far;
    }
    // A scene file with such a sensor is refused, pointing at the position.
    const nlohmann::json scene = {{"sensor", {{"position", {2e18, 0, 1.5}}}}, {"objects", nlohmann::json::array()}};
    try {
        (void)parse_scene(scene, "far.json");
        ADD_FAILURE() << "loaded a scene with the sensor at 2e18 m";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("/sensor/position"), std::string::npos) << e.what();
    }
    std::vector<LabeledMesh> objects{{test::box_mesh({0, 0, 0}, {1, 1, 1}), 1}};
    objects[0].mesh.vertices(0, 6) = 2e18f;
    EXPECT_THROW(ScanWorld{objects}, std::invalid_argument);
}

TEST(Scan, DefaultSweepIs1081By161RaysWithTheSensorViewpoint) {
    const std::vector<LabeledMesh> objects{room()};
    const ScanWorld world(objects);
    SensorModel s = ideal_sensor();
    s.yaw_deg = 90;
    const Scan result = scan(world, s);
    EXPECT_EQ(result.rays_cast, 1081u * 161u);
    // A closed room returns every ray.
    EXPECT_EQ(result.cloud.size(), result.rays_cast);
    EXPECT_EQ(result.cloud.label.size(), result.cloud.size());
    std::size_t counted = 0;
    for (const auto& [label, count] : result.points_per_label) counted += count;
    EXPECT_EQ(counted, result.cloud.size());
    const Viewpoint viewpoint = sensor_viewpoint(s);
    EXPECT_TRUE(viewpoint.origin.isApprox(Eigen::Vector3d(0, 0, 1.5)));
    EXPECT_TRUE((viewpoint.orientation * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
    EXPECT_TRUE(result.cloud.viewpoint.orientation.isApprox(viewpoint.orientation));
    EXPECT_EQ(result.cloud.viewpoint.origin, viewpoint.origin);
}

TEST(Scan, HitsAKnownBoxFaceAtItsRange) {
    // The face x = 2 spans y in [-0.5, 0.5] and z in [0, 2]; the sensor looks along +x.
    const std::vector<LabeledMesh> objects{{test::box_mesh({2, -0.5f, 0}, {3, 0.5f, 2}), 4}};
    const ScanWorld world(objects, false);
    SensorModel s = ideal_sensor();
    s.fov_deg = 10;
    s.step_deg = 1;
    s.tilt_min_deg = -10;
    s.tilt_max_deg = 10;
    s.tilt_step_deg = 1;
    const Scan result = scan(world, s);
    EXPECT_EQ(result.rays_cast, 11u * 21u);
    // Every ray within +-14 deg of azimuth (atan 0.5/2) and tilt hits the face: all of them.
    ASSERT_EQ(result.cloud.size(), result.rays_cast);
    for (std::size_t i = 0; i < result.cloud.size(); ++i) {
        EXPECT_NEAR(point(result, i).x(), 2.0f, 1e-5f);
        EXPECT_EQ(result.cloud.label[i], 4u);
    }
    // The first ray: azimuth -5 deg, tilt -10 deg; the nodding line pitches it about y.
    const float a = -5 * kDeg, t = -10 * kDeg;
    const Eigen::Vector3f direction(std::cos(a) * std::cos(t), std::sin(a), std::cos(a) * std::sin(t));
    const Eigen::Vector3f expected = s.position + direction * (2.0f / direction.x());
    EXPECT_LT((point(result, 0) - expected).norm(), 1e-5f);
    EXPECT_EQ(result.points_per_label.at(4), result.cloud.size());
}

TEST(Scan, NegativeTiltLooksDownAndTheHeadingTurnsTheLine) {
    const ScanWorld world(std::span<const LabeledMesh>{});  // the floor alone
    SensorModel s = ideal_sensor();
    s.fov_deg = 2;
    s.step_deg = 2;  // azimuths -1 and +1
    s.tilt_min_deg = s.tilt_max_deg = -30;
    s.yaw_deg = 90;
    const Scan result = scan(world, s);
    ASSERT_EQ(result.cloud.size(), 2u);
    // Pitching the line about y keeps the forward distance of the floor hit at 1.5 / tan 30
    // deg for every azimuth; sideways it lies at tan(a) * 1.5 / sin 30 deg.
    const float ahead = 1.5f / std::tan(30 * kDeg), side = std::tan(1 * kDeg) * 3.0f;
    for (std::size_t i = 0; i < 2; ++i) {
        const Eigen::Vector3f p = point(result, i);
        EXPECT_NEAR(p.z(), 0.0f, 1e-5f);
        EXPECT_NEAR(p.y(), ahead, 1e-4f);  // the heading is +y
    }
    // Azimuth -1 deg turns clockwise from the heading (towards +x), +1 deg the other way.
    EXPECT_NEAR(point(result, 0).x(), side, 1e-4f);
    EXPECT_NEAR(point(result, 1).x(), -side, 1e-4f);
}

TEST(Scan, RangeNoiseHasTheConfiguredSpread) {
    const std::vector<LabeledMesh> objects{{test::box_mesh({5, -10, 0}, {6, 10, 4}), 1}};
    const ScanWorld world(objects, false);
    SensorModel s = ideal_sensor();
    s.range_noise_sigma = 0.02f;
    s.fov_deg = 60;
    s.tilt_min_deg = -10;
    s.tilt_max_deg = 10;
    const Scan result = scan(world, s);
    ASSERT_EQ(result.cloud.size(), result.rays_cast);
    double sum = 0, sum_squares = 0;
    for (std::size_t i = 0; i < result.cloud.size(); ++i) {
        const Eigen::Vector3f ray = point(result, i) - s.position;
        const float truth = 5.0f * ray.norm() / ray.x();  // the wall x = 5 along this ray
        const double error = double(ray.norm() - truth);
        sum += error;
        sum_squares += error * error;
    }
    const double n = double(result.cloud.size());
    const double mean = sum / n, sigma = std::sqrt(sum_squares / n - mean * mean);
    EXPECT_NEAR(mean, 0.0, 4 * 0.02 / std::sqrt(n));
    EXPECT_NEAR(sigma, 0.02, 0.02 * 0.03);  // 9.9k samples: relative error of sigma ~ 0.7 %
}

TEST(Scan, AngularJitterHasTheConfiguredSpread) {
    const std::vector<LabeledMesh> objects{{test::box_mesh({5, -10, -10}, {6, 10, 10}), 1}};
    const ScanWorld world(objects, false);
    SensorModel s = ideal_sensor();
    s.angular_jitter_deg = 0.1f;
    s.fov_deg = 40;
    s.step_deg = 0.1f;
    s.tilt_min_deg = s.tilt_max_deg = 0;
    const Scan result = scan(world, s);
    ASSERT_EQ(result.cloud.size(), result.rays_cast);  // every ray, in ray order
    double sum_squares = 0;
    for (std::size_t i = 0; i < result.cloud.size(); ++i) {
        const Eigen::Vector3f ray = point(result, i) - s.position;
        const double nominal = (-20.0 + 0.1 * double(i)) * double(kDeg);
        const double error = std::atan2(double(ray.y()), double(ray.x())) - nominal;
        sum_squares += error * error;
    }
    const double sigma = std::sqrt(sum_squares / double(result.cloud.size())) / double(kDeg);
    EXPECT_NEAR(sigma, 0.1, 0.1 * 0.15);  // 401 samples: relative error of sigma ~ 3.5 %
}

TEST(Scan, AFullyHiddenObjectGetsNoPoints) {
    // A crate behind a large board, with every error of the laser switched on.
    const LabeledMesh board{test::box_mesh({1.5f, -1.5f, 0}, {1.6f, 1.5f, 2.5f}), 1};
    const LabeledMesh crate{test::box_mesh({3, -0.3f, 0}, {3.5f, 0.3f, 0.6f}), 2};
    const std::vector<LabeledMesh> hidden{board, crate}, visible{crate};
    const Scan behind = scan(ScanWorld(hidden), SensorModel{});
    EXPECT_EQ(behind.points_per_label.count(2), 0u);
    for (const std::uint32_t label : behind.cloud.label) EXPECT_NE(label, 2u);
    EXPECT_GT(behind.points_per_label.at(1), 1000u);
    const Scan alone = scan(ScanWorld(visible), SensorModel{});
    EXPECT_GT(alone.points_per_label.at(2), 1000u);
}

TEST(Scan, LabelsMatchTheSurfaceHit) {
    std::vector<LabeledMesh> objects{{test::box_mesh({2, -2, 0}, {2.5f, -1, 0.8f}), 3},
                                     {test::box_mesh({3, 0, 0}, {3.4f, 0.6f, 1.2f}), 5},
                                     {test::box_mesh({1, 1.5f, 0}, {1.8f, 2.5f, 0.5f}), 9}};
    const ScanWorld world(objects);
    SensorModel s;
    s.mixed_pixel_probability = 0;  // mixed pixels float between surfaces
    const Scan result = scan(world, s);
    const float tolerance = 6 * s.range_noise_sigma + 0.01f;  // noise plus jitter at 4 m
    for (const std::uint32_t label : {3u, 5u, 9u}) EXPECT_GT(result.points_per_label.at(label), 200u);
    for (std::size_t i = 0; i < result.cloud.size(); ++i) {
        const Eigen::Vector3f p = point(result, i);
        const std::uint32_t label = result.cloud.label[i];
        if (label == 0) {
            EXPECT_NEAR(p.z(), 0.0f, tolerance);
            continue;
        }
        const auto& mesh = std::find_if(objects.begin(), objects.end(),
                                        [&](const LabeledMesh& o) { return o.label == label; })
                               ->mesh;
        const Eigen::AlignedBox3f bounds(mesh.vertices.rowwise().minCoeff(),
                                         mesh.vertices.rowwise().maxCoeff());
        // On the box's surface: outside by at most the tolerance, and not deep inside.
        EXPECT_LE(bounds.exteriorDistance(p), tolerance) << "point " << i << " label " << label;
        const Eigen::Vector3f inside = (p - bounds.min()).cwiseMin(bounds.max() - p);
        EXPECT_LE(inside.minCoeff(), tolerance) << "point " << i << " label " << label;
    }
}

TEST(Scan, SameSeedSameCloudOnOneAndTwoThreads) {
    const std::vector<LabeledMesh> objects{room(), {test::box_mesh({2, -0.5f, 0}, {2.6f, 0.5f, 0.9f}), 2},
                                           {test::box_mesh({-1, 2, 0}, {0, 3, 1.8f}), 3}};
    const ScanWorld world(objects);
    const SensorModel s;
    const auto run = [&](int threads) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                        std::size_t(threads));
        return scan(world, s);
    };
    const Scan one = run(1), two = run(2);
    ASSERT_EQ(one.cloud.size(), two.cloud.size());
    EXPECT_EQ(std::memcmp(one.cloud.points.data(), two.cloud.points.data(),
                          sizeof(float) * 3 * one.cloud.size()),
              0);
    EXPECT_EQ(one.cloud.label, two.cloud.label);
    EXPECT_EQ(one.points_per_label, two.points_per_label);
    SensorModel other = s;
    other.seed = 2;
    const Scan reseeded = scan(world, other);
    EXPECT_FALSE(reseeded.cloud.size() == one.cloud.size() &&
                 reseeded.cloud.points.isApprox(one.cloud.points));
}

/// Range of the exact surface along a direction, or infinity.
float surface_range(const ScanWorld& world, const Eigen::Vector3f& origin,
                    const Eigen::Vector3f& direction) {
    const auto hit = world.first_hit(origin, direction);
    return hit ? hit->range : std::numeric_limits<float>::infinity();
}

TEST(Scan, MixedPixelsAppearOnlyAtDepthEdges) {
    // A post 2 m away in front of a wall 5 m away: depth edges along the post's sides and top.
    const std::vector<LabeledMesh> objects{{test::box_mesh({2, -0.1f, 0}, {2.2f, 0.1f, 1.6f}), 1},
                                           {test::box_mesh({5, -10, 0}, {5.5f, 10, 4}), 2}};
    const ScanWorld world(objects);
    SensorModel s = ideal_sensor();
    s.mixed_pixel_probability = 1;
    s.beam_divergence_deg = 0.5f;
    s.fov_deg = 30;
    s.tilt_min_deg = -30;
    s.tilt_max_deg = 10;
    const Scan result = scan(world, s);
    const float cone = 0.25f * kDeg;
    std::size_t mixed = 0;
    for (std::size_t i = 0; i < result.cloud.size(); ++i) {
        const Eigen::Vector3f ray = point(result, i) - s.position;
        const Eigen::Vector3f d = ray.normalized();
        const float range = ray.norm();
        if (std::abs(range - surface_range(world, s.position, d)) < 1e-3f) continue;
        ++mixed;
        // Around the beam cone there must be surfaces before and behind the mixed range. The
        // rings lie at 1.5 and 0.75 cone radii so that an edge crossing the cone anywhere
        // crosses the outer ring over more than 90 deg, wider than the sample spacing.
        const Eigen::Vector3f u = d.cross(Eigen::Vector3f::UnitZ()).normalized();
        const Eigen::Vector3f v = d.cross(u);
        float nearest = std::numeric_limits<float>::infinity(), farthest = 0;
        for (int k = 0; k < 64; ++k) {
            const float angle = float(k) * 2 * std::numbers::pi_v<float> / 32;
            const float radius = (k < 32 ? 1.5f : 0.75f) * cone;
            const Eigen::Vector3f probe = d + std::tan(radius) * (std::cos(angle) * u + std::sin(angle) * v);
            const float r = surface_range(world, s.position, probe);
            nearest = std::min(nearest, r);
            farthest = std::max(farthest, std::isinf(r) ? 0.0f : r);
        }
        EXPECT_GT(farthest - nearest, s.mixed_pixel_min_gap) << "point " << i;
        EXPECT_GE(range, nearest - 1e-3f) << "point " << i;
        EXPECT_LE(range, farthest + 1e-3f) << "point " << i;
    }
    // The post's outline is about 2 x 1.6 m + 0.2 m long at 2 m: dozens of edge rays.
    EXPECT_GT(mixed, 50u);
    EXPECT_LT(mixed, result.cloud.size() / 10);
    s.mixed_pixel_probability = 0;
    const Scan clean = scan(world, s);
    for (std::size_t i = 0; i < clean.cloud.size(); ++i) {
        const Eigen::Vector3f ray = point(clean, i) - s.position;
        ASSERT_NEAR(ray.norm(), surface_range(world, s.position, ray), 1e-3f);
    }
}

TEST(Scan, DropoutsNearTheConfiguredRate) {
    const std::vector<LabeledMesh> objects{room()};
    const ScanWorld world(objects);
    SensorModel s = ideal_sensor();
    s.dropout_probability = 0.1f;
    const Scan result = scan(world, s);
    const double n = double(result.rays_cast), p = 0.1;
    const double lost = n - double(result.cloud.size());
    EXPECT_NEAR(lost, n * p, 5 * std::sqrt(n * p * (1 - p)));
}

TEST(Scan, NoReturnOutsideTheRangesOrAtGrazingIncidence) {
    // The floor alone: at 1.5 m height, incidence beyond 80 deg starts 1.5 / tan 10 deg away.
    const ScanWorld floor(std::span<const LabeledMesh>{});
    SensorModel s = ideal_sensor();
    s.max_incidence_deg = 80;
    const Scan grazing = scan(floor, s);
    float farthest = 0;
    for (std::size_t i = 0; i < grazing.cloud.size(); ++i)
        farthest = std::max(farthest, point(grazing, i).head<2>().norm());
    EXPECT_LE(farthest, 1.5f / std::tan(10 * kDeg) + 1e-3f);
    EXPECT_GT(farthest, 8.0f);
    s.max_incidence_deg = 90;
    s.max_range = 6;
    const Scan near = scan(floor, s);
    for (std::size_t i = 0; i < near.cloud.size(); ++i)
        ASSERT_LE((point(near, i) - s.position).norm(), 6.0f + 1e-4f);
    // A case closer than min_range all round blinds the laser instead of letting it see the room.
    const Eigen::Vector3f half(0.05f, 0.05f, 0.05f);
    const std::vector<LabeledMesh> objects{{test::box_mesh(s.position - half, s.position + half), 2}, room()};
    s.max_range = 30;
    EXPECT_TRUE(scan(ScanWorld(objects), s).cloud.empty());
    EXPECT_EQ(scan(ScanWorld(std::span(objects).subspan(1)), s).cloud.size(), near.rays_cast);
}

}  // namespace
}  // namespace vpod::scanner
