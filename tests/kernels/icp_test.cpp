#include "vpod/kernels/icp.hpp"
#include "vpod/kernels/normals.hpp"

#include "vpod/io/cloud_io.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

Eigen::Matrix4f rigid(const Eigen::Vector3f& axis, double angle_deg, const Eigen::Vector3f& translation) {
    Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
    t.topLeftCorner<3, 3>() = Eigen::AngleAxisf(static_cast<float>(angle_deg * kDegree), axis.normalized()).toRotationMatrix();
    t.topRightCorner<3, 1>() = translation;
    return t;
}

Points transformed(const Points& points, const Eigen::Matrix4f& t) {
    return (t.topLeftCorner<3, 3>() * points).colwise() + t.topRightCorner<3, 1>();
}

Eigen::Vector3f centroid(const Points& points) { return points.rowwise().mean(); }

/// The detector's first guess: `source` moved so that its centroid lies on the target's.
Eigen::Matrix4f centroid_start(const Points& source, const Points& target) {
    Eigen::Matrix4f start = Eigen::Matrix4f::Identity();
    start.topRightCorner<3, 1>() = centroid(target) - centroid(source);
    return start;
}

double rotation_error_deg(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b) {
    const Eigen::Matrix3d r = (a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>()).cast<double>();
    return std::acos(std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0)) / kDegree;
}

struct MilkCarton : ::testing::Test {
    // 13,704 points of PCL's milk carton scan (Kinect, metres, about 0.1 x 0.2 m).
    Points target = read_cloud(VPOD_DATA_DIR "/pcl/milk.pcd").points;
};

TEST_F(MilkCarton, RecoversAKnownRigidTransformFromTheCentroidAlignment) {
    // The source is the target moved away by a 12 degree tilted rotation and 3 cm; ICP starts
    // from the centroid translation, as the detector does, and must find the inverse motion.
    const Eigen::Matrix4f moved = rigid({0.2f, 0.3f, 1.0f}, 12.0, {0.03f, -0.02f, 0.01f});
    const Points source = transformed(target, moved);
    const PointIndex index(target);
    ASSERT_EQ(index.size(), static_cast<std::size_t>(target.cols()));
    const Eigen::Matrix4f initial = centroid_start(source, target);

    const IcpResult result = align_icp(source, index, initial, {.max_correspondence_distance = 0.05f});
    const Eigen::Matrix4f expected = moved.inverse();
    EXPECT_TRUE(result.converged);
    EXPECT_LT(rotation_error_deg(result.transform, expected), 0.05);
    EXPECT_LT((result.transform.topRightCorner<3, 1>() - expected.topRightCorner<3, 1>()).norm(), 5e-4f);
    EXPECT_LT(result.rms, 1e-3f);  // the same points, so nearly zero residual
    // A stride of ceil(13704 / 1000) = 14 leaves 979 points, every one paired.
    EXPECT_EQ(result.source_points_used, 979u);
    EXPECT_EQ(result.correspondences, 979u);
    EXPECT_GT(result.iterations, 1u);
    EXPECT_LE(result.iterations, 50u);
}

TEST_F(MilkCarton, UprightAndPlanarMotionsRecoverATurnAboutZAndNeverTilt) {
    // Moved by a turn about z and a shift: upright ICP undoes both, planar all but the height.
    const Eigen::Matrix4f moved = rigid({0, 0, 1}, 9.0, {0.03f, -0.02f, 0.01f});
    const Points source = transformed(target, moved);
    const PointIndex index(target);
    const Eigen::Matrix4f initial = centroid_start(source, target);
    const Eigen::Matrix4f expected = moved.inverse();
    for (const IcpMotion motion : {IcpMotion::upright, IcpMotion::planar}) {
        SCOPED_TRACE(icp_motion_name(motion));
        const IcpResult result =
            align_icp(source, index, initial, {.max_correspondence_distance = 0.05f, .motion = motion});
        EXPECT_LT(rotation_error_deg(result.transform, expected), 0.05);
        EXPECT_LT(tilt_from_upright_deg(result.transform.topLeftCorner<3, 3>()), 1e-4);
        EXPECT_LT((result.transform.topLeftCorner<2, 4>().rightCols<1>() - expected.topLeftCorner<2, 4>().rightCols<1>()).norm(),
                  5e-4f);
        // Planar keeps the initial height; upright finds it.
        EXPECT_NEAR(result.transform(2, 3), motion == IcpMotion::planar ? initial(2, 3) : expected(2, 3), 5e-4f);
    }
    // Pulled towards a tilt, upright motion stays upright where rigid motion follows.
    const Points tipped = transformed(target, rigid({1, 0, 0}, 8.0, {0, 0, 0}));
    const IcpResult rigid_fit = align_icp(tipped, index, Eigen::Matrix4f::Identity(), {.max_correspondence_distance = 0.05f});
    const IcpResult upright_fit = align_icp(tipped, index, Eigen::Matrix4f::Identity(),
                                            {.max_correspondence_distance = 0.05f, .motion = IcpMotion::upright});
    EXPECT_GT(tilt_from_upright_deg(rigid_fit.transform.topLeftCorner<3, 3>()), 7.0);
    EXPECT_LT(tilt_from_upright_deg(upright_fit.transform.topLeftCorner<3, 3>()), 1e-4);
}

