#include "vpod/kernels/voxel_grid.hpp"

#include "radix_sort.hpp"

#include <emmintrin.h>

#include <algorithm>
#include <array>
#include <bit>
#include <memory>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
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

/// Four consecutive points of a packed xyz buffer, deinterleaved into x, y and z lanes. The two
/// passes over the input points run four points at a time: scalar, they were half the time.
struct FourPoints {
    __m128 x, y, z;
};

inline FourPoints load_four(const float* xyz) {
    const __m128 a = _mm_loadu_ps(xyz), b = _mm_loadu_ps(xyz + 4), c = _mm_loadu_ps(xyz + 8);
    const __m128 x_high = _mm_shuffle_ps(b, c, _MM_SHUFFLE(0, 1, 0, 2));  // x2 . x3 .
    const __m128 y_low = _mm_shuffle_ps(a, b, _MM_SHUFFLE(0, 0, 1, 1));   // y0 . y1 .
    const __m128 y_high = _mm_shuffle_ps(b, c, _MM_SHUFFLE(2, 2, 3, 3));  // y2 . y3 .
    const __m128 z_low = _mm_shuffle_ps(a, b, _MM_SHUFFLE(1, 1, 2, 2));   // z0 . z1 .
    return {_mm_shuffle_ps(a, x_high, _MM_SHUFFLE(2, 0, 3, 0)), _mm_shuffle_ps(y_low, y_high, _MM_SHUFFLE(2, 0, 2, 0)),
            _mm_shuffle_ps(z_low, c, _MM_SHUFFLE(3, 0, 2, 0))};
}

/// All-ones lanes for the points whose three coordinates are finite (v - v is 0 only then).
inline __m128 finite_lanes(const FourPoints& p) {
    const __m128 zero = _mm_setzero_ps();
    return _mm_and_ps(_mm_and_ps(_mm_cmpeq_ps(_mm_sub_ps(p.x, p.x), zero), _mm_cmpeq_ps(_mm_sub_ps(p.y, p.y), zero)),
                      _mm_cmpeq_ps(_mm_sub_ps(p.z, p.z), zero));
}

inline __m128 select(__m128 mask, __m128 if_set, __m128 otherwise) {
    return _mm_or_ps(_mm_and_ps(mask, if_set), _mm_andnot_ps(mask, otherwise));
}

inline float lowest_lane(__m128 v, __m128 (*combine)(__m128, __m128)) {
    v = combine(v, _mm_movehl_ps(v, v));
    return _mm_cvtss_f32(combine(v, _mm_shuffle_ps(v, v, _MM_SHUFFLE(1, 1, 1, 1))));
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
        const __m128 infinity = _mm_set1_ps(std::numeric_limits<float>::infinity());
        const __m128 negative_infinity = _mm_set1_ps(-std::numeric_limits<float>::infinity());
        FourPoints min{infinity, infinity, infinity}, max{negative_infinity, negative_infinity, negative_infinity};
        std::size_t finite = 0, i = begin;
        for (; i + 4 <= end; i += 4) {
            const FourPoints p = load_four(points.data() + 3 * i);
            const __m128 mask = finite_lanes(p);
            min = {_mm_min_ps(min.x, select(mask, p.x, infinity)), _mm_min_ps(min.y, select(mask, p.y, infinity)),
                   _mm_min_ps(min.z, select(mask, p.z, infinity))};
            max = {_mm_max_ps(max.x, select(mask, p.x, negative_infinity)),
                   _mm_max_ps(max.y, select(mask, p.y, negative_infinity)),
                   _mm_max_ps(max.z, select(mask, p.z, negative_infinity))};
            finite += static_cast<std::size_t>(std::popcount(static_cast<unsigned>(_mm_movemask_ps(mask))));
        }
        Bounds bounds;
        bounds.min = {lowest_lane(min.x, _mm_min_ps), lowest_lane(min.y, _mm_min_ps), lowest_lane(min.z, _mm_min_ps)};
        bounds.max = {lowest_lane(max.x, _mm_max_ps), lowest_lane(max.y, _mm_max_ps), lowest_lane(max.z, _mm_max_ps)};
        bounds.finite = finite;
        for (; i < end; ++i) {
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
    /// Cell indices and linear keys all fit 32-bit lanes.
    bool fits_32_bits;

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
    constexpr std::int64_t kLaneLimit = std::int64_t{1} << 31;
    grid.fits_32_bits = cells <= (std::uint64_t{1} << 32);
    for (int a = 0; a < 3; ++a)
        grid.fits_32_bits = grid.fits_32_bits && grid.origin[a] >= -kLaneLimit &&
                            checked_floor(bounds.max[a] * grid.inverse_leaf) < kLaneLimit - 1;
    return grid;
}

/// a * b in each 32-bit lane, modulo 2^32 (SSE2 multiplies only lanes 0 and 2 at a time).
inline __m128i multiply_lanes(__m128i a, __m128i b) {
    const __m128i even = _mm_mul_epu32(a, b), odd = _mm_mul_epu32(_mm_srli_epi64(a, 32), _mm_srli_epi64(b, 32));
    return _mm_unpacklo_epi32(_mm_shuffle_epi32(even, _MM_SHUFFLE(0, 0, 2, 0)), _mm_shuffle_epi32(odd, _MM_SHUFFLE(0, 0, 2, 0)));
}

/// floor(v) in each lane for |v| < 2^31: truncate, then step down where that rounded up.
inline __m128i floor_lanes(__m128 v) {
    const __m128i truncated = _mm_cvttps_epi32(v);
    return _mm_add_epi32(truncated, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(truncated), v)));
}

