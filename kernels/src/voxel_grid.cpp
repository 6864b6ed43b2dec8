#include "vpod/kernels/voxel_grid.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <memory>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace vpod {
namespace {

// The work is cut into a fixed number of blocks, independent of the thread count, so that every
// per-block count and prefix (and hence every output position) is the same on any machine.
constexpr std::size_t kBlockSize = 16384;
constexpr std::size_t kPrefetchDistance = 24;

std::size_t block_count(std::size_t n) { return (n + kBlockSize - 1) / kBlockSize; }

template <class Body>
void for_each_block(std::size_t n, const Body& body) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, block_count(n)), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t b = r.begin(); b != r.end(); ++b) body(b, b * kBlockSize, std::min(n, (b + 1) * kBlockSize));
    });
}

/// Exclusive prefix sum in place; returns the total.
std::size_t exclusive_scan(std::vector<std::size_t>& counts) {
    std::size_t total = 0;
    for (std::size_t& count : counts) total += std::exchange(count, total);
    return total;
}

/// A voxel key and a point index. When the key fits in 32 bits both share one word (key high),
/// which halves the bytes the sort moves; otherwise they are a pair.
struct PackedItem {
    std::uint64_t word;
    std::uint64_t key() const { return word >> 32; }
    std::uint32_t index() const { return static_cast<std::uint32_t>(word); }
    static PackedItem make(std::uint64_t key, std::uint32_t index) { return {key << 32 | index}; }
};

struct WideItem {
    std::uint64_t word;
    std::uint32_t point;
    std::uint64_t key() const { return word; }
    std::uint32_t index() const { return point; }
    static WideItem make(std::uint64_t key, std::uint32_t index) { return {key, index}; }
};

// Stable LSD radix sort on the key's low `key_bits` bits. Being stable, points of one voxel stay
// in ascending index order, which fixes the order of the centroid sums. Digits are as narrow as
// the pass count allows, to keep the scatter's write streams few.
template <class Item>
void radix_sort(std::unique_ptr<Item[]>& items, std::size_t n, int key_bits) {
    constexpr int kMaxDigitBits = 11;
    const int passes = (key_bits + kMaxDigitBits - 1) / kMaxDigitBits;
    if (passes == 0) return;
    const int digit_bits = (key_bits + passes - 1) / passes;
    const std::size_t buckets = std::size_t{1} << digit_bits, blocks = block_count(n);
    std::unique_ptr<Item[]> buffer(new Item[n]);
    std::vector<std::size_t> offsets(blocks * buckets);
    for (int pass = 0; pass < passes; ++pass) {
        const int shift = pass * digit_bits;
        const auto digit = [&](const Item& item) { return static_cast<std::size_t>(item.key() >> shift) & (buckets - 1); };
        for_each_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
            std::size_t* histogram = &offsets[b * buckets];
            std::fill(histogram, histogram + buckets, std::size_t{0});
            for (std::size_t i = begin; i < end; ++i) ++histogram[digit(items[i])];
        });
        std::size_t total = 0;
        for (std::size_t d = 0; d < buckets; ++d)
            for (std::size_t b = 0; b < blocks; ++b) total += std::exchange(offsets[b * buckets + d], total);
        for_each_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
            std::size_t* next = &offsets[b * buckets];
            for (std::size_t i = begin; i < end; ++i) buffer[next[digit(items[i])]++] = items[i];
        });
        items.swap(buffer);
    }
}

bool is_finite(const Points& points, std::size_t i) {
    return points.col(static_cast<Eigen::Index>(i)).allFinite();
}

struct Bounds {
    Eigen::Array3f min = Eigen::Array3f::Constant(std::numeric_limits<float>::infinity());
    Eigen::Array3f max = Eigen::Array3f::Constant(-std::numeric_limits<float>::infinity());
    std::size_t finite = 0;
};