/// The target's normals, as the detector estimates a cluster's (ScanClusters).
Eigen::Matrix3Xf normals_of(const Points& points, float radius) {
    return estimate_normals(points, NormalParams{0, radius, Eigen::Vector3f::Zero()}).normals;
}

TEST_F(MilkCarton, PointToPlaneRecoversTheMotionOfEveryKindInFewerUpdates) {
    const Eigen::Matrix4f turned = rigid({0, 0, 1}, 9.0, {0.03f, -0.02f, 0.01f});
    const Eigen::Matrix4f tilted = rigid({0.2f, 0.3f, 1.0f}, 12.0, {0.03f, -0.02f, 0.01f});
    const PointIndex index(target, normals_of(target, 0.01f));
    ASSERT_TRUE(index.has_normals());
    for (const IcpMotion motion : {IcpMotion::rigid, IcpMotion::upright, IcpMotion::planar}) {
        SCOPED_TRACE(icp_motion_name(motion));
        const Eigen::Matrix4f moved = motion == IcpMotion::rigid ? tilted : turned;
        const Points source = transformed(target, moved);
        const Eigen::Matrix4f initial = centroid_start(source, target);
        const Eigen::Matrix4f expected = moved.inverse();
        const IcpParams plane{.max_correspondence_distance = 0.05f, .motion = motion, .metric = IcpMetric::point_to_plane};
        IcpParams point = plane;
        point.metric = IcpMetric::point_to_point;
        const IcpResult by_plane = align_icp(source, index, initial, plane);
        const IcpResult by_point = align_icp(source, index, initial, point);
        EXPECT_TRUE(by_plane.converged);
        EXPECT_LT(rotation_error_deg(by_plane.transform, expected), 0.05);
        EXPECT_LT((by_plane.transform.topLeftCorner<2, 4>().rightCols<1>() - expected.topLeftCorner<2, 4>().rightCols<1>()).norm(),
                  5e-4f);
        EXPECT_NEAR(by_plane.transform(2, 3), motion == IcpMotion::planar ? initial(2, 3) : expected(2, 3), 5e-4f);
        if (motion != IcpMotion::rigid) {
            EXPECT_LT(tilt_from_upright_deg(by_plane.transform.topLeftCorner<3, 3>()), 1e-4);
        }
        EXPECT_LT(by_plane.iterations, by_point.iterations);
    }
}

TEST_F(MilkCarton, PointToPlaneTurnsAboutThePairsNotTheOrigin) {
    // The same case 20 m from the origin (a cluster far from the sensor) must converge as near
    // it: a turn linearised about the origin would miss by the lever arm (a few centimetres a
    // degree at 20 m) and oscillate.
    const Eigen::Matrix4f moved = rigid({0, 0, 1}, 9.0, {0.03f, -0.02f, 0.01f});
    const Eigen::Vector3f far(20.0f, -12.0f, 0.5f);
    const Points near_target = target.colwise() - centroid(target);
    const Points far_target = near_target.colwise() + far;
    const Eigen::Matrix3Xf normals = normals_of(near_target, 0.01f);
    const IcpParams params{.max_correspondence_distance = 0.05f, .motion = IcpMotion::upright,
                           .metric = IcpMetric::point_to_plane};
    const Points near_source = transformed(near_target, moved);
    const Points far_source = near_source.colwise() + far;
    const IcpResult near_fit =
        align_icp(near_source, PointIndex(near_target, normals), centroid_start(near_source, near_target), params);
    const IcpResult far_fit =
        align_icp(far_source, PointIndex(far_target, normals), centroid_start(far_source, far_target), params);
    ASSERT_TRUE(near_fit.converged && far_fit.converged);
    EXPECT_NEAR(static_cast<double>(far_fit.iterations), static_cast<double>(near_fit.iterations), 1.0);
    const Eigen::Matrix4f expected = moved.inverse();
    for (const IcpResult* fit : {&near_fit, &far_fit}) {
        EXPECT_LT(rotation_error_deg(fit->transform, expected), 0.05);
        EXPECT_LT(fit->rms, 1e-3f);
    }
}

