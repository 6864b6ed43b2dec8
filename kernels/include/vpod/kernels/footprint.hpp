#pragma once
// A cluster's footprint: the convex hull of its points projected onto the floor (z dropped),
// the paper's test (VI) for clusters that are one object cut apart by an occlusion (a round
// table's top and foot), one above the other.

#include "vpod/kernels/types.hpp"

#include <Eigen/Core>

#include <vector>

namespace vpod {

/// Counter-clockwise convex hull of the x, y of `points[indices]` (all columns when `indices` is
/// null), non-finite columns skipped, collinear points dropped: empty for no finite point, one
/// or two vertices when the points are one point or a line. Deterministic (Andrew's monotone
/// chain on the exact float coordinates).
std::vector<Eigen::Vector2f> convex_footprint(const Points& points, const Indices* indices = nullptr);

/// Whether `p` lies inside or on `hull` (convex_footprint's, counter-clockwise), within `margin`
/// metres (>= 0) of its edges; a hull of one or two vertices holds the points within `margin`
/// of its point or segment.
bool footprint_contains(const std::vector<Eigen::Vector2f>& hull, const Eigen::Vector2f& p, float margin = 0);

/// The share of the finite columns of `points[indices]` that footprint_contains(hull, ., margin)
/// (0 for none): how much of one cluster stands within another's footprint.
double share_within_footprint(const Points& points, const Indices& indices, const std::vector<Eigen::Vector2f>& hull,
                              float margin = 0);

}  // namespace vpod
