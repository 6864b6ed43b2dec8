#pragma once
// The plain data every kernel takes and returns.

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace vpod {

/// Points as 3 x N floats, column-major (PointCloud::points). Columns with a NaN are invalid
/// points; every kernel skips them unless it says otherwise.
using Points = Eigen::Matrix3Xf;

/// Indices into a Points matrix, ascending unless a kernel says otherwise.
using Indices = std::vector<std::uint32_t>;

/// The columns of `points` listed in `indices`, in that order.
Points select_points(const Points& points, const Indices& indices);

}  // namespace vpod
