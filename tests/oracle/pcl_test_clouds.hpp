#pragma once
// PCL's real test clouds (data/pcl) as the oracle tests read them.

#include "vpod/io/cloud_io.hpp"

#include <filesystem>
#include <string>

namespace vpod::test {

/// The finite columns of `points`, in order (PCL's kernels abort or misbehave on NaN).
inline Points finite_columns(const Points& points) {
    Indices finite;
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (points.col(i).allFinite()) finite.push_back(static_cast<std::uint32_t>(i));
    return select_points(points, finite);
}

/// data/pcl/<stem>.pcd as vpod reads it.
inline PointCloud pcl_test_cloud(const std::string& stem) {
    return read_cloud(std::filesystem::path(VPOD_DATA_DIR) / "pcl" / (stem + ".pcd"));
}

/// Its finite points.
inline Points finite_pcl_test_cloud(const std::string& stem) { return finite_columns(pcl_test_cloud(stem).points); }

}  // namespace vpod::test
