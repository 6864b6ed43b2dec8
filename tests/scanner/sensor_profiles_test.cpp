// The sensor profiles: each one's ray geometry, noise and dropouts, the height it stands at,
// determinism, the strictness of its JSON keys, and acquisition with it.

#include "vpod/scanner/acquire.hpp"
#include "vpod/scanner/furniture.hpp"
#include "vpod/scanner/scanner.hpp"
#include "vpod/scanner/scene.hpp"
#include "vpod/scanner/sensor_profiles.hpp"

#include "../support/box_surface.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod::scanner {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// The profile with every error off: rays land exactly on the surfaces.
SensorModel ideal(std::string_view profile) {
    SensorModel s = sensor_profile(profile);
    s.range_noise_sigma = 0;
    s.range_noise_quadratic = 0;
    s.inverse_range_step = 0;
    s.angular_jitter_deg = 0;
    s.mixed_pixel_probability = 0;
    s.dropout_probability = 0;
    s.max_incidence_deg = 90;
    return s;
}

/// A closed room of 10 x 8 x 3 m around the origin, seen from inside.
std::vector<LabeledMesh> room() { return {{test::box_mesh({-5, -4, 0}, {5, 4, 3}), 1}}; }

Eigen::Vector3d direction(const Scan& scan, const SensorModel& s, std::size_t i) {
    return (scan.cloud.points.col(Eigen::Index(i)) - s.position).cast<double>().normalized();
}

/// Points in the frame of the sensor's VIEWPOINT (x along the optical axis, y left, z up).
Eigen::Vector3d in_sensor_frame(const Scan& scan, std::size_t i) {
    const Viewpoint& v = scan.cloud.viewpoint;
    return v.orientation.conjugate() * (scan.cloud.points.col(Eigen::Index(i)).cast<double>() - v.origin);
}

