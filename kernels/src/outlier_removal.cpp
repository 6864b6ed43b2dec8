#include "vpod/kernels/outlier_removal.hpp"

#include "all_nearest_distances.hpp"
#include "cell_grid.hpp"
#include "duplicates.hpp"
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
    if (params.mean_k == 0 || params.mean_k > kMaxMeanK)
        throw std::invalid_argument("statistical_outlier_removal: mean_k must be in [1, " + std::to_string(kMaxMeanK) +
                                    "], got " + std::to_string(params.mean_k));
    if (!std::isfinite(params.std_multiplier))
        throw std::invalid_argument("statistical_outlier_removal: std_multiplier must be finite");
    const std::size_t n = static_cast<std::size_t>(points.cols());
    std::vector<std::uint8_t> valid(n);
    for (std::size_t i = 0; i < n; ++i) valid[i] = is_valid(points, i) ? 1 : 0;
    const Indices ids = flagged(valid);
    if (ids.size() < 2) return ids;

    // PCL asks for mean_k + 1 neighbours because the first is the point itself; with a smaller
    // cloud every point averages over all the others.
    const std::size_t k = std::min<std::size_t>(params.mean_k + std::size_t{1}, ids.size());
    // k copies of a coordinate are all its k nearest can hold: the others search nothing.
    const detail::DuplicateCopies copies = detail::cap_duplicates(points, ids, k);
    Indices searched;
    if (!copies.left_out.empty())
        for (const std::uint32_t position : copies.kept) searched.push_back(ids[position]);
    const detail::PointKdTree tree(points, copies.left_out.empty() ? nullptr : &searched);
    std::vector<float> mean_distance(n, 0.0f);
    detail::for_each_nearest_distances(points, tree, k, [&](std::uint32_t i, std::span<const float> squared) {
        mean_distance[i] = mean_of_nearest(squared);
    });
    for (const auto& [position, leader] : copies.left_out) mean_distance[ids[position]] = mean_distance[ids[leader]];

    // PCL's statistics, term by term: double sums in index order of float values and float squares.
    double sum = 0.0, squares = 0.0;
    for (const float d : mean_distance) {
        sum += d;
        squares += d * d;
    }
    const double count = static_cast<double>(ids.size());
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
    if (needed > ids.size()) return {};
    // Each coordinate is searched once and counts with all its copies: the same count, and a
    // pile of copies costs one test instead of one per copy. Copies share a cell, and a query
    // stops after `needed` hits, so only a crowded cell (or the k-d tree fallback) needs them
    // looked for.
    const float edge = params.radius * 1.01f + 1e-5f * magnitude;
    std::optional<detail::CellGrid> grid = detail::build_cell_grid(points, ids, edge);
    bool crowded = !grid;
    for (std::size_t c = 0; grid && !crowded && c + 1 < grid->cell_starts.size(); ++c)
        crowded = grid->cell_starts[c + 1] - grid->cell_starts[c] > detail::kCrowdedCell;
    const detail::DuplicateCopies copies = crowded ? detail::cap_duplicates(points, ids, 1) : detail::DuplicateCopies{};
    const bool collapsed = !copies.left_out.empty();
    std::vector<std::uint32_t> distinct, copies_of_column;
    if (collapsed) {
        copies_of_column.assign(n, 1);
        for (std::size_t j = 0; j < copies.kept.size(); ++j) {
            distinct.push_back(ids[copies.kept[j]]);
            copies_of_column[distinct.back()] = copies.copies[j];
        }
    }
    const std::vector<std::uint32_t>& searched = collapsed ? distinct : ids;
    // Cells a little wider than r, so that whatever the rounding of the cell assignment, every
    // point within r of a point lies in the 3 x 3 x 3 block of cells around its own.
    if (collapsed) grid = detail::build_cell_grid(points, searched, edge);
    const auto count = [&](const auto& copies_of) {
        if (!grid) {
            // Too wide a cloud for cells of r: one k-nearest query per point, summing the copies
            // of those inside r (`needed` of them hold at least `needed` copies).
            const detail::PointKdTree tree(points, &searched);
            const std::size_t k = std::min(needed, searched.size());
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, searched.size(), kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
                detail::SearchScratch scratch;
                std::vector<detail::Neighbor> neighbors;
                for (std::size_t j = r.begin(); j != r.end(); ++j) {
                    tree.nearest(points.col(searched[j]), k, neighbors, scratch);
                    std::size_t inside = 0;
                    for (const detail::Neighbor& neighbor : neighbors)
                        if (neighbor.squared_distance < squared_radius) inside += copies_of(neighbor.index);
                    kept[searched[j]] = inside >= needed ? 1 : 0;
                }
            });
            return;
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
                            if (dx * dx + dy * dy + dz * dz < squared_radius) inside += copies_of(grid->ids[j]);
                        }
                        if (inside >= needed) break;
                    }
                    kept[grid->ids[s]] = inside >= needed ? 1 : 0;
                }
            }
        });
    };
    if (collapsed)
        count([&](std::uint32_t column) { return std::size_t{copies_of_column[column]}; });
    else
        count([](std::uint32_t) { return std::size_t{1}; });
    for (const auto& [position, leader] : copies.left_out) kept[ids[position]] = kept[ids[leader]];
    return flagged(kept);
}

}  // namespace vpod
