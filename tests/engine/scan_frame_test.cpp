#include "vpod/engine/scan_frame.hpp"

#include "vpod/io/cloud_io.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

float radians(float degrees) { return degrees * std::numbers::pi_v<float> / 180.0f; }

Points to_points(const std::vector<Eigen::Vector3f>& points) {
    Points cloud(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) cloud.col(static_cast<Eigen::Index>(i)) = points[i];
    return cloud;
}

/// A horizontal square at height z (x and y in [x0, x0 + size), `step` grid, 3 mm noise).
void add_square(std::vector<Eigen::Vector3f>& points, float x0, float y0, float size, float z, float step, unsigned seed) {
    std::mt19937 random(seed);
    std::normal_distribution<float> noise(0.0f, 0.003f);
    const int n = static_cast<int>(size / step);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            points.emplace_back(x0 + step * static_cast<float>(i), y0 + step * static_cast<float>(j), z + noise(random));
}

/// A world-frame room corner: a 4 m x 4 m floor (2 cm grid) at z = 0, two walls 2.5 m high and a
/// 0.5 m cube of clutter on the floor.
std::vector<Eigen::Vector3f> room() {
    std::vector<Eigen::Vector3f> points;
    add_square(points, 0.5f, -2.0f, 4.0f, 0.0f, 0.02f, 1);
    for (int i = 0; i < 200; ++i)
        for (int k = 0; k < 125; ++k) {
            const float u = 0.02f * static_cast<float>(i), h = 0.02f * static_cast<float>(k);
            points.emplace_back(4.5f, -2.0f + u, h);
            points.emplace_back(0.5f + u, 2.0f, h);
        }
    for (int i = 0; i < 25; ++i)
        for (int k = 0; k < 25; ++k) points.emplace_back(2.0f + 0.02f * static_cast<float>(i), 0.0f, 0.02f * static_cast<float>(k));
    return points;
}

ScanFrameConfig fitted() {
    ScanFrameConfig config;
    config.floor = FloorMode::fitted;
    return config;
}

/// The largest difference between a prepared point's height and its height in `world`: the
/// levelled frame may turn about z, but every height above the floor must come back.
float height_error(const PreparedScan& prepared, const std::vector<Eigen::Vector3f>& world) {
    float worst = 0;
    for (std::size_t i = 0; i < world.size(); ++i)
        worst = std::max(worst, std::abs(prepared.points(2, static_cast<Eigen::Index>(i)) - world[i].z()));
    return worst;
}

class TiltedShiftedFloor : public ::testing::TestWithParam<float> {};

TEST_P(TiltedShiftedFloor, IsLevelledAndMovedToZeroWithItsHeightAndTiltReported) {
    const float tilt_deg = GetParam();
    // The sensor at the input's origin, 1.27 m above a floor tilted about a horizontal axis.
    const std::vector<Eigen::Vector3f> world = room();
    const Eigen::Vector3f axis = Eigen::Vector3f(1.0f, 2.0f, 0.0f).normalized();
    const Eigen::Isometry3f to_input = Eigen::Translation3f(0.0f, 0.0f, -1.27f) * Eigen::AngleAxisf(radians(tilt_deg), axis);
    const Points input = to_input * to_points(world);

    const PreparedScan prepared = prepare_scan(input, Eigen::Isometry3f::Identity(), fitted());
    ASSERT_TRUE(prepared.floor.found);
    EXPECT_NEAR(prepared.floor.height, -1.27f, 0.005f);
    EXPECT_NEAR(prepared.floor.tilt_deg, tilt_deg, 0.05f);
    EXPECT_NEAR(prepared.floor.sensor_height, 1.27f * std::cos(radians(tilt_deg)), 0.005f);
    EXPECT_GE(prepared.floor.inliers, 40000u);  // the 200 x 200 floor grid, and the walls' and cube's bottom rows
    EXPECT_LT(height_error(prepared, world), 0.01f);
    // input_to_world undoes to_input up to a turn about z.
    const Eigen::Isometry3f round_trip = prepared.input_to_world * to_input;
    EXPECT_NEAR(round_trip.linear()(2, 2), 1.0f, 1e-4f);
    EXPECT_NEAR(round_trip.translation().z(), 0.0f, 0.005f);
    EXPECT_NEAR(prepared.sensor_pose.translation().z(), 1.27f * std::cos(radians(tilt_deg)), 0.005f);
}

INSTANTIATE_TEST_SUITE_P(ScanFrame, TiltedShiftedFloor, ::testing::Values(0.0f, 1.0f, 2.0f, 3.5f, 5.0f));