std::string validate_message(const SensorModel& s) {
    try {
        validate(s);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return {};
}

TEST(SensorProfiles, AreNamedDescribedValidAndPtuHokuyoIsTheDefaultLaser) {
    std::vector<std::string> names;
    for (const SensorProfile& p : sensor_profiles()) {
        names.emplace_back(p.name);
        EXPECT_FALSE(p.description.empty()) << p.name;
        EXPECT_EQ(p.description.find('\n'), std::string_view::npos) << p.name;
        EXPECT_NO_THROW(validate(p.sensor)) << p.name;
        EXPECT_EQ(find_sensor_profile(p.name), &p);
    }
    EXPECT_EQ(names, (std::vector<std::string>{"ptu-hokuyo", "sparse-360", "kinect"}));
    EXPECT_EQ(sensor_profile_names(), "ptu-hokuyo, sparse-360, kinect");
    EXPECT_EQ(sensor_to_json(sensor_profile("ptu-hokuyo")), sensor_to_json(SensorModel{}));
    EXPECT_EQ(ray_count(sensor_profile("ptu-hokuyo")), 1081u * 161u);
    EXPECT_EQ(ray_count(sensor_profile("sparse-360")), 360u * 106u);
    EXPECT_EQ(ray_count(sensor_profile("kinect")), 640u * 480u);
    EXPECT_FLOAT_EQ(sensor_profile("ptu-hokuyo").position.z(), 1.5f);
    EXPECT_FLOAT_EQ(sensor_profile("sparse-360").position.z(), 1.27f);
    EXPECT_FLOAT_EQ(sensor_profile("kinect").position.z(), 1.35f);
    EXPECT_EQ(find_sensor_profile("Kinect"), nullptr);
    try {
        (void)sensor_profile("velodyne");
        ADD_FAILURE() << "made up a profile";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("'velodyne'"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("ptu-hokuyo, sparse-360, kinect"), std::string::npos) << e.what();
    }
}

TEST(SensorProfiles, Sparse360StepsOneDegreeInAzimuthAndElevationWithoutRepeatingAnAzimuth) {
    const SensorModel s = ideal("sparse-360");
    const std::vector<LabeledMesh> objects = room();
    const Scan result = scan(ScanWorld(objects), s);
    constexpr std::size_t kColumns = 360, kLines = 106;
    ASSERT_EQ(result.rays_cast, kColumns * kLines);
    ASSERT_EQ(result.cloud.size(), result.rays_cast);  // a closed room returns every ray, in ray order
    const auto azimuth = [&](std::size_t i) {
        const Eigen::Vector3d d = direction(result, s, i);
        return std::atan2(d.y(), d.x()) / kDeg;
    };
    const auto elevation = [&](std::size_t i) { return std::asin(direction(result, s, i).z()) / kDeg; };
    EXPECT_NEAR(elevation(0), -60, 1e-3);
    EXPECT_NEAR(elevation(result.cloud.size() - 1), 45, 1e-3);
    EXPECT_NEAR(azimuth(0), -180, 1e-3);
    EXPECT_NEAR(azimuth(kColumns - 1), 179, 1e-3);  // 360 deg: the first azimuth is not cast again
    for (std::size_t line = 0; line < kLines; line += 15)
        for (std::size_t column = 0; column < kColumns; ++column) {
            const std::size_t i = line * kColumns + column;
            if (column + 1 < kColumns) {
                EXPECT_NEAR(azimuth(i + 1) - azimuth(i), 1.0, 1e-3) << line << " " << column;
                EXPECT_NEAR(elevation(i + 1), elevation(i), 1e-3);
                // On the sphere the neighbours are 1 deg x cos(elevation) apart.
                const double apart = std::acos(std::min(1.0, direction(result, s, i).dot(direction(result, s, i + 1))));
                EXPECT_NEAR(apart / kDeg, std::cos(elevation(i) * kDeg), 2e-3) << line << " " << column;
            }
            if (line + 1 < kLines) {
                EXPECT_NEAR(elevation(i + kColumns) - elevation(i), 1.0, 1e-3) << line << " " << column;
                EXPECT_NEAR(azimuth(i + kColumns), azimuth(i), 1e-3);
            }
        }
}

TEST(SensorProfiles, KinectCastsOneRayPerPixelInsideItsFrustumWithTheCornersAtTheEdges) {
    SensorModel s = ideal("kinect");
    s.pitch_deg = 0;
    s.max_range = 10;
    // A wall 2 m ahead fills the whole image: every pixel returns.
    const std::vector<LabeledMesh> wall{{test::box_mesh({2, -10, -10}, {3, 10, 10}), 1}};
    const Scan result = scan(ScanWorld(wall, false), s);
    ASSERT_EQ(result.rays_cast, 640u * 480u);
    ASSERT_EQ(result.cloud.size(), 640u * 480u);
    double widest = 0, tallest = 0;
    for (std::size_t i = 0; i < result.cloud.size(); ++i) {
        const Eigen::Vector3d p = in_sensor_frame(result, i);
        widest = std::max(widest, std::abs(std::atan2(p.y(), p.x())) / kDeg);
        tallest = std::max(tallest, std::abs(std::atan2(p.z(), p.x())) / kDeg);
        ASSERT_NEAR(p.x(), 2.0, 1e-4) << i;  // depth is the wall's distance for every pixel
    }
    // Pixel centres: the outermost lie half a pixel (0.09 deg) inside the 57 x 43 deg edges.
    EXPECT_LT(widest, 28.5);
    EXPECT_GT(widest, 28.5 - 0.1);
    EXPECT_LT(tallest, 21.5);
    EXPECT_GT(tallest, 21.5 - 0.1);
    // Rows from the top, each from the left (+y): the first ray is the top-left corner.
    const Eigen::Vector3d first = in_sensor_frame(result, 0), last = in_sensor_frame(result, result.cloud.size() - 1);
    EXPECT_GT(first.y(), 0);
    EXPECT_GT(first.z(), 0);
    EXPECT_NEAR(std::atan2(first.y(), first.x()) / kDeg, widest, 1e-3);
    EXPECT_NEAR(std::atan2(first.z(), first.x()) / kDeg, tallest, 1e-3);
    EXPECT_LT(last.y(), 0);
    EXPECT_LT(last.z(), 0);
}

TEST(SensorProfiles, APitchedAndTurnedCameraLooksAlongItsViewpoint) {
    SensorModel s = ideal("kinect");
    s.yaw_deg = 30;
    s.pitch_deg = -35;
    s.max_range = 20;
    const std::vector<LabeledMesh> objects = room();
    const Scan result = scan(ScanWorld(objects), s);
    ASSERT_EQ(result.cloud.size(), result.rays_cast);
    const Eigen::Vector3d axis = result.cloud.viewpoint.orientation * Eigen::Vector3d::UnitX();
    EXPECT_NEAR(std::asin(axis.z()) / kDeg, -35, 1e-6);
    EXPECT_NEAR(std::atan2(axis.y(), axis.x()) / kDeg, 30, 1e-6);
    EXPECT_EQ(result.cloud.viewpoint.origin, s.position.cast<double>());
    for (std::size_t i = 0; i < result.cloud.size(); i += 97) {
        const Eigen::Vector3d p = in_sensor_frame(result, i);
        ASSERT_GT(p.x(), 0);
        ASSERT_LT(std::abs(std::atan2(p.y(), p.x())) / kDeg, 28.5) << i;
        ASSERT_LT(std::abs(std::atan2(p.z(), p.x())) / kDeg, 21.5) << i;
    }
    // The four centre pixels straddle the optical axis.
    const std::size_t centre = 239 * 640 + 319;
    const Eigen::Vector3d mean = (direction(result, s, centre) + direction(result, s, centre + 1) +
                                  direction(result, s, centre + 640) + direction(result, s, centre + 641))
                                     .normalized();
    EXPECT_LT(std::acos(std::min(1.0, mean.dot(axis))) / kDeg, 0.01);
}

/// Sigma of the depth error of a level camera on a wall `distance` ahead.
double depth_sigma(const SensorModel& camera, float distance) {
    const std::vector<LabeledMesh> wall{{test::box_mesh({distance, -20, -20}, {distance + 1, 20, 20}), 1}};
    const Scan result = scan(ScanWorld(wall, false), camera);
    EXPECT_GT(result.cloud.size(), result.rays_cast * 9 / 10);
    double sum = 0, sum_squares = 0;
    for (std::size_t i = 0; i < result.cloud.size(); ++i) {
        const double error = in_sensor_frame(result, i).x() - distance;
        sum += error;
        sum_squares += error * error;
    }
    const double n = double(result.cloud.size()), mean = sum / n;
    EXPECT_NEAR(mean, 0, 5 * std::sqrt(sum_squares / n) / std::sqrt(n)) << distance;
    return std::sqrt(sum_squares / n - mean * mean);
}

TEST(SensorProfiles, KinectDepthNoiseGrowsWithDepthSquared) {
    SensorModel s = ideal("kinect");
    s.pitch_deg = 0;
    s.range_noise_quadratic = sensor_profile("kinect").range_noise_quadratic;
    ASSERT_FLOAT_EQ(s.range_noise_quadratic, 1.4e-3f);
    const double near = depth_sigma(s, 1.0f), far = depth_sigma(s, 3.0f);
    EXPECT_NEAR(near, 1.4e-3, 1.4e-3 * 0.02);  // 307k samples: sigma within ~0.3 %
    EXPECT_NEAR(far, 1.4e-3 * 9, 1.4e-3 * 9 * 0.02);
    EXPECT_NEAR(far / near, 9, 9 * 0.03);
    // With the disparity steps too (the profile's), depths lie on 1 / (k step) and the error
    // still grows as depth squared.
    s.inverse_range_step = sensor_profile("kinect").inverse_range_step;
    const std::vector<LabeledMesh> wall{{test::box_mesh({2, -20, -20}, {3, 20, 20}), 1}};
    const Scan stepped = scan(ScanWorld(wall, false), s);
    std::set<float> depths;
    for (std::size_t i = 0; i < stepped.cloud.size(); ++i) {
        const double depth = in_sensor_frame(stepped, i).x();
        const double steps = 1 / (depth * double(s.inverse_range_step));
        ASSERT_NEAR(steps, std::round(steps), 2e-3) << depth;
        depths.insert(float(std::round(steps)));
    }
    EXPECT_GT(depths.size(), 3u);
    EXPECT_LT(depths.size(), 20u);
    EXPECT_NEAR(depth_sigma(s, 3.0f) / depth_sigma(s, 1.0f), 9, 9 * 0.1);
}

TEST(SensorProfiles, KinectLosesGrazingFloorAndRandomPixels) {
    // The profile pitched 20 deg down from 1.35 m: the floor meets the rays beyond 70 deg of
    // incidence once their depression is under 20 deg, 1.35 / tan 20 deg = 3.71 m out.
    SensorModel s = ideal("kinect");
    s.max_incidence_deg = sensor_profile("kinect").max_incidence_deg;
    const ScanWorld floor(std::span<const LabeledMesh>{});
    const Scan grazing = scan(floor, s);
    ASSERT_GT(grazing.cloud.size(), 10000u);
    float farthest = 0;
    for (Eigen::Index i = 0; i < grazing.cloud.points.cols(); ++i)
        farthest = std::max(farthest, grazing.cloud.points.col(i).head<2>().norm());
    EXPECT_LT(farthest, 1.35f / std::tan(20 * float(kDeg)) + 1e-3f);
    EXPECT_GT(farthest, 3.2f);
    s.max_incidence_deg = 90;
    float unlimited = 0;
    const Scan every = scan(floor, s);
    for (Eigen::Index i = 0; i < every.cloud.points.cols(); ++i)
        unlimited = std::max(unlimited, every.cloud.points.col(i).head<2>().norm());
    EXPECT_GT(unlimited, 4.0f);  // out to the 4.5 m depth limit
    EXPECT_GT(every.cloud.size(), grazing.cloud.size());

    // Dark spots: 3 % of the pixels on a wall facing the camera, at random.
    s = sensor_profile("kinect");
    s.pitch_deg = 0;
    const std::vector<LabeledMesh> wall{{test::box_mesh({2, -10, -10}, {3, 10, 10}), 1}};
    const Scan spotted = scan(ScanWorld(wall, false), s);
    const double n = double(spotted.rays_cast), p = 0.03;
    EXPECT_NEAR(n - double(spotted.cloud.size()), n * p, 5 * std::sqrt(n * p * (1 - p)));
}

TEST(SensorProfiles, TheSensorStandsAtItsHeight) {
    // The nearest floor ring of the 360 deg laser is at height / tan 60 deg.
    for (const float height : {1.0f, 1.27f, 1.5f}) {
        SensorModel s = ideal("sparse-360");
        s.position.z() = height;
        s.max_range = 1000;  // the floor 1 deg below the horizon lies 57-86 m out
        const Scan result = scan(ScanWorld(std::span<const LabeledMesh>{}), s);
        ASSERT_EQ(result.cloud.size(), 360u * 60u);  // the 60 lines below the horizon
        float nearest = std::numeric_limits<float>::infinity();
        for (Eigen::Index i = 0; i < result.cloud.points.cols(); ++i) {
            ASSERT_NEAR(result.cloud.points(2, i), 0.0f, 1e-4f);
            nearest = std::min(nearest, result.cloud.points.col(i).head<2>().norm());
        }
        EXPECT_NEAR(nearest, height / std::tan(60 * float(kDeg)), 1e-3f) << height;
        EXPECT_FLOAT_EQ(float(result.cloud.viewpoint.origin.z()), height);
    }
}

TEST(SensorProfiles, EachGivesTheSameCloudOnOneAndTwoThreads) {
    std::vector<LabeledMesh> objects = room();
    objects.push_back({test::box_mesh({2, -0.5f, 0}, {2.6f, 0.5f, 0.9f}), 2});
    objects.push_back({test::box_mesh({1.5f, 1, 0}, {2, 2, 1.8f}), 3});
    const ScanWorld world(objects);
    for (const SensorProfile& profile : sensor_profiles()) {
        const auto run = [&](int threads) {
            const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
            return scan(world, profile.sensor);
        };
        const Scan one = run(1), two = run(2);
        ASSERT_EQ(one.cloud.size(), two.cloud.size()) << profile.name;
        EXPECT_GT(one.cloud.size(), one.rays_cast / 2) << profile.name;
        EXPECT_EQ(std::memcmp(one.cloud.points.data(), two.cloud.points.data(), sizeof(float) * 3 * one.cloud.size()), 0)
            << profile.name;
        EXPECT_EQ(one.cloud.label, two.cloud.label) << profile.name;
        EXPECT_GT(one.points_per_label.at(2), 100u) << profile.name;
    }
}

TEST(SensorProfiles, SampleSpacingIsTheGridsMeanAngularStepTimesTheRange) {
    constexpr double kRadian = std::numbers::pi / 180;
    // ptu-hokuyo 0.25 x 0.5 deg, sparse-360 1 x 1 deg, the Kinect 57 / 640 x 43 / 480 deg a pixel.
    EXPECT_NEAR(sample_spacing_m(sensor_profile("ptu-hokuyo"), 3), 3 * std::sqrt(0.25 * 0.5) * kRadian, 1e-6);
    EXPECT_NEAR(sample_spacing_m(sensor_profile("sparse-360"), 3), 3 * kRadian, 1e-6);
    EXPECT_NEAR(sample_spacing_m(sensor_profile("kinect"), 2), 2 * std::sqrt(57.0 / 640 * 43.0 / 480) * kRadian, 1e-6);
    EXPECT_NEAR(sample_spacing_m(sensor_profile("sparse-360"), 6), 2 * sample_spacing_m(sensor_profile("sparse-360"), 3),
                1e-6);
}

TEST(SensorProfiles, ValidateNamesTheBadField) {
    const SensorModel kinect = sensor_profile("kinect");
    const auto refused = [&](auto change, const std::string& field) {
        SensorModel s = kinect;
        change(s);
        EXPECT_NE(validate_message(s).find(field), std::string::npos) << field << ": " << validate_message(s);
    };
    const float nan = std::numeric_limits<float>::quiet_NaN();
    refused([](SensorModel& s) { s.hfov_deg = 0; }, "hfov_deg");
    refused([](SensorModel& s) { s.hfov_deg = 180; }, "hfov_deg");
    refused([&](SensorModel& s) { s.vfov_deg = nan; }, "vfov_deg");
    refused([](SensorModel& s) { s.columns = 0; }, "columns");
    refused([](SensorModel& s) { s.rows = 0; }, "rows");
    refused([](SensorModel& s) { s.columns = s.rows = 5000; }, "20 million");
    refused([](SensorModel& s) { s.pitch_deg = -91; }, "pitch_deg");
    refused([](SensorModel& s) { s.range_noise_quadratic = -1e-3f; }, "range_noise_quadratic");
    refused([&](SensorModel& s) { s.inverse_range_step = nan; }, "inverse_range_step");
    refused([](SensorModel& s) { s.projection = static_cast<Projection>(7); }, "projection");
    // A laser's grid is checked whatever the projection: a scene may switch it back.
    refused([](SensorModel& s) { s.step_deg = 0; }, "step_deg");
    const ScanWorld world(std::span<const LabeledMesh>{});
    SensorModel huge = kinect;
    huge.columns = 100000;
    huge.rows = 1000;
    EXPECT_THROW((void)scan(world, huge), std::invalid_argument);
}

/// The message parse_scene gives for a scene with this sensor object.
std::string sensor_error(const std::string& sensor) {
    try {
        (void)parse_scene(nlohmann::json::parse(R"({"sensor": )" + sensor + R"(, "objects": []})"), "s.json");
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "accepted";
}

TEST(SensorProfiles, SceneKeysAreCheckedAgainstTheProjection) {
    const auto expect = [](const std::string& sensor, const std::string& pointer, const std::string& words) {
        const std::string message = sensor_error(sensor);
        EXPECT_NE(message.find("s.json: " + pointer + ": "), std::string::npos) << sensor << " -> " << message;
        EXPECT_NE(message.find(words), std::string::npos) << sensor << " -> " << message;
    };
    expect(R"({"position": [0, 0, 1], "projection": "fisheye"})", "/sensor/projection", "nodding, spherical, pinhole");
    expect(R"({"position": [0, 0, 1], "projection": "pinhole", "fov_deg": 60})", "/sensor/fov_deg",
           "not a field of the pinhole projection");
    expect(R"({"position": [0, 0, 1], "columns": 640})", "/sensor/columns", "not a field of the nodding projection");
    expect(R"({"position": [0, 0, 1], "profile": "kinect", "tilt_min_deg": -80})", "/sensor/tilt_min_deg",
           "pinhole");
    expect(R"({"position": [0, 0, 1], "projection": "pinhole", "columns": 1.5})", "/sensor/columns", "whole number");
    expect(R"({"position": [0, 0, 1], "projection": "pinhole", "rows": -4})", "/sensor/rows", "whole number");
    expect(R"({"position": [0, 0, 1], "projection": "pinhole", "rows": 0})", "/sensor/rows", "must be >= 1");
    expect(R"({"position": [0, 0, 1], "projection": "pinhole", "hfov_deg": 175})", "/sensor/hfov_deg", "(0, 170]");
    expect(R"({"position": [0, 0, 1], "profile": "hokuyo"})", "/sensor/profile", "ptu-hokuyo, sparse-360, kinect");
    expect(R"({"position": [0, 0, 1], "range_noise_quadratic": -1})", "/sensor/range_noise_quadratic", ">= 0");

    // A profile stands for all its fields; the scene's keys change some.
    const Scene scene = parse_scene(nlohmann::json::parse(R"({"sensor": {"profile": "kinect", "position": [1, 2, 1.1],
        "max_range": 3.5, "yaw_deg": 45}, "objects": []})"),
                                    "s.json");
    SensorModel expected = sensor_profile("kinect");
    expected.position = {1, 2, 1.1f};
    expected.max_range = 3.5f;
    expected.yaw_deg = 45;
    EXPECT_EQ(sensor_to_json(scene.sensor), sensor_to_json(expected));
    // Written out, the sensor reads back the same, with only its projection's keys.
    const nlohmann::json written = sensor_to_json(scene.sensor);
    EXPECT_EQ(written["projection"], "pinhole");
    EXPECT_FALSE(written.contains("fov_deg"));
    EXPECT_EQ(written["columns"], 640);
    const Scene again = parse_scene({{"sensor", written}, {"objects", nlohmann::json::array()}}, "again.json");
    EXPECT_EQ(sensor_to_json(again.sensor), written);
    // An old scene, without the new keys, is today's laser.
    const Scene old = parse_scene(nlohmann::json::parse(R"({"sensor": {"position": [0, 0, 1.5]}, "objects": []})"), "o.json");
    EXPECT_EQ(sensor_to_json(old.sensor), sensor_to_json(SensorModel{}));
    EXPECT_FALSE(sensor_to_json(old.sensor).contains("columns"));
}

