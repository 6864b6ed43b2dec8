#include "all_nearest_distances.hpp"

#include "cell_grid.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <emmintrin.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

namespace vpod::detail {
namespace {

// Below this many points per neighbourhood size the grid does not pay for itself.
constexpr std::size_t kMinPointsPerNeighbor = 8;
// The cell edge is this quantile of the k-th neighbour distance over a sample of points: most
// points then find their k nearest within their block, and dense regions do not gather many
// more candidates than needed. Measured on office1 and the synthetic office scan.
constexpr std::size_t kSampleSize = 256;
constexpr double kCellQuantile = 0.6;
constexpr std::size_t kCellGrain = 32;
constexpr float kInfinity = std::numeric_limits<float>::infinity();

float cell_edge(const Points& points, const PointKdTree& tree, std::size_t k) {
    const std::vector<std::uint32_t>& ids = tree.indexed();
    const std::size_t samples = std::min(kSampleSize, ids.size());
    std::vector<float> reach(samples);
    SearchScratch scratch;
    std::vector<float> squared;
    for (std::size_t s = 0; s < samples; ++s) {
        tree.nearest_squared_distances(points.col(ids[s * ids.size() / samples]), k, kInfinity, squared, scratch);
        reach[s] = std::sqrt(squared.back());
    }
    const auto quantile = reach.begin() + static_cast<std::ptrdiff_t>(kCellQuantile * static_cast<double>(samples - 1));
    std::nth_element(reach.begin(), quantile, reach.end());
    return *quantile;
}

/// The grid, or nothing when a cloud is too small, degenerate or too wide for it.
std::optional<CellGrid> make_cell_grid(const Points& points, const PointKdTree& tree, std::size_t k) {
    if (tree.size() < kMinPointsPerNeighbor * k) return std::nullopt;
    return build_cell_grid(points, tree.indexed(), cell_edge(points, tree, k));
}

/// The points of the cells within `radius` cells of `cell` (a (2 radius + 1)^3 block), in SoA
/// form padded with NaN (which no comparison keeps) to a multiple of the SIMD width.
struct Block {
    std::array<std::uint64_t, 3> cell{};
    std::uint64_t radius = 0;
    std::vector<float> x, y, z;

    void gather(const CellGrid& grid, const std::array<std::uint64_t, 3>& centre, std::uint64_t cells) {
        cell = centre;
        radius = cells;
        x.clear();
        y.clear();
        z.clear();
        grid.for_each_run(cell, radius, [&](std::size_t begin, std::size_t end) {
            const auto first = static_cast<std::ptrdiff_t>(begin), last = static_cast<std::ptrdiff_t>(end);
            x.insert(x.end(), grid.x.begin() + first, grid.x.begin() + last);
            y.insert(y.end(), grid.y.begin() + first, grid.y.begin() + last);
            z.insert(z.end(), grid.z.begin() + first, grid.z.begin() + last);
        });
        const std::size_t padded = (x.size() + 3) / 4 * 4;
        x.resize(padded, std::numeric_limits<float>::quiet_NaN());
        y.resize(padded, std::numeric_limits<float>::quiet_NaN());
        z.resize(padded, std::numeric_limits<float>::quiet_NaN());
    }

