#include "vpod/kernels/scoring.hpp"

#include "point_kd_tree.hpp"
#include "radix_sort.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod {
namespace {

// Model points per task: a query costs ~50-100 ns, so 512 keeps task overhead below 1 %.
constexpr std::size_t kGrain = 512;
constexpr std::int64_t kMaxCellsPerAxis = std::int64_t{1} << 21;
constexpr std::uint64_t kEmpty = ~std::uint64_t{0};

/// One occupied cell: its key and its points' range in the sorted copy.
struct Slot {
    std::uint64_t key = kEmpty;
    std::uint32_t begin = 0, end = 0;
};

}  // namespace

struct RadiusGrid::Impl {
    float radius = 0, squared_radius = 0;
    double cell = 0;
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    std::int64_t dims[3] = {0, 0, 0};
    std::vector<float> xyz;        // finite points in cell order
    std::vector<Slot> table;       // open addressing, linear probing, power-of-two size
    int shift = 64;

    std::int64_t cell_of(float value, int axis) const {
        return static_cast<std::int64_t>(std::floor((static_cast<double>(value) - origin[axis]) / cell));
    }
    std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) const {
        return (static_cast<std::uint64_t>(x) * static_cast<std::uint64_t>(dims[1]) + static_cast<std::uint64_t>(y)) *
                   static_cast<std::uint64_t>(dims[2]) +
               static_cast<std::uint64_t>(z);
    }
    std::size_t home(std::uint64_t k) const {
        return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> shift) & (table.size() - 1);
    }
    const Slot* find(std::uint64_t k) const {
        for (std::size_t s = home(k);; s = (s + 1) & (table.size() - 1)) {
            if (table[s].key == k) return &table[s];
            if (table[s].key == kEmpty) return nullptr;
        }
    }
    bool near(std::uint32_t position, const Eigen::Vector3f& q) const {
        const float dx = xyz[3 * position] - q.x(), dy = xyz[3 * position + 1] - q.y(), dz = xyz[3 * position + 2] - q.z();
        return (dx * dx + dy * dy) + dz * dz <= squared_radius;
    }

    /// visit(position) for every indexed point within radius of q, until visit returns true.
    /// The ball spans two cells per axis; the range is widened by 0.1 % of r so that points the
    /// float distance accepts just beyond r are never in an unvisited cell. q's own cell first.
    template <class Visit>
    bool for_each_within(const Eigen::Vector3f& q, const Visit& visit) const {
        if (xyz.empty() || !q.allFinite()) return false;
        const float margin = radius * 1.001f;
        std::int64_t lo[3], hi[3], own[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::max<std::int64_t>(0, cell_of(q[a] - margin, a));
            hi[a] = std::min<std::int64_t>(dims[a] - 1, cell_of(q[a] + margin, a));
            if (lo[a] > hi[a]) return false;
            own[a] = cell_of(q[a], a);
        }
        const auto scan = [&](std::uint64_t k) {
            const Slot* slot = find(k);
            if (slot == nullptr) return false;
            for (std::uint32_t p = slot->begin; p < slot->end; ++p)
                if (near(p, q) && visit(p)) return true;
            return false;
        };
        const bool own_inside = own[0] >= lo[0] && own[0] <= hi[0] && own[1] >= lo[1] && own[1] <= hi[1] &&
                                own[2] >= lo[2] && own[2] <= hi[2];
        const std::uint64_t own_key = own_inside ? key(own[0], own[1], own[2]) : kEmpty;
        if (own_inside && scan(own_key)) return true;
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
            for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
                for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
                    const std::uint64_t k = key(x, y, z);
                    if (k != own_key && scan(k)) return true;
                }
        return false;
    }
};