TEST(ScanFrame, FitsTheFloorOfACameraFrameCloudWithoutAPose) {
    // A y-down camera 1.35 m up, rolled 5 deg about its forward axis and pitched 10 deg down.
    const std::vector<Eigen::Vector3f> world = room();
    const Eigen::Isometry3f camera_to_world = Eigen::Translation3f(0.0f, 0.0f, 1.35f) *
                                              Eigen::AngleAxisf(radians(5.0f), Eigen::Vector3f::UnitX()) *
                                              Eigen::AngleAxisf(radians(10.0f), Eigen::Vector3f::UnitY()) *
                                              Eigen::Isometry3f(camera_to_sensor_rotation());
    const Points camera_points = camera_to_world.inverse() * to_points(world);
    ScanFrameConfig config = fitted();
    config.frame = CloudFrame::camera;
    const PreparedScan prepared = prepare_scan(camera_points, Eigen::Isometry3f::Identity(), config);
    ASSERT_TRUE(prepared.floor.found);
    const float expected_tilt = std::acos(std::cos(radians(5.0f)) * std::cos(radians(10.0f))) * 180.0f / std::numbers::pi_v<float>;
    EXPECT_NEAR(prepared.floor.tilt_deg, expected_tilt, 0.05f);
    EXPECT_NEAR(prepared.floor.sensor_height, 1.35f, 0.005f);
    EXPECT_LT(height_error(prepared, world), 0.01f);
    EXPECT_NEAR(prepared.sensor_pose.translation().z(), 1.35f, 0.005f);
}

TEST(ScanFrame, TakesTheLowestLargePlaneNotABiggerTableTop) {
    // A 2 m x 2 m table top 0.75 m up (1 cm grid: 40000 points) above a floor strip of 10000.
    std::vector<Eigen::Vector3f> points;
    add_square(points, 0.0f, 0.0f, 2.0f, 0.75f, 0.01f, 3);
    const std::size_t table = points.size();
    std::vector<Eigen::Vector3f> strip;
    add_square(strip, 2.2f, 0.0f, 1.0f, 0.0f, 0.01f, 4);
    for (std::size_t i = 0; i < strip.size(); i += 1) {
        Eigen::Vector3f p = strip[i];
        p.y() *= 0.25f;  // 1 m x 0.25 m at a 1 cm x 2.5 mm grid
        points.push_back(p);
    }
    ASSERT_GT(table, 3 * (points.size() - table));
    const Points input = to_points(points);
    const PreparedScan prepared = prepare_scan(input, Eigen::Isometry3f(Eigen::Translation3f(1.0f, 1.0f, 1.5f)), fitted());
    ASSERT_TRUE(prepared.floor.found);
    EXPECT_GE(prepared.floor.planes_found, 2u);
    EXPECT_NEAR(prepared.floor.height, 0.0f, 0.005f);
    EXPECT_NEAR(prepared.points(2, 0), 0.75f, 0.015f);
}

TEST(ScanFrame, ACeilingAboveTheSensorIsNotAFloor) {
    std::vector<Eigen::Vector3f> points;
    add_square(points, 0.0f, 0.0f, 3.0f, 2.5f, 0.02f, 5);
    const PreparedScan prepared = prepare_scan(to_points(points), Eigen::Isometry3f(Eigen::Translation3f(1.0f, 1.0f, 1.5f)), fitted());
    EXPECT_FALSE(prepared.floor.found);
    EXPECT_EQ(prepared.floor.planes_found, 1u);
}

TEST(ScanFrame, WithoutAFloorLeavesTheScanAsItIs) {
    std::vector<Eigen::Vector3f> points;
    for (int i = 0; i < 100; ++i)
        for (int k = 0; k < 100; ++k) {
            points.emplace_back(3.0f, 0.02f * static_cast<float>(i), 0.02f * static_cast<float>(k));
            points.emplace_back(0.02f * static_cast<float>(i), 3.0f, 0.02f * static_cast<float>(k));
        }
    const Points input = to_points(points);
    const PreparedScan prepared = prepare_scan(input, Eigen::Isometry3f::Identity(), fitted());
    EXPECT_FALSE(prepared.floor.found);
    EXPECT_EQ(prepared.floor.mode, FloorMode::fitted);
    EXPECT_TRUE(prepared.points.isApprox(input));
    EXPECT_TRUE(prepared.input_to_world.isApprox(Eigen::Isometry3f::Identity()));
}

TEST(ScanFrame, AKnownFloorHeightShiftsTheScan) {
    Points input(3, 2);
    input << 0, 1, 0, 1, -1.27f, 0.5f;
    ScanFrameConfig config;
    config.floor = FloorMode::known;
    config.floor_z = -1.27f;
    const PreparedScan prepared = prepare_scan(input, Eigen::Isometry3f::Identity(), config);
    EXPECT_NEAR(prepared.points(2, 0), 0.0f, 1e-6f);
    EXPECT_NEAR(prepared.points(2, 1), 1.77f, 1e-6f);
    EXPECT_NEAR(prepared.sensor_pose.translation().z(), 1.27f, 1e-6f);
    EXPECT_TRUE(prepared.floor.found);
}

