#pragma once
// vpod's 3 x N points as the PCL cloud a PCL user would hold: unorganized, dense (the callers
// pass finite points only), one pcl::PointXYZ per column.

#include "vpod/kernels/types.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>

namespace vpod::bench {

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

inline PclCloud::Ptr to_pcl(const Points& points) {
    PclCloud::Ptr cloud(new PclCloud);
    cloud->resize(static_cast<std::size_t>(points.cols()));
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        (*cloud)[static_cast<std::size_t>(i)].getVector3fMap() = points.col(i);
    cloud->width = static_cast<std::uint32_t>(points.cols());
    cloud->height = 1;
    cloud->is_dense = true;
    return cloud;
}

}  // namespace vpod::bench