    /// How far `q` is from the nearest face of the block that has cells beyond it, shrunk by
    /// `slack` for the rounding of the cell assignment: every point outside is farther.
    float margin(const CellGrid& grid, const Eigen::Vector3f& q, float slack) const {
        float nearest_face = kInfinity;
        for (int a = 0; a < 3; ++a) {
            if (cell[a] > radius)
                nearest_face = std::min(nearest_face, q[a] - (grid.origin[a] + static_cast<float>(cell[a] - radius) * grid.edge));
            if (cell[a] + radius + 1 < grid.dims[a])
                nearest_face = std::min(nearest_face, grid.origin[a] + static_cast<float>(cell[a] + radius + 1) * grid.edge - q[a]);
        }
        return nearest_face - slack;
    }
};

/// The squared distances from q to the block's points that are at most `limit` away, appended
/// to `out`, computed as the tree does: ((dx² + dy²) + dz²) in float.
void squared_distances_within(const Block& block, const Eigen::Vector3f& q, float limit, std::vector<float>& out) {
    out.clear();
    if (!(limit > 0.0f)) return;
    out.resize(block.x.size());
    const __m128 qx = _mm_set1_ps(q[0]), qy = _mm_set1_ps(q[1]), qz = _mm_set1_ps(q[2]);
    const __m128 squared_limit = _mm_set1_ps(limit * limit);
    std::size_t kept = 0;
    for (std::size_t j = 0; j < block.x.size(); j += 4) {
        const __m128 dx = _mm_sub_ps(qx, _mm_loadu_ps(&block.x[j]));
        const __m128 dy = _mm_sub_ps(qy, _mm_loadu_ps(&block.y[j]));
        const __m128 dz = _mm_sub_ps(qz, _mm_loadu_ps(&block.z[j]));
        const __m128 squared = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
        // Most groups of four hold nothing within the limit: one test skips them.
        int mask = _mm_movemask_ps(_mm_cmple_ps(squared, squared_limit));
        if (mask == 0) continue;
        alignas(16) float lanes[4];
        _mm_store_ps(lanes, squared);
        for (; mask != 0; mask &= mask - 1) out[kept++] = lanes[std::countr_zero(static_cast<unsigned>(mask))];
    }
    out.resize(kept);
}

/// Per-thread buffers of the grid search.
struct CellScratch {
    Block near, wide;
    std::vector<float> selected;
    std::vector<float> fallback;
    SearchScratch tree;
};

/// The k smallest of `squared` at its front, the k-th last, when the block certifies them: at
/// least k candidates within min(margin, reach), the reach being a true bound of the k-th.
bool select_nearest(const CellGrid& grid, const Block& block, const Eigen::Vector3f& q, float reach, float slack,
                    std::size_t k, std::vector<float>& selected) {
    squared_distances_within(block, q, std::min(block.margin(grid, q, slack), reach), selected);
    if (selected.size() < k) return false;
    std::nth_element(selected.begin(), selected.begin() + static_cast<std::ptrdiff_t>(k - 1), selected.end());
    return true;
}

}  // namespace

void for_each_nearest_distances(const Points& points, const PointKdTree& tree, std::size_t k,
                                const std::function<void(std::uint32_t, std::span<const float>)>& visit) {
    const std::optional<CellGrid> grid = make_cell_grid(points, tree, k);
    if (!grid) {
        const Indices order = tree.spatial_order();
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
            CellScratch scratch;
            for (std::size_t position = r.begin(); position != r.end(); ++position) {
                tree.nearest_squared_distances(points.col(order[position]), k, kInfinity, scratch.fallback, scratch.tree);
                visit(order[position], scratch.fallback);
            }
        });
        return;
    }
    // Cell faces and assignments are rounded relative to the coordinates' magnitude.
    const float magnitude = grid->origin.abs().maxCoeff() +
                            static_cast<float>(*std::max_element(grid->dims.begin(), grid->dims.end())) * grid->edge;
    const float slack = 1e-5f * magnitude;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, grid->cell_keys.size(), kCellGrain), [&](const tbb::blocked_range<std::size_t>& r) {
        CellScratch scratch;
        for (std::size_t c = r.begin(); c != r.end(); ++c) {
            const std::array<std::uint64_t, 3> cell = grid->coordinates(grid->cell_keys[c]);
            scratch.near.gather(*grid, cell, 1);
            bool wide_gathered = false;
            // The previous query's k-th distance plus the step between the two bounds this
            // query's (triangle inequality), so candidates beyond it need not enter the
            // selection. Restarted in every cell, so that what a point sees does not depend on
            // how the cells are split between threads.
            Eigen::Vector3f previous = Eigen::Vector3f::Zero();
            float previous_reach = kInfinity;
            for (std::size_t s = grid->cell_starts[c]; s != grid->cell_starts[c + 1]; ++s) {
                const Eigen::Vector3f q(grid->x[s], grid->y[s], grid->z[s]);
                const float reach = (previous_reach + (q - previous).norm()) * 1.0001f;
                std::span<const float> nearest;
                bool found = select_nearest(*grid, scratch.near, q, reach, slack, k, scratch.selected);
                if (!found) {
                    // Sparse here: a block of twice the margin usually still certifies.
                    if (!wide_gathered) scratch.wide.gather(*grid, cell, 2);
                    wide_gathered = true;
                    found = select_nearest(*grid, scratch.wide, q, reach, slack, k, scratch.selected);
                }
                if (found) {
                    nearest = std::span<const float>(scratch.selected.data(), k);
                } else {
                    tree.nearest_squared_distances(q, k, reach * reach, scratch.fallback, scratch.tree);
                    nearest = scratch.fallback;
                }
                visit(grid->ids[s], nearest);
                previous = q;
                previous_reach = std::sqrt(nearest.back());
            }
        }
    });
}

}  // namespace vpod::detail