TEST(AlignIcp, PointToPlaneOnAFlatTargetSlidesNowhereAlongIt) {
    // A 1 m square of floor and the same square 2 cm higher and shifted sideways: the normals
    // fix only the height, and the sideways shift, which nothing determines, is left alone.
    Points floor(3, 21 * 21);
    for (int i = 0; i < 21; ++i)
        for (int j = 0; j < 21; ++j)
            floor.col(i * 21 + j) = Eigen::Vector3f(0.05f * static_cast<float>(i), 0.05f * static_cast<float>(j), 0);
    Eigen::Matrix3Xf up(3, floor.cols());
    up.colwise() = Eigen::Vector3f::UnitZ();
    const PointIndex index(floor, up);
    const Points source = (floor.colwise() + Eigen::Vector3f(0.01f, 0, 0.02f)).eval();
    const IcpResult result = align_icp(source, index, Eigen::Matrix4f::Identity(),
                                       {.max_correspondence_distance = 0.1f, .motion = IcpMotion::upright,
                                        .metric = IcpMetric::point_to_plane});
    EXPECT_TRUE(result.converged);
    EXPECT_NEAR(result.transform(2, 3), -0.02f, 1e-5f);
    EXPECT_NEAR(result.transform(0, 3), 0.0f, 1e-5f);
    EXPECT_NEAR(result.transform(1, 3), 0.0f, 1e-5f);
    EXPECT_LT(rotation_error_deg(result.transform, Eigen::Matrix4f::Identity()), 1e-3);
    // With the pairs' point-to-point distances beside the planes, the shift is undone too.
    const IcpResult held = align_icp(source, index, Eigen::Matrix4f::Identity(),
                                     {.max_correspondence_distance = 0.1f, .max_iterations = 200,
                                      .motion = IcpMotion::upright, .metric = IcpMetric::point_to_plane,
                                      .point_to_point_weight = 0.1});
    EXPECT_NEAR(held.transform(0, 3), -0.01f, 1e-4f);
    EXPECT_NEAR(held.transform(2, 3), -0.02f, 1e-5f);
}

TEST(AlignIcp, PointToPlaneTakesPointToPointPairsWhereATargetPointHasNoNormal) {
    // Normals all missing: every pair counts its three axes, which is the point-to-point
    // distance again, so the two metrics end at the same shift.
    const Points target = Points::Random(3, 200);
    const PointIndex index(target, Eigen::Matrix3Xf::Zero(3, target.cols()));
    EXPECT_EQ(index.nearest(target.col(5), 1e-3f).normal, Eigen::Vector3f::Zero());
    const Points source = (target.colwise() + Eigen::Vector3f(0.004f, -0.003f, 0.002f)).eval();
    const IcpParams plane{.max_correspondence_distance = 0.05f, .motion = IcpMotion::upright,
                          .metric = IcpMetric::point_to_plane};
    const IcpResult result = align_icp(source, index, Eigen::Matrix4f::Identity(), plane);
    EXPECT_LT((result.transform.topRightCorner<3, 1>() - Eigen::Vector3f(-0.004f, 0.003f, -0.002f)).norm(), 1e-5f);
}

TEST_F(MilkCarton, IdentityIsAFixedPoint) {
    const PointIndex index(target);
    const IcpResult result = align_icp(target, index);
    EXPECT_TRUE(result.converged);
    EXPECT_EQ(result.iterations, 2u);  // a coarse and a fine update of (almost) nothing
    EXPECT_TRUE(result.transform.isApprox(Eigen::Matrix4f::Identity(), 1e-5f));
    EXPECT_LT(result.rms, 1e-5f);
}