TEST(ScanFrame, TheAssumedFloorChangesNothing) {
    Points input(3, 3);
    input << 0, 1, 2, 0, 1, 2, 0.1f, 0.5f, 1.5f;
    const PreparedScan prepared = prepare_scan(input, Eigen::Isometry3f(Eigen::Translation3f(0.0f, 0.0f, 1.5f)), {});
    EXPECT_TRUE(prepared.points.isApprox(input));
    EXPECT_EQ(prepared.kept, 3u);
    EXPECT_FLOAT_EQ(prepared.floor.sensor_height, 1.5f);
}

TEST(ScanFrame, UpAxesRotateOntoZ) {
    const std::pair<const char*, Eigen::Vector3f> axes[] = {
        {"x", Eigen::Vector3f::UnitX()},   {"y", Eigen::Vector3f::UnitY()},   {"z", Eigen::Vector3f::UnitZ()},
        {"-x", -Eigen::Vector3f::UnitX()}, {"-y", -Eigen::Vector3f::UnitY()}, {"-z", -Eigen::Vector3f::UnitZ()}};
    for (const auto& [name, axis] : axes) {
        const std::optional<UpAxis> up = parse_up_axis(name);
        ASSERT_TRUE(up) << name;
        const Eigen::Matrix3f r = up_axis_rotation(*up);
        EXPECT_TRUE((r * axis).isApprox(Eigen::Vector3f::UnitZ())) << name;
        EXPECT_NEAR(r.determinant(), 1.0f, 1e-6f) << name;
    }
    EXPECT_FALSE(parse_up_axis("up"));
    EXPECT_FALSE(parse_up_axis("+z"));

    // A y-up cloud with its floor at y = -1.27: levelled like a z-up one.
    const std::vector<Eigen::Vector3f> world = room();
    Points input = to_points(world);
    input.row(1).swap(input.row(2));  // (x, z, y): y up, but mirrored ...
    input.row(0) *= -1.0f;            // ... and -x keeps it a rotation
    input.row(1).array() -= 1.27f;
    ScanFrameConfig config = fitted();
    config.up = UpAxis::y;
    const PreparedScan prepared = prepare_scan(input, Eigen::Isometry3f::Identity(), config);
    ASSERT_TRUE(prepared.floor.found);
    EXPECT_NEAR(prepared.floor.height, -1.27f, 0.005f);
    EXPECT_NEAR(prepared.floor.tilt_deg, 0.0f, 0.1f);
    EXPECT_LT(height_error(prepared, world), 0.01f);
}

TEST(ScanFrame, CollapsesExactDuplicatesToTheirFirstCopy) {
    Points input(3, 7);
    input << 1, 2, 1, 1, 0.0f, -0.0f, kNaN,  //
        1, 2, 1, 1, 0, 0, 0,                 //
        1, 2, 1, 1.00001f, 0, 0, 0;
    const PreparedScan prepared = prepare_scan(input, Eigen::Isometry3f::Identity(), {});
    EXPECT_EQ(prepared.duplicates, 2u);  // column 2 (of 0) and column 5 (-0 is 0, of column 4)
    EXPECT_EQ(prepared.non_finite, 1u);
    EXPECT_EQ(prepared.kept, 4u);
    EXPECT_TRUE(prepared.points.col(0).allFinite());
    EXPECT_FALSE(prepared.points.col(2).allFinite());
    EXPECT_TRUE(prepared.points.col(3).allFinite());
    EXPECT_TRUE(prepared.points.col(4).allFinite());
    EXPECT_FALSE(prepared.points.col(5).allFinite());

    // Every point stored twice, as room scans do: half collapsed.
    const Points room_points = to_points(room());
    Points doubled(3, 2 * room_points.cols());
    doubled << room_points, room_points;
    const PreparedScan twice = prepare_scan(doubled, Eigen::Isometry3f::Identity(), {});
    EXPECT_EQ(twice.duplicates, static_cast<std::size_t>(room_points.cols()));

    ScanFrameConfig keep;
    keep.collapse_duplicates = false;
    EXPECT_EQ(prepare_scan(doubled, Eigen::Isometry3f::Identity(), keep).duplicates, 0u);
}