RadiusGrid::RadiusGrid(const Points& points, float radius, const Indices* subset) : impl_(std::make_unique<Impl>()) {
    if (!(radius > 0.0f) || !std::isfinite(radius))
        throw std::invalid_argument("RadiusGrid: radius must be positive and finite, got " + std::to_string(radius));
    Impl& g = *impl_;
    g.radius = radius;
    g.squared_radius = radius * radius;
    g.cell = 2.0 * static_cast<double>(radius);

    Indices finite;
    const auto consider = [&](std::uint32_t i) {
        if (points.col(i).allFinite()) finite.push_back(i);
    };
    if (subset != nullptr) {
        for (const std::uint32_t i : *subset) {
            if (i >= points.cols())
                throw std::invalid_argument("RadiusGrid: index " + std::to_string(i) + " out of range");
            consider(i);
        }
    } else {
        for (Eigen::Index i = 0; i < points.cols(); ++i) consider(static_cast<std::uint32_t>(i));
    }
    if (finite.empty()) return;

    Eigen::Vector3f lo = points.col(finite[0]), hi = lo;
    for (const std::uint32_t i : finite) {
        lo = lo.cwiseMin(points.col(i));
        hi = hi.cwiseMax(points.col(i));
    }
    g.origin = lo.cast<double>();
    for (int a = 0; a < 3; ++a) {
        g.dims[a] = g.cell_of(hi[a], a) + 1;
        if (g.dims[a] > kMaxCellsPerAxis)
            throw std::invalid_argument("RadiusGrid: the cloud spans more than 2^21 cells of " + std::to_string(g.cell) +
                                        " m along an axis");
    }
    const std::uint64_t cells = static_cast<std::uint64_t>(g.dims[0] * g.dims[1] * g.dims[2]);

    auto items = std::make_unique<detail::WideKeyIndex[]>(finite.size());
    for (std::size_t j = 0; j < finite.size(); ++j) {
        const auto c = points.col(finite[j]);
        items[j] = detail::WideKeyIndex::make(g.key(g.cell_of(c.x(), 0), g.cell_of(c.y(), 1), g.cell_of(c.z(), 2)), finite[j]);
    }
    detail::radix_sort(items, finite.size(), std::max(1, static_cast<int>(std::bit_width(cells - 1))));

    g.xyz.resize(3 * finite.size());
    std::size_t occupied = 0;
    for (std::size_t j = 0; j < finite.size(); ++j) {
        const auto c = points.col(items[j].index());
        std::copy(c.data(), c.data() + 3, g.xyz.begin() + static_cast<std::ptrdiff_t>(3 * j));
        occupied += j == 0 || items[j].key() != items[j - 1].key();
    }
    const std::size_t capacity = std::bit_ceil(2 * occupied);
    g.table.assign(capacity, Slot{});
    g.shift = 64 - std::countr_zero(capacity);
    if (capacity == 1) g.shift = 63;  // (x >> 64) is undefined; home() masks to slot 0 anyway
    for (std::size_t j = 0; j < finite.size();) {
        std::size_t end = j;
        while (end < finite.size() && items[end].key() == items[j].key()) ++end;
        std::size_t s = g.home(items[j].key());
        while (g.table[s].key != kEmpty) s = (s + 1) & (capacity - 1);
        g.table[s] = {items[j].key(), static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(end)};
        j = end;
    }
}

RadiusGrid::~RadiusGrid() = default;
RadiusGrid::RadiusGrid(RadiusGrid&&) noexcept = default;
RadiusGrid& RadiusGrid::operator=(RadiusGrid&&) noexcept = default;

float RadiusGrid::radius() const noexcept { return impl_->radius; }
std::size_t RadiusGrid::size() const noexcept { return impl_->xyz.size() / 3; }

bool RadiusGrid::any_within(const Eigen::Vector3f& query) const {
    return impl_->for_each_within(query, [](std::uint32_t) { return true; });
}