TEST(SensorProfiles, ASensorFileTakesItsPoseFromTheScene) {
    const SensorModel file = parse_sensor_file(nlohmann::json::parse(R"({"profile": "sparse-360", "step_deg": 2})"), "f.json");
    SensorModel expected = sensor_profile("sparse-360");
    expected.step_deg = 2;
    EXPECT_EQ(sensor_to_json(file), sensor_to_json(expected));
    EXPECT_EQ(sensor_to_json(parse_sensor_file(nlohmann::json::object(), "f.json")), sensor_to_json(SensorModel{}));
    for (const char* key : {"position", "yaw_deg", "seed"}) {
        nlohmann::json value = {{"profile", "kinect"}};
        value[key] = key == std::string("position") ? nlohmann::json{0, 0, 1} : nlohmann::json(1);
        try {
            (void)parse_sensor_file(value, "f.json");
            ADD_FAILURE() << "accepted " << key;
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find(std::string("f.json: /") + key + ": comes from the scene"), std::string::npos)
                << e.what();
        }
    }
}

TEST(SensorProfiles, AcquisitionAdaptsEachProfile) {
    EXPECT_EQ(sensor_to_json(acquisition_sensor(SensorModel{})), sensor_to_json(AcquireConfig{}.sensor));
    EXPECT_FLOAT_EQ(AcquireConfig{}.sensor.tilt_min_deg, -85);
    EXPECT_FLOAT_EQ(acquisition_sensor(sensor_profile("sparse-360")).tilt_min_deg, -85);
    SensorModel steep = sensor_profile("sparse-360");
    steep.tilt_min_deg = -90;
    EXPECT_FLOAT_EQ(acquisition_sensor(steep).tilt_min_deg, -90);
    EXPECT_EQ(sensor_to_json(acquisition_sensor(sensor_profile("kinect"))), sensor_to_json(sensor_profile("kinect")));
}

