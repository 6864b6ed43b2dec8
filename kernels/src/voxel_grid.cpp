#include "vpod/kernels/voxel_grid.hpp"

#include "radix_sort.hpp"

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

using detail::exclusive_scan;
using detail::for_each_sort_block;
using detail::sort_block_count;
using detail::PackedKeyIndex;
using detail::WideKeyIndex;

constexpr std::size_t kPrefetchDistance = 24;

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
    std::vector<Bounds> blocks(sort_block_count(n));
    for_each_sort_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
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
    for_each_sort_block(static_cast<std::size_t>(points.cols()), [&](std::size_t b, std::size_t begin, std::size_t end) {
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
    std::vector<std::size_t> first_voxel(sort_block_count(n));
    for_each_sort_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
        std::size_t count = 0;
        for (std::size_t i = begin; i < end; ++i)
            if (starts_run(i) && (min_count == 1 || run_end(i) - i >= min_count)) ++count;
        first_voxel[b] = count;
    });
    result.centroids.resize(3, static_cast<Eigen::Index>(exclusive_scan(first_voxel)));
    for_each_sort_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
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
    detail::radix_sort(items, bounds.finite, static_cast<int>(std::bit_width(grid.cells - 1)));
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
        downsample<PackedKeyIndex>(points, grid, bounds, std::move(finite_per_block), params, result, with_labels);
    else
        downsample<WideKeyIndex>(points, grid, bounds, std::move(finite_per_block), params, result, with_labels);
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