TEST_F(MilkCarton, TheCoarsePhaseEndsWhereFineOnlyIcpEnds) {
    const Eigen::Matrix4f moved = rigid({0.1f, 0.2f, 1.0f}, 8.0, {0.02f, -0.01f, 0.01f});
    const Points source = transformed(target, moved);
    const PointIndex index(target);
    const Eigen::Matrix4f initial = centroid_start(source, target);
    const IcpResult two_phase = align_icp(source, index, initial, {.max_correspondence_distance = 0.05f});
    const IcpResult fine_only = align_icp(source, index, initial, {.max_correspondence_distance = 0.05f,
                                                                   .coarse_source_points = 1000});
    ASSERT_TRUE(two_phase.converged && fine_only.converged);
    EXPECT_LT(rotation_error_deg(two_phase.transform, fine_only.transform), 0.02);
    EXPECT_LT((two_phase.transform.topRightCorner<3, 1>() - fine_only.transform.topRightCorner<3, 1>()).norm(), 2e-4f);
    EXPECT_EQ(two_phase.source_points_used, fine_only.source_points_used);
    EXPECT_NEAR(two_phase.rms, fine_only.rms, 1e-4f);
}

TEST_F(MilkCarton, NoCorrespondencesLeavesTheInitialTransform) {
    const PointIndex index(target);
    const Eigen::Matrix4f far = rigid({0, 0, 1}, 0.0, {5.0f, 0, 0});
    const IcpResult result = align_icp(target, index, far);
    EXPECT_FALSE(result.converged);
    EXPECT_EQ(result.iterations, 0u);
    EXPECT_EQ(result.correspondences, 0u);
    EXPECT_TRUE(std::isnan(result.rms));
    EXPECT_EQ(result.transform, far);
}

/// Two walls meeting at a corner, 1 m and 0.5 m long, 0.6 m high: a turn by 180 deg about the
/// vertical does not map it onto itself.
Points corner_walls() {
    std::vector<Eigen::Vector3f> points;
    for (int h = 0; h <= 12; ++h) {
        const float z = 0.05f * static_cast<float>(h);
        for (int i = 0; i <= 40; ++i) points.emplace_back(0.025f * static_cast<float>(i), 0, z);
        for (int i = 1; i <= 20; ++i) points.emplace_back(0, 0.025f * static_cast<float>(i), z);
    }
    Points cloud(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) cloud.col(static_cast<Eigen::Index>(i)) = points[i];
    return cloud;
}

TEST(AlignIcp, OfSeveralStartsTheOneThatFitsIsRefined) {
    // The source is the target turned by 180 deg about the vertical through its centroid; ICP
    // from the centroid alone stays on the wrong side, a second start turned by 180 deg finds it.
    const Points target = corner_walls();
    const Eigen::Vector3f c = centroid(target);
    const Eigen::Matrix4f turn = (Eigen::Translation3f(c) * Eigen::AngleAxisf(std::numbers::pi_v<float>, Eigen::Vector3f::UnitZ()) *
                                  Eigen::Translation3f(-c)).matrix();
    const Points source = transformed(target, turn);
    const PointIndex index(target);
    const IcpParams params{.max_correspondence_distance = 0.1f, .motion = IcpMotion::upright};
    const std::array<Eigen::Matrix4f, 2> starts{Eigen::Matrix4f::Identity(), turn};

    const IcpResult one = align_icp(source, index, starts[0], params);
    const IcpResult two = align_icp(source, index, starts, params);
    EXPECT_GT(rotation_error_deg(one.transform, turn.inverse()), 20.0);
    EXPECT_EQ(two.start, 1u);
    EXPECT_LT(rotation_error_deg(two.transform, turn.inverse()), 0.05);
    EXPECT_LT((two.transform.topRightCorner<3, 1>() - turn.inverse().topRightCorner<3, 1>()).norm(), 1e-3f);
    EXPECT_EQ(two.correspondences, two.source_points_used);
    // The order of the starts does not matter, only which fits.
    const std::array<Eigen::Matrix4f, 2> swapped{turn, Eigen::Matrix4f::Identity()};
    const IcpResult again = align_icp(source, index, swapped, params);
    EXPECT_EQ(again.start, 0u);
    EXPECT_EQ(again.transform, two.transform);
}

