#pragma once
// ICP of a 10,000-point partial model onto its cluster (paper IV-C): PCL's milk carton scan
// (13,704 points) as the target, its first 10,000 points moved by 8 degrees and 2 cm as the
// source, started from the centroid alignment. Shared by the ICP benchmark and its PCL peer.

#include "vpod/io/cloud_io.hpp"
#include "vpod/kernels/types.hpp"

#include <Eigen/Geometry>

namespace vpod::bench {

struct IcpCase {
    Points target, source;
    Eigen::Matrix4f initial = Eigen::Matrix4f::Identity();
};

inline const IcpCase& milk_icp_case() {
    static const IcpCase c = [] {
        IcpCase made;
        made.target = read_cloud(VPOD_DATA_DIR "/pcl/milk.pcd").points;
        Eigen::Matrix4f moved = Eigen::Matrix4f::Identity();
        moved.topLeftCorner<3, 3>() =
            Eigen::AngleAxisf(0.14f, Eigen::Vector3f(0.1f, 0.2f, 1.0f).normalized()).toRotationMatrix();
        moved.topRightCorner<3, 1>() = Eigen::Vector3f(0.02f, -0.01f, 0.01f);
        const Points first = made.target.leftCols(10000);
        made.source = (moved.topLeftCorner<3, 3>() * first).colwise() + moved.topRightCorner<3, 1>();
        made.initial.topRightCorner<3, 1>() = made.target.rowwise().mean() - made.source.rowwise().mean();
        return made;
    }();
    return c;
}

}  // namespace vpod::bench