/// The bounds of the finite points, and how many finite points each block holds.
Bounds finite_bounds(const Points& points, std::vector<std::size_t>& finite_per_block) {
    const std::size_t n = static_cast<std::size_t>(points.cols());
    std::vector<Bounds> blocks(block_count(n));
    for_each_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
        Bounds bounds;
        for (std::size_t i = begin; i < end; ++i) {
            if (!is_finite(points, i)) continue;
            const Eigen::Array3f p = points.col(static_cast<Eigen::Index>(i)).array();
            bounds.min = bounds.min.min(p);
            bounds.max = bounds.max.max(p);
            ++bounds.finite;
        }
        blocks[b] = bounds;
    });
    Bounds all;
    finite_per_block.resize(blocks.size());
    for (std::size_t b = 0; b < blocks.size(); ++b) {
        all.min = all.min.min(blocks[b].min);
        all.max = all.max.max(blocks[b].max);
        all.finite += finite_per_block[b] = blocks[b].finite;
    }
    return all;
}

/// floor(value) as an integer, refusing what int64 cannot hold.
std::int64_t checked_floor(float value) {
    const float floored = std::floor(value);
    constexpr float kLimit = 0x1p62f;
    if (!(floored > -kLimit && floored < kLimit))
        throw std::invalid_argument("voxel_grid: a coordinate divided by the leaf size is out of the int64 range");
    return static_cast<std::int64_t>(floored);
}

/// floor() for a value make_grid has range-checked. std::floor is a libm call on baseline
/// x86-64 (no SSE4.1 rounding), and three of them per point were most of the key pass.
inline std::int64_t floor_to_integer(float value) {
    const auto truncated = static_cast<std::int64_t>(value);
    return truncated - (static_cast<float>(truncated) > value ? 1 : 0);
}

/// The grid over the finite points: origin cell, cells per axis, and the linear key of a point.
struct Grid {
    float inverse_leaf;
    std::array<std::int64_t, 3> origin;
    std::array<std::uint64_t, 3> stride;
    std::uint64_t cells;

    std::uint64_t key(const Eigen::Vector3f& p) const {
        std::uint64_t key = 0;
        for (int a = 0; a < 3; ++a)
            // In range: make_grid checked the floors of the bounds, and floor is monotonic.
            key += static_cast<std::uint64_t>(floor_to_integer(p[a] * inverse_leaf) - origin[a]) *
                   stride[a];
        return key;
    }
};

Grid make_grid(const Bounds& bounds, float leaf_size) {
    Grid grid{};
    grid.inverse_leaf = 1.0f / leaf_size;
    if (!std::isfinite(grid.inverse_leaf))
        throw std::invalid_argument("voxel_grid: leaf_size " + std::to_string(leaf_size) + " is too small");
    std::uint64_t cells = 1;
    for (int a = 0; a < 3; ++a) {
        grid.origin[a] = checked_floor(bounds.min[a] * grid.inverse_leaf);
        const std::int64_t last = checked_floor(bounds.max[a] * grid.inverse_leaf);
        grid.stride[a] = cells;
        if (__builtin_mul_overflow(cells, static_cast<std::uint64_t>(last - grid.origin[a] + 1), &cells))
            throw std::invalid_argument("voxel_grid: the cloud spans more than 2^64 voxels of leaf size " +
                                        std::to_string(leaf_size) + "; use a larger leaf");
    }
    grid.cells = cells;
    return grid;
}

template <class Item>
std::unique_ptr<Item[]> keyed_finite_points(const Points& points, const Grid& grid, std::vector<std::size_t> starts,
                                            std::size_t finite) {
    exclusive_scan(starts);
    std::unique_ptr<Item[]> items(new Item[finite]);
    for_each_block(static_cast<std::size_t>(points.cols()), [&](std::size_t b, std::size_t begin, std::size_t end) {
        std::size_t out = starts[b];
        for (std::size_t i = begin; i < end; ++i)
            if (is_finite(points, i))
                items[out++] = Item::make(grid.key(points.col(static_cast<Eigen::Index>(i))), static_cast<std::uint32_t>(i));
    });
    return items;
}

