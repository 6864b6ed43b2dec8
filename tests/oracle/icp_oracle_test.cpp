// vpod's point-to-plane ICP update against PCL 1.13's TransformationEstimationPointToPlaneLLS:
// one rigid update on PCL's milk carton, moved by a small turn and shift, from the same pairs
// (each source point's nearest target point, found by PCL's k-d tree) and the same target
// normals, must give PCL's transform (with the source's centroid at the origin, where vpod's
// turn about the centroid is PCL's about the origin).
#include "vpod/io/cloud_io.hpp"
#include "vpod/kernels/icp.hpp"
#include "vpod/kernels/normals.hpp"

#include <pcl/correspondence.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/transformation_estimation_point_to_plane_lls.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <vector>

namespace vpod {
namespace {

TEST(IcpOracle, APointToPlaneUpdateIsPclsLinearLeastSquaresFit) {
    const Points scan = read_cloud(VPOD_DATA_DIR "/pcl/milk.pcd").points;
    const SurfaceNormals estimated = estimate_normals(scan, NormalParams{0, 0.01f, Eigen::Vector3f::Zero()});
    // Only points with a normal, so that every pair is a point-to-plane pair on both sides.
    std::vector<Eigen::Index> kept;
    for (Eigen::Index i = 0; i < scan.cols(); ++i)
        if (estimated.valid[static_cast<std::size_t>(i)]) kept.push_back(i);
    ASSERT_GT(kept.size(), 10000u);
    Points target(3, static_cast<Eigen::Index>(kept.size()));
    Eigen::Matrix3Xf normals(3, target.cols());
    for (Eigen::Index j = 0; j < target.cols(); ++j) {
        target.col(j) = scan.col(kept[static_cast<std::size_t>(j)]);
        normals.col(j) = estimated.normals.col(kept[static_cast<std::size_t>(j)]);
    }
    Eigen::Affine3f moved(Eigen::AngleAxisf(0.04f, Eigen::Vector3f(0.6f, 0.5f, 1.0f).normalized()));
    moved.translation() = Eigen::Vector3f(0.004f, -0.003f, 0.002f);
    Points source = moved * target;
    // vpod turns about the pairs' source centroid, PCL about the origin: the same step where the
    // two coincide, so both clouds are shifted to put the source's centroid there.
    const Eigen::Vector3f centroid = source.rowwise().mean();
    source.colwise() -= centroid;
    target.colwise() -= centroid;

    pcl::PointCloud<pcl::PointNormal> pcl_source, pcl_target;
    for (Eigen::Index j = 0; j < target.cols(); ++j) {
        pcl::PointNormal s, t;
        s.getVector3fMap() = source.col(j);
        t.getVector3fMap() = target.col(j);
        t.getNormalVector3fMap() = normals.col(j);
        pcl_source.push_back(s);
        pcl_target.push_back(t);
    }
    constexpr float kReach = 0.1f;
    pcl::KdTreeFLANN<pcl::PointNormal> tree;
    tree.setInputCloud(pcl_target.makeShared());
    pcl::Correspondences pairs;
    std::vector<int> index(1);
    std::vector<float> squared(1);
    for (int j = 0; j < static_cast<int>(pcl_source.size()); ++j)
        if (tree.nearestKSearch(pcl_source[static_cast<std::size_t>(j)], 1, index, squared) == 1 &&
            squared[0] < kReach * kReach)
            pairs.emplace_back(j, index[0], squared[0]);
    ASSERT_EQ(pairs.size(), pcl_source.size());
    Eigen::Matrix4f expected;
    pcl::registration::TransformationEstimationPointToPlaneLLS<pcl::PointNormal, pcl::PointNormal> lls;
    lls.estimateRigidTransformation(pcl_source, pcl_target, pairs, expected);

    // Every point, one phase, one update.
    const IcpParams one_update{.max_correspondence_distance = kReach,
                               .max_iterations = 1,
                               .max_source_points = static_cast<std::uint32_t>(source.cols()),
                               .coarse_source_points = static_cast<std::uint32_t>(source.cols()),
                               .motion = IcpMotion::rigid,
                               .metric = IcpMetric::point_to_plane};
    const IcpResult result = align_icp(source, PointIndex(target, normals), Eigen::Matrix4f::Identity(), one_update);
    ASSERT_EQ(result.iterations, 1u);
    EXPECT_TRUE(result.transform.isApprox(expected, 1e-4f)) << "vpod\n" << result.transform << "\nPCL\n" << expected;
    // And it is a real update, not a fixed point both sides share.
    EXPECT_GT((result.transform - Eigen::Matrix4f::Identity()).norm(), 1e-3f) << result.transform;
}

}  // namespace
}  // namespace vpod