TEST(ScanFrame, DropsPointsNearTheSensorAndOutsideTheCrop) {
    Points input(3, 5);
    input << 0.1f, 0.5f, 3.0f, -3.0f, 1.0f,  //
        0, 0, 0, 0, 0,                       //
        1.5f, 1.5f, 0.5f, 0.5f, 9.0f;
    ScanFrameConfig config;
    config.min_range = 0.6f;
    config.crop = Eigen::AlignedBox3f(Eigen::Vector3f(-5, -5, -1), Eigen::Vector3f(5, 5, 5));
    const PreparedScan prepared = prepare_scan(input, Eigen::Isometry3f(Eigen::Translation3f(0.0f, 0.0f, 1.5f)), config);
    EXPECT_EQ(prepared.within_min_range, 2u);
    EXPECT_EQ(prepared.outside_crop, 1u);
    EXPECT_EQ(prepared.kept, 2u);
    EXPECT_FALSE(prepared.points.col(0).allFinite());
    EXPECT_TRUE(prepared.points.col(2).allFinite());
    EXPECT_FALSE(prepared.points.col(4).allFinite());
}

TEST(ScanFrame, RefusesBadConfigurationsAndPoses) {
    const Points input = Points::Zero(3, 3);
    const auto refused = [&](const ScanFrameConfig& config) {
        EXPECT_THROW(prepare_scan(input, Eigen::Isometry3f::Identity(), config), std::invalid_argument);
    };
    ScanFrameConfig config;
    config.min_range = kNaN;
    refused(config);
    config = {};
    config.min_range = -1.0f;
    refused(config);
    config = {};
    config.crop = Eigen::AlignedBox3f(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 0, 1));
    refused(config);
    config.crop = Eigen::AlignedBox3f(Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, kNaN, 1));
    refused(config);
    config = {};
    config.floor = FloorMode::known;
    config.floor_z = std::numeric_limits<float>::infinity();
    refused(config);
    config = {};
    config.frame = CloudFrame::camera;
    config.up = UpAxis::x;
    refused(config);
    config = fitted();
    config.fit.distance_threshold = 0.0f;
    refused(config);
    config = fitted();
    config.fit.max_tilt_deg = 90.0f;
    refused(config);
    Eigen::Isometry3f skewed = Eigen::Isometry3f::Identity();
    skewed.linear()(0, 1) = 0.5f;
    EXPECT_THROW(prepare_scan(input, skewed, {}), std::invalid_argument);
    Eigen::Isometry3f far = Eigen::Isometry3f::Identity();
    far.translation().x() = kNaN;
    EXPECT_THROW(prepare_scan(input, far, {}), std::invalid_argument);
}

TEST(ScanFrame, IsTheSameOnOneThreadAndMany) {
    const Eigen::Isometry3f to_input = Eigen::Translation3f(0.0f, 0.0f, -1.27f) * Eigen::AngleAxisf(radians(2.0f), Eigen::Vector3f::UnitY());
    const Points input = to_input * to_points(room());
    const PreparedScan many = prepare_scan(input, Eigen::Isometry3f::Identity(), fitted());
    PreparedScan one;
    {
        tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
        one = prepare_scan(input, Eigen::Isometry3f::Identity(), fitted());
    }
    EXPECT_TRUE(one.input_to_world.matrix() == many.input_to_world.matrix());
    EXPECT_EQ(one.floor.inliers, many.floor.inliers);
    EXPECT_TRUE(one.points.cwiseEqual(many.points).all());
}

TEST(ScanFrame, FindsOffice1sFloor) {
    // Expected values from independent total least-squares fits (tests/tools/real_scans_test.sh
    // checks the CLI against the same): on the floor points within 4.5 m of the camera (the
    // Kinect's working range; beyond it office1's floor is visibly bent, its fitted pitch -4.5
    // deg), refitted three times on its points within 3 cm: sensor 1.340 m above the floor,
    // tilt 4.62 deg (4.6 deg roll, 0.5 deg pitch), so the floor's z under the camera is -1.340 /
    // cos(4.62 deg) = -1.344. A patch picked on the RGB image (rows 400-471, columns 270-399,
    // carpet between the chair and the bag) gives 1.324 m and 4.55 deg: the floor is seen only
    // 3-5 m away, and its pitch, extrapolated back to the camera, fixes the height to about 2 cm.
    const PointCloud scan = read_cloud(std::filesystem::path(VPOD_DATA_DIR) / "pcl" / "office1.pcd");
    ScanFrameConfig config = fitted();
    config.frame = CloudFrame::camera;
    const PreparedScan prepared = prepare_scan(scan.points, Eigen::Isometry3f::Identity(), config);
    ASSERT_TRUE(prepared.floor.found);
    EXPECT_NEAR(prepared.floor.sensor_height, 1.340f, 0.02f);
    EXPECT_NEAR(prepared.floor.height, -1.344f, 0.02f);
    EXPECT_NEAR(prepared.floor.tilt_deg, 4.62f, 1.0f);
    EXPECT_GT(prepared.floor.inliers, 10000u);
    EXPECT_EQ(prepared.duplicates, 0u);
    EXPECT_EQ(prepared.non_finite, 307200u - prepared.kept);
}

}  // namespace
}  // namespace vpod
