#include "vpod/kernels/outlier_removal.hpp"

#include "all_nearest_distances.hpp"
#include "point_kd_tree.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

constexpr std::size_t kGrain = 1024;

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
    const detail::PointKdTree tree(points);
    // PCL's radius search squares the radius in double and compares float distances strictly.
    const double radius = params.radius;
    const float squared_radius = static_cast<float>(radius * radius);
    // "At least min_neighbors others strictly inside r" is "the (min_neighbors + 1)-th nearest,
    // counting the point itself, is strictly inside r": a k-NN query instead of a full radius
    // list, which on dense surfaces is far longer.
    const std::size_t k = params.min_neighbors + std::size_t{1};
    std::vector<std::uint8_t> kept(n, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
        detail::SearchScratch scratch;
        std::vector<detail::Neighbor> neighbors;
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            if (!is_valid(points, i)) continue;
            tree.nearest(points.col(static_cast<Eigen::Index>(i)), k, neighbors, scratch);
            kept[i] = neighbors.size() == k && neighbors.back().squared_distance < squared_radius ? 1 : 0;
        }
    });
    return flagged(kept);
}

}  // namespace vpod