namespace {

void check_visible(const Points& model, std::span<const std::uint8_t> visible, const char* who) {
    if (!visible.empty() && visible.size() != static_cast<std::size_t>(model.cols()))
        throw std::invalid_argument(std::string(who) + ": visible has " + std::to_string(visible.size()) +
                                    " entries for " + std::to_string(model.cols()) + " model points");
}

MatchCount add_counts(MatchCount a, const MatchCount& b) { return {a.matched + b.matched, a.total + b.total}; }

bool counts(const Points& model, std::span<const std::uint8_t> visible, Eigen::Index i) {
    return (visible.empty() || visible[static_cast<std::size_t>(i)] != 0) && model.col(i).allFinite();
}

}  // namespace

MatchCount score_one_way(const RadiusGrid& world, const Points& model, std::span<const std::uint8_t> visible) {
    check_visible(model, visible, "score_one_way");
    using Range = tbb::blocked_range<Eigen::Index>;
    // Integer sums: the same totals whatever the split.
    return tbb::parallel_reduce(
        Range(0, model.cols(), kGrain), MatchCount{},
        [&](const Range& r, MatchCount count) {
            for (Eigen::Index i = r.begin(); i != r.end(); ++i) {
                if (!counts(model, visible, i)) continue;
                ++count.total;
                count.matched += world.any_within(model.col(i));
            }
            return count;
        },
        add_counts);
}

MatchCount score_two_way(const Points& cluster, float radius, const Points& model,
                         std::span<const std::uint8_t> visible) {
    check_visible(model, visible, "score_two_way");
    if (!(radius > 0.0f) || !std::isfinite(radius))
        throw std::invalid_argument("score_two_way: radius must be positive and finite, got " + std::to_string(radius));
    // Only model points within r of the cluster's bounding box can match (widened by 0.1 % of r
    // as the grid's cells are): the grid need not hold the rest of the full model.
    Eigen::Vector3f low = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity()), high = -low;
    for (Eigen::Index j = 0; j < cluster.cols(); ++j)
        if (cluster.col(j).allFinite()) {
            low = low.cwiseMin(cluster.col(j));
            high = high.cwiseMax(cluster.col(j));
        }
    const float margin = radius * 1.001f;
    low.array() -= margin;
    high.array() += margin;
    Indices counted;
    counted.reserve(static_cast<std::size_t>(model.cols()));
    for (Eigen::Index i = 0; i < model.cols(); ++i)
        if (counts(model, visible, i) && (model.col(i).array() >= low.array()).all() &&
            (model.col(i).array() <= high.array()).all())
            counted.push_back(static_cast<std::uint32_t>(i));
    // Each cluster point asks a grid of the visible model points for any one within r, and stops
    // at the first: marking every cluster point around every model point instead visits each
    // cluster point once per model point near it, 50 times over at r = 4 cm on a 1 cm grid.
    // The distance is the same float either way round, so the count is too: it is the one-way
    // count with the roles swapped.
    return score_one_way(RadiusGrid(model, radius, &counted), cluster);
}

float median_spacing(const Points& points, const Indices* subset) {
    if (subset)
        for (const std::uint32_t i : *subset)
            if (i >= points.cols())
                throw std::invalid_argument("median_spacing: index " + std::to_string(i) + " out of range");
    const detail::PointKdTree tree(points, subset);
    const std::vector<std::uint32_t>& indexed = tree.indexed();
    if (indexed.size() < 2) return 0;
    const std::size_t stride = (indexed.size() + kSpacingSamples - 1) / kSpacingSamples;
    std::vector<float> nearest((indexed.size() + stride - 1) / stride);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nearest.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
        detail::SearchScratch scratch;
        std::vector<float> squared;
        for (std::size_t s = r.begin(); s != r.end(); ++s) {
            // The point itself is its own nearest, at 0: the second is its nearest other point.
            tree.nearest_squared_distances(points.col(indexed[s * stride]), 2, std::numeric_limits<float>::infinity(),
                                           squared, scratch);
            nearest[s] = squared.back();
        }
    });
    const auto middle = nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2);
    std::nth_element(nearest.begin(), middle, nearest.end());
    return std::sqrt(*middle);
}

}  // namespace vpod