TEST_F(MilkCarton, OneStartIsTheSingleStartIcpAndTiesGoToTheEarlier) {
    const Eigen::Matrix4f moved = rigid({0, 0, 1}, 9.0, {0.03f, -0.02f, 0.01f});
    const Points source = transformed(target, moved);
    const PointIndex index(target);
    const Eigen::Matrix4f initial = centroid_start(source, target);
    const IcpParams params{.max_correspondence_distance = 0.05f};
    const IcpResult single = align_icp(source, index, initial, params);
    const std::array<Eigen::Matrix4f, 2> twice{initial, initial};
    for (const std::span<const Eigen::Matrix4f> starts : {std::span<const Eigen::Matrix4f>(twice).first(1),
                                                          std::span<const Eigen::Matrix4f>(twice)}) {
        const IcpResult result = align_icp(source, index, starts, params);
        EXPECT_EQ(result.start, 0u);
        EXPECT_EQ(result.transform, single.transform);
        EXPECT_EQ(result.correspondences, single.correspondences);
        EXPECT_EQ(result.iterations, single.iterations);
        EXPECT_EQ(result.converged, single.converged);
    }
    EXPECT_THROW(align_icp(source, index, std::span<const Eigen::Matrix4f>{}, params), std::invalid_argument);
}

TEST(PointIndex, NearestRespectsTheBoundAndSkipsNaN) {
    Points points(3, 3);
    points << 0, 1, std::numeric_limits<float>::quiet_NaN(), 0, 0, 0, 0, 0, 0;
    const PointIndex index(points);
    EXPECT_EQ(index.size(), 2u);
    const PointIndex::Nearest hit = index.nearest({0.9f, 0, 0}, 0.2f);
    EXPECT_EQ(hit.index, 1u);
    EXPECT_NEAR(hit.squared_distance, 0.01f, 1e-6f);
    EXPECT_EQ(hit.point, Eigen::Vector3f(1, 0, 0));
    EXPECT_EQ(index.nearest({0.5f, 0, 0}, 0.5f).index, PointIndex::no_point);  // strictly closer
    EXPECT_EQ(PointIndex(Points(3, 0)).nearest({0, 0, 0}, 1.0f).index, PointIndex::no_point);
}

TEST(AlignIcp, RejectsBadParameters) {
    const Points points = Points::Random(3, 10);
    const PointIndex index(points);
    EXPECT_THROW(align_icp(points, index, Eigen::Matrix4f::Identity(), {.max_correspondence_distance = 0}),
                 std::invalid_argument);
    EXPECT_THROW(align_icp(points, index, Eigen::Matrix4f::Identity(), {.translation_epsilon = -1}),
                 std::invalid_argument);
    EXPECT_THROW(align_icp(points, index, Eigen::Matrix4f::Identity(), {.max_source_points = 2}), std::invalid_argument);
    EXPECT_THROW(align_icp(points, index, Eigen::Matrix4f::Identity(), {.coarse_source_points = 2}), std::invalid_argument);
    Eigen::Matrix4f scaled = Eigen::Matrix4f::Identity() * 2.0f;
    scaled(3, 3) = 1;
    EXPECT_THROW(align_icp(points, index, scaled), std::invalid_argument);
    Eigen::Matrix4f nan = Eigen::Matrix4f::Identity();
    nan(0, 3) = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(align_icp(points, index, nan), std::invalid_argument);
    // Point to plane needs normals, and an index takes one per point.
    EXPECT_THROW(align_icp(points, index, Eigen::Matrix4f::Identity(), {.metric = IcpMetric::point_to_plane}),
                 std::invalid_argument);
    EXPECT_THROW(PointIndex(points, Eigen::Matrix3Xf::Zero(3, 9)), std::invalid_argument);
    const PointIndex with_normals(points, Eigen::Matrix3Xf::Zero(3, 10));
    EXPECT_THROW(align_icp(points, with_normals, Eigen::Matrix4f::Identity(),
                           {.metric = IcpMetric::point_to_plane, .point_to_point_weight = -1}),
                 std::invalid_argument);
}

TEST(TiltFromUpright, YawIsUprightAndRollIsTilt) {
    EXPECT_NEAR(tilt_from_upright_deg(rigid({0, 0, 1}, 73.0, Eigen::Vector3f::Zero()).topLeftCorner<3, 3>()), 0.0, 1e-3);
    EXPECT_NEAR(tilt_from_upright_deg(rigid({1, 0, 0}, 15.0, Eigen::Vector3f::Zero()).topLeftCorner<3, 3>()), 15.0, 1e-3);
    const Eigen::Matrix3f both = (rigid({0, 1, 0}, 20.0, Eigen::Vector3f::Zero()) * rigid({0, 0, 1}, 40.0, Eigen::Vector3f::Zero())).topLeftCorner<3, 3>();
    EXPECT_NEAR(tilt_from_upright_deg(both), 20.0, 1e-3);
    EXPECT_NEAR(tilt_from_upright_deg(-Eigen::Matrix3f::Identity()), 180.0, 1e-3);
}

}  // namespace
}  // namespace vpod