/// One centroid per run of equal keys with at least min_points points, in key order.
template <class Item>
void reduce_runs(const Points& points, const Item* sorted, std::size_t n, std::uint32_t min_points,
                 VoxelGridResult& result, bool with_labels) {
    const auto starts_run = [&](std::size_t i) { return i == 0 || sorted[i].key() != sorted[i - 1].key(); };
    const auto run_end = [&](std::size_t i) {
        do ++i;
        while (i < n && !starts_run(i));
        return i;
    };
    const std::size_t min_count = std::max<std::uint32_t>(min_points, 1);
    // A run belongs to the block where it starts, even when it continues into the next.
    std::vector<std::size_t> first_voxel(block_count(n));
    for_each_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
        std::size_t count = 0;
        for (std::size_t i = begin; i < end; ++i)
            if (starts_run(i) && (min_count == 1 || run_end(i) - i >= min_count)) ++count;
        first_voxel[b] = count;
    });
    result.centroids.resize(3, static_cast<Eigen::Index>(exclusive_scan(first_voxel)));
    for_each_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
        std::size_t voxel = first_voxel[b];
        for (std::size_t i = begin; i < end; ++i) {
            if (!starts_run(i)) continue;
            const std::size_t last = run_end(i);
            if (last - i < min_count) continue;
            Eigen::Vector3f sum = Eigen::Vector3f::Zero();
            for (std::size_t j = i; j < last; ++j) {
                // The sorted order visits points at random: fetch ahead to hide the cache misses,
                // which otherwise take a third of the whole downsampling.
                if (j + kPrefetchDistance < n) __builtin_prefetch(points.col(sorted[j + kPrefetchDistance].index()).data());
                sum += points.col(sorted[j].index());
                if (with_labels) result.voxel_of_point[sorted[j].index()] = static_cast<std::uint32_t>(voxel);
            }
            result.centroids.col(static_cast<Eigen::Index>(voxel++)) = sum / static_cast<float>(last - i);
        }
    });
}

template <class Item>
void downsample(const Points& points, const Grid& grid, const Bounds& bounds, std::vector<std::size_t> finite_per_block,
                const VoxelGridParams& params, VoxelGridResult& result, bool with_labels) {
    std::unique_ptr<Item[]> items = keyed_finite_points<Item>(points, grid, std::move(finite_per_block), bounds.finite);
    radix_sort(items, bounds.finite, static_cast<int>(std::bit_width(grid.cells - 1)));
    reduce_runs(points, items.get(), bounds.finite, params.min_points_per_voxel, result, with_labels);
}

VoxelGridResult compute(const Points& points, const VoxelGridParams& params, bool with_labels) {
    if (!(params.leaf_size > 0.0f) || !std::isfinite(params.leaf_size))
        throw std::invalid_argument("voxel_grid: leaf_size must be positive and finite, got " +
                                    std::to_string(params.leaf_size));
    VoxelGridResult result;
    if (with_labels) result.voxel_of_point.assign(static_cast<std::size_t>(points.cols()), kNoVoxel);
    std::vector<std::size_t> finite_per_block;
    const Bounds bounds = finite_bounds(points, finite_per_block);
    if (bounds.finite == 0) {
        result.centroids.resize(3, 0);
        return result;
    }
    const Grid grid = make_grid(bounds, params.leaf_size);
    if (grid.cells <= (std::uint64_t{1} << 32))
        downsample<PackedItem>(points, grid, bounds, std::move(finite_per_block), params, result, with_labels);
    else
        downsample<WideItem>(points, grid, bounds, std::move(finite_per_block), params, result, with_labels);
    return result;
}

}  // namespace

Points voxel_grid(const Points& points, const VoxelGridParams& params) {
    return compute(points, params, false).centroids;
}

VoxelGridResult voxel_grid_labeled(const Points& points, const VoxelGridParams& params) {
    return compute(points, params, true);
}

}  // namespace vpod