/// Grid::key of the finite points among the groups of four in [begin, end), written from `out`
/// on; returns the end of what was written. Needs grid.fits_32_bits.
PackedKeyIndex* packed_keys_by_four(const Points& points, const Grid& grid, std::size_t begin, std::size_t end,
                                    PackedKeyIndex* out) {
    const __m128 inverse_leaf = _mm_set1_ps(grid.inverse_leaf);
    __m128i origin[3], stride[3];
    for (int a = 0; a < 3; ++a) {
        origin[a] = _mm_set1_epi32(static_cast<std::int32_t>(grid.origin[a]));
        stride[a] = _mm_set1_epi32(static_cast<std::int32_t>(static_cast<std::uint32_t>(grid.stride[a])));
    }
    const auto cell = [&](__m128 coordinate, int a) {
        return _mm_sub_epi32(floor_lanes(_mm_mul_ps(coordinate, inverse_leaf)), origin[a]);
    };
    for (std::size_t i = begin; i + 4 <= end; i += 4) {
        const FourPoints p = load_four(points.data() + 3 * i);
        const int finite = _mm_movemask_ps(finite_lanes(p));
        if (finite == 0) continue;
        // The linear key is below 2^32, so its lanes may wrap while it is summed.
        const __m128i key = _mm_add_epi32(_mm_add_epi32(cell(p.x, 0), multiply_lanes(cell(p.y, 1), stride[1])),
                                          multiply_lanes(cell(p.z, 2), stride[2]));
        const auto first = static_cast<std::int32_t>(i);
        const __m128i index = _mm_setr_epi32(first, first + 1, first + 2, first + 3);
        if (finite == 0xF) {
            _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm_unpacklo_epi32(index, key));
            _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2), _mm_unpackhi_epi32(index, key));
            out += 4;
            continue;
        }
        alignas(16) std::uint32_t keys[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(keys), key);
        for (int lane = 0; lane < 4; ++lane)
            if ((finite >> lane & 1) != 0) *out++ = PackedKeyIndex::make(keys[lane], static_cast<std::uint32_t>(i) + static_cast<std::uint32_t>(lane));
    }
    return out;
}

template <class Item>
std::unique_ptr<Item[]> keyed_finite_points(const Points& points, const Grid& grid, std::vector<std::size_t> starts,
                                            std::size_t finite) {
    exclusive_scan(starts);
    std::unique_ptr<Item[]> items(new Item[finite]);
    for_each_sort_block(static_cast<std::size_t>(points.cols()), [&](std::size_t b, std::size_t begin, std::size_t end) {
        std::size_t out = starts[b], i = begin;
        if constexpr (std::is_same_v<Item, PackedKeyIndex>) {
            if (grid.fits_32_bits) {
                out = static_cast<std::size_t>(packed_keys_by_four(points, grid, begin, end, items.get() + out) - items.get());
                i = end - (end - begin) % 4;
            }
        }
        for (; i < end; ++i)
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
        if (min_count == 1) {
            // Every run start is a voxel: a branch-free count.
            count = begin == 0 ? 1 : 0;
            for (std::size_t i = std::max<std::size_t>(begin, 1); i < end; ++i)
                count += sorted[i].key() != sorted[i - 1].key() ? 1 : 0;
        } else {
            for (std::size_t i = begin; i < end; ++i)
                if (starts_run(i) && run_end(i) - i >= min_count) ++count;
        }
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