TEST(SensorProfiles, KinectAcquisitionAimsAtTheObjectAndSeesItAtEveryDistance) {
    const TriangleMesh chair = make_builtin("four_leg_chair", {});
    AcquireConfig config;
    config.sensor = acquisition_sensor(sensor_profile("kinect"));
    config.sensor.position.z() = 1.5f;  // the paper's set-up: the nearest object is right below the camera
    config.rotations = 2;
    const std::vector<AcquiredView> views = acquire(chair, config);
    ASSERT_EQ(views.size(), kPaperDistances.size() * 2);
    double previous = -90;
    for (const AcquiredView& view : views) {
        EXPECT_GT(view.cloud.size(), 500u) << view.distance_m << " " << view.rotation_deg;
        for (const std::uint32_t label : view.cloud.label) ASSERT_EQ(label, 1u);
        // Aimed down at the chair, less steeply the farther it stands.
        EXPECT_LT(view.pitch_deg, -10) << view.distance_m;
        if (view.rotation_index == 0) {
            EXPECT_GT(view.pitch_deg, previous) << view.distance_m;
            previous = view.pitch_deg;
        }
        const Eigen::Vector3d axis = view.cloud.viewpoint.orientation * Eigen::Vector3d::UnitX();
        EXPECT_NEAR(std::asin(axis.z()) / kDeg, view.pitch_deg, 1e-3);
    }
    // A level camera at 1.5 m would not see the nearest chair at all.
    AcquireConfig level = config;
    level.sensor.pitch_deg = 0;
    const std::vector<LabeledMesh> placed{
        {transformed(chair, acquisition_pose(level.sensor, kPaperDistances[0], 0)), 1}};
    const Scan unaimed = scan(ScanWorld(placed, false), level.sensor);
    EXPECT_EQ(unaimed.points_per_label.count(1), 0u);
}

}  // namespace
}  // namespace vpod::scanner
