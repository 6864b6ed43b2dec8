#pragma once
// The k nearest distances of every point of a cloud at once, as statistical outlier removal
// needs them. Querying the k-d tree once per point walks the tree from its root each time; a
// uniform cell grid instead gives all points of one cell the same candidates (the 3 x 3 x 3
// block of cells around it, nine contiguous runs of a cell-sorted copy), and a point's k
// nearest are exact whenever the k-th lies closer than the block's nearest face. Points where
// that fails (sparse regions) fall back to the tree, so every result equals the tree's.

#include "point_kd_tree.hpp"

#include <cstdint>
#include <functional>
#include <span>

namespace vpod::detail {

/// visit(index, squared) for every point `tree` indexes, with `squared` the squared distances
/// to its k nearest indexed points, itself (0) included (k <= tree.size()): the values of
/// tree.nearest_squared_distances bit for bit, the k-th last, the others in an order that
/// depends on the point alone (not on the thread count). Called in parallel, in no fixed order.
void for_each_nearest_distances(const Points& points, const PointKdTree& tree, std::size_t k,
                                const std::function<void(std::uint32_t, std::span<const float>)>& visit);

}  // namespace vpod::detail
