#include "vpod/kernels/outlier_removal.hpp"

#include "all_nearest_distances.hpp"
#include "cell_grid.hpp"
#include "point_kd_tree.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>
#include <span>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

constexpr std::size_t kGrain = 1024;
constexpr std::size_t kCellGrain = 32;

/// Every column whose flag is set, in ascending order.
Indices flagged(const std::vector<std::uint8_t>& flags) {
    Indices kept;
    kept.reserve(static_cast<std::size_t>(std::count(flags.begin(), flags.end(), std::uint8_t{1})));
    for (std::size_t i = 0; i < flags.size(); ++i)
        if (flags[i] != 0) kept.push_back(static_cast<std::uint32_t>(i));
    return kept;
}

bool is_valid(const Points& points, std::size_t i) { return points.col(static_cast<Eigen::Index>(i)).allFinite(); }

/// Mean of the square roots of the squared distances to the k nearest but the point itself, as
/// PCL computes it: a double sum, which the point's own 0 leaves unchanged. PCL sums in
/// ascending order; sorting cost more than the whole search, and another order changes the
/// float mean only when the double sums straddle a float rounding boundary (about once in
/// 10^7 points, by one unit in the last place).
float mean_of_nearest(std::span<const float> squared) {
    double sum = 0.0;
    for (const float d : squared) sum += std::sqrt(static_cast<double>(d));
    return static_cast<float>(sum / static_cast<double>(squared.size() - 1));
}

}  // namespace

Indices statistical_outlier_removal(const Points& points, const StatisticalOutlierParams& params) {
    if (params.mean_k == 0) throw std::invalid_argument("statistical_outlier_removal: mean_k must be at least 1");
    if (!std::isfinite(params.std_multiplier))
        throw std::invalid_argument("statistical_outlier_removal: std_multiplier must be finite");
    const std::size_t n = static_cast<std::size_t>(points.cols());
    const detail::PointKdTree tree(points);
    std::vector<std::uint8_t> valid(n);
    for (std::size_t i = 0; i < n; ++i) valid[i] = is_valid(points, i) ? 1 : 0;
    if (tree.size() < 2) return flagged(valid);

    // PCL asks for mean_k + 1 neighbours because the first is the point itself; with a smaller
    // cloud every point averages over all the others.
    const std::size_t k = std::min<std::size_t>(params.mean_k + std::size_t{1}, tree.size());
    std::vector<float> mean_distance(n, 0.0f);
    detail::for_each_nearest_distances(points, tree, k, [&](std::uint32_t i, std::span<const float> squared) {
        mean_distance[i] = mean_of_nearest(squared);
    });

    // PCL's statistics, term by term: double sums in index order of float values and float squares.
    double sum = 0.0, squares = 0.0;
    for (const float d : mean_distance) {
        sum += d;
        squares += d * d;
    }
    const double count = static_cast<double>(tree.size());
    const double mean = sum / count;
    // Rounding can make the variance of near-equal distances slightly negative; PCL would then
    // compare against NaN and keep everything, vpod treats it as zero.
    const double variance = std::max(0.0, (squares - sum * sum / count) / (count - 1.0));
    const double threshold = mean + params.std_multiplier * std::sqrt(variance);
    for (std::size_t i = 0; i < n; ++i)
        if (valid[i] != 0 && mean_distance[i] > threshold) valid[i] = 0;
    return flagged(valid);
}

Indices radius_outlier_removal(const Points& points, const RadiusOutlierParams& params) {
    if (!(params.radius > 0.0f) || !std::isfinite(params.radius))
        throw std::invalid_argument("radius_outlier_removal: radius must be positive and finite, got " +
                                    std::to_string(params.radius));
    const std::size_t n = static_cast<std::size_t>(points.cols());
    std::vector<std::uint32_t> ids;
    float magnitude = 0;
    for (std::size_t i = 0; i < n; ++i)
        if (is_valid(points, i)) {
            ids.push_back(static_cast<std::uint32_t>(i));
            magnitude = std::max(magnitude, points.col(static_cast<Eigen::Index>(i)).cwiseAbs().maxCoeff());
        }
    // PCL's radius search squares the radius in double and compares float distances strictly.
    const double radius = params.radius;
    const float squared_radius = static_cast<float>(radius * radius);
    // "At least min_neighbors others strictly inside r" is "at least min_neighbors + 1 points
    // inside r, the point itself included": the count stops there, which on dense surfaces is
    // after a handful of the candidates.
    const std::size_t needed = params.min_neighbors + std::size_t{1};
    std::vector<std::uint8_t> kept(n, 0);
    // Cells a little wider than r, so that whatever the rounding of the cell assignment, every
    // point within r of a point lies in the 3 x 3 x 3 block of cells around its own.
    const std::optional<detail::CellGrid> grid =
        detail::build_cell_grid(points, ids, params.radius * 1.01f + 1e-5f * magnitude);
    if (!grid) {
        // Too wide a cloud for cells of r: one k-nearest query per point (the k-th inside r).
        const detail::PointKdTree tree(points);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ids.size(), kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
            detail::SearchScratch scratch;
            std::vector<detail::Neighbor> neighbors;
            for (std::size_t j = r.begin(); j != r.end(); ++j) {
                tree.nearest(points.col(ids[j]), needed, neighbors, scratch);
                kept[ids[j]] = neighbors.size() == needed && neighbors.back().squared_distance < squared_radius ? 1 : 0;
            }
        });
        return flagged(kept);
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, grid->cell_keys.size(), kCellGrain), [&](const tbb::blocked_range<std::size_t>& r) {
        std::vector<std::pair<std::size_t, std::size_t>> runs;
        for (std::size_t c = r.begin(); c != r.end(); ++c) {
            runs.clear();
            grid->for_each_run(grid->coordinates(grid->cell_keys[c]), 1,
                               [&](std::size_t begin, std::size_t end) { runs.emplace_back(begin, end); });
            for (std::size_t s = grid->cell_starts[c]; s != grid->cell_starts[c + 1]; ++s) {
                const float qx = grid->x[s], qy = grid->y[s], qz = grid->z[s];
                std::size_t inside = 0;
                for (const auto& [begin, end] : runs) {
                    for (std::size_t j = begin; j != end && inside < needed; ++j) {
                        // Summed as the k-d tree sums: ((dx² + dy²) + dz²) in float.
                        const float dx = qx - grid->x[j], dy = qy - grid->y[j], dz = qz - grid->z[j];
                        inside += dx * dx + dy * dy + dz * dz < squared_radius ? 1 : 0;
                    }
                    if (inside >= needed) break;
                }
                kept[grid->ids[s]] = inside >= needed ? 1 : 0;
            }
        }
    });
    return flagged(kept);
}

}  // namespace vpod
