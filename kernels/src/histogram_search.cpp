#include "vpod/kernels/histogram_search.hpp"

#include <tbb/blocked_range.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <unordered_set>

namespace vpod {
namespace {

// The documented summation order: bin i goes to partial sum i mod lane_count.
constexpr std::size_t lane_count = 8;
// Bins between two early-exit checks: rare enough that the check costs little next to the
// divisions, frequent enough to skip most of a hopeless row.
constexpr std::size_t bins_per_check = 64;
// Database rows per parallel task. Each block keeps its own k best, and blocks share each query's
// threshold as soon as one of them holds k rows, so later blocks skip most of theirs. The answer
// does not depend on it (every block list is exact), but it is a constant all the same so that
// work is split the same way each time.
constexpr std::size_t rows_per_block = 2048;

// GCC vector extensions hold the eight partial sums: one 8-float vector where AVX is on, two
// 4-float SSE vectors otherwise, the same order either way. (Plain loops over a float[8] made GCC
// vectorise across bin groups instead, with a shuffle per load, at half the speed.)
#if defined(__AVX__)
constexpr std::size_t lanes_per_vector = 8;
#else
constexpr std::size_t lanes_per_vector = 4;
#endif
constexpr std::size_t vectors_per_group = lane_count / lanes_per_vector;
using LaneVector = float __attribute__((vector_size(lanes_per_vector * sizeof(float))));
using LaneMask = std::int32_t __attribute__((vector_size(lanes_per_vector * sizeof(float))));

inline LaneVector load_lanes(const float* bins) {
    LaneVector lanes;
    std::memcpy(&lanes, bins, sizeof lanes);
    return lanes;
}

// The division runs on every lane, on 1 where the bin is skipped (so it never divides by zero),
// and a mask zeroes the skipped terms; bins whose sum is NaN are skipped too, as in FLANN.
inline LaneVector chi_squared_terms(LaneVector a, LaneVector b) {
    const LaneVector zero{};
    const LaneVector one = zero + 1.0f;
    const LaneVector sum = a + b;
    const LaneVector diff = a - b;
    const LaneMask counted = sum > zero;
    const LaneVector quotient = diff * diff / (counted ? sum : one);
    return reinterpret_cast<LaneVector>(reinterpret_cast<LaneMask>(quotient) & counted);
}

inline float chi_squared_term(float a, float b) {
    const float sum = a + b;
    return sum > 0.0f ? (a - b) * (a - b) / sum : 0.0f;
}

inline float combine_lanes(const float (&lanes)[lane_count]) {
    return ((lanes[0] + lanes[4]) + (lanes[2] + lanes[6])) + ((lanes[1] + lanes[5]) + (lanes[3] + lanes[7]));
}

inline float combine_lanes(const LaneVector (&vectors)[vectors_per_group]) {
    float lanes[lane_count];
    std::memcpy(lanes, vectors, sizeof lanes);
    return combine_lanes(lanes);
}

using GroupVector = float __attribute__((vector_size(4 * sizeof(float))));
constexpr std::size_t floats_per_group_vector = 4;

inline GroupVector load_groups(const float* sums) {
    GroupVector groups;
    std::memcpy(&groups, sums, sizeof groups);
    return groups;
}

// At most 1/x: the SSE estimate (relative error <= 1.5 * 2^-12 on every x86 CPU, inputs kept away
// from denormals) is far cheaper than a division; the bound's margin covers its error.
inline GroupVector reciprocal_estimate(GroupVector x) {
    const GroupVector smallest = GroupVector{} + std::numeric_limits<float>::min();
#if defined(__SSE__)
    // maxps returns its second operand when the first is NaN, as the select below does.
    const __m128 kept = _mm_max_ps(reinterpret_cast<__m128>(x), reinterpret_cast<__m128>(smallest));
    return reinterpret_cast<GroupVector>(_mm_rcp_ps(kept));
#else
    return 1.0f / (x > smallest ? x : smallest);
#endif
}

// Writes row's group sums (histogram_group_stride(dimension) floats, padding 0). A row with a
// negative bin (only in views never checked) gets NaN sums: the bound does not hold for it, and a
// NaN bound never skips a row. NaN bins make their group NaN for the same effect.
void compute_group_sums(const float* row, std::size_t dimension, float* sums) {
    const std::size_t group_stride = histogram_group_stride(dimension);
    bool negative = false;
    for (std::size_t group = 0; group < group_stride; ++group) {
        const std::size_t first = group * histogram_bins_per_group;
        const std::size_t last = std::min(dimension, first + histogram_bins_per_group);
        float sum = 0.0f;
        for (std::size_t bin = first; bin < last; ++bin) {
            sum += row[bin];
            negative = negative || row[bin] < 0.0f;
        }
        sums[group] = sum;
    }
    if (negative)
        std::fill(sums, sums + group_stride, std::numeric_limits<float>::quiet_NaN());
}

// For each row, a value that the row's float distance to the query (bounded_distance, run to the
// end) provably exceeds whenever this value exceeds a threshold; NaN when nothing is known.
//
// Why it holds, with u = 2^-24, all bins >= 0 and finite: the float group sums carry an error of at
// most 7u of the exact ones, so each computed group term exceeds the exact (A−B)²/(A+B) by at most
// 3 * 7u * (A+B) plus 4e-4 relative (rcp estimate and five roundings); summed, the computed bound
// exceeds the exact one by < 1e-5 * (both masses) plus 5e-4 relative (so the margin may use the
// largest row mass for every row). The float distance is at
// least (1 − 47u) of the exact distance (terms >= 0, each through <= 5 roundings and <= 42 additions)
// less 4e-17 for squares that underflow. Scaling by 1 − 1e-3 and subtracting 1e-5 * (masses) and
// 1e-15 leaves room for all of it. An overflow anywhere makes the bound 0, inf or NaN, or the
// distance inf; none of those can skip a row that would match.
//
// Bounds for rows_at_once consecutive rows per call: each row's sums form their own dependency
// chain, so the additions of several rows overlap instead of waiting on one another.
constexpr std::size_t rows_at_once = 4;

template <std::size_t row_count>
void certified_lower_bounds(const float* row_sums, const float* query_sums, std::size_t group_stride,
                            float slack, float* bounds) {
    GroupVector bound[row_count] = {};
    for (std::size_t group = 0; group < group_stride; group += floats_per_group_vector) {
        const GroupVector b = load_groups(query_sums + group);
        for (std::size_t r = 0; r < row_count; ++r) {
            const GroupVector a = load_groups(row_sums + r * group_stride + group);
            const GroupVector diff = a - b;
            bound[r] += diff * (diff * reciprocal_estimate(a + b));
        }
    }
    for (std::size_t r = 0; r < row_count; ++r)
        bounds[r] = ((bound[r][0] + bound[r][2]) + (bound[r][1] + bound[r][3])) * (1.0f - 1e-3f) - slack;
}

float group_sum_total(const float* sums, std::size_t group_stride) {
    GroupVector total{};
    for (std::size_t group = 0; group < group_stride; group += floats_per_group_vector)
        total += load_groups(sums + group);
    return (total[0] + total[2]) + (total[1] + total[3]);
}

// The absolute part of the bound's margin for one query: 1e-5 of the largest row mass plus the
// query's, and 1e-15 (see certified_lower_bounds).
float bound_slack(float largest_row_mass, float query_mass) {
    return 1e-5f * (largest_row_mass + query_mass) + 1e-15f;
}

// The distance, or some value > bound once a partial sum exceeds bound. Every term is >= 0
// (or NaN, which no comparison passes) and float addition is monotone, so the full distance is
// at least any partial one: stopping early only ever drops rows that would be rejected.
float bounded_distance(const float* a, const float* b, std::size_t dimension, float bound) {
    LaneVector sums[vectors_per_group] = {};
    const std::size_t full_groups_end = dimension / lane_count * lane_count;
    std::size_t bin = 0;
    while (bin < full_groups_end) {
        const std::size_t stop = std::min(full_groups_end, bin + bins_per_check);
        for (; bin < stop; bin += lane_count)
            for (std::size_t v = 0; v < vectors_per_group; ++v) {
                const std::size_t first = bin + v * lanes_per_vector;
                sums[v] += chi_squared_terms(load_lanes(a + first), load_lanes(b + first));
            }
        const float partial = combine_lanes(sums);
        if (partial > bound)
            return partial;
    }
    float lanes[lane_count];
    std::memcpy(lanes, sums, sizeof lanes);
    for (std::size_t lane = 0; bin + lane < dimension; ++lane)
        lanes[lane] += chi_squared_term(a[bin + lane], b[bin + lane]);
    return combine_lanes(lanes);
}

bool bins_valid(std::span<const float> histogram) {
    return std::all_of(histogram.begin(), histogram.end(),
                       [](float bin) { return std::isfinite(bin) && bin >= 0.0f; });
}

void check_bins(std::span<const float> histogram, const char* what, std::size_t row) {
    if (!bins_valid(histogram))
        throw std::invalid_argument(std::string(what) + " row " + std::to_string(row) +
                                    " has a negative, NaN or infinite bin");
}

bool precedes(const Match& a, const Match& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
}

// Inserts a candidate into best[0, count) (sorted by precedes(), at most capacity long) unless it
// is farther than threshold or does not precede the worst of a full list. With labels (one per
// database row), the list holds one row per label: a row of a label already listed replaces that
// row when it precedes it, and is dropped otherwise.
inline void offer(Match candidate, float threshold, std::size_t capacity, const std::uint32_t* labels, Match* best,
                  std::size_t& count) {
    if (!(candidate.distance <= threshold))
        return;
    if (labels != nullptr)
        for (std::size_t i = 0; i < count; ++i)
            if (labels[best[i].index] == labels[candidate.index]) {
                if (!precedes(candidate, best[i]))
                    return;
                std::copy(best + i + 1, best + count, best + i);
                --count;
                break;
            }
    if (count == capacity && !precedes(candidate, best[count - 1]))
        return;
    std::size_t slot = count == capacity ? count - 1 : count++;
    for (; slot > 0 && precedes(candidate, best[slot - 1]); --slot)
        best[slot] = best[slot - 1];
    best[slot] = candidate;
}

struct Query {
    const float* bins;
    const float* group_sums;
    float bound_slack;
};

// The query's threshold that every block of it may tighten: the k-th smallest distance any block has
// found so far (+inf until one holds k). Each block holds k distances no larger, so the query's k-th
// best can only be smaller: a row whose bound exceeds it cannot be in the answer, whichever block
// published it and whenever. Which rows get skipped depends on the threads' timing; the answer not.
class SharedThreshold {
public:
    float load() const { return value_.load(std::memory_order_relaxed); }
    void lower_to(float distance) {
        float current = value_.load(std::memory_order_relaxed);
        while (distance < current && !value_.compare_exchange_weak(current, distance, std::memory_order_relaxed)) {
        }
    }

private:
    std::atomic<float> value_{std::numeric_limits<float>::infinity()};
};

// Keeps the best `capacity` matches of rows [first, last) in best[0, count), sorted by
// precedes(). Bounds first, then the distances of the rows with the smallest bounds (the seeds:
// their distances make the threshold tight from the start), then every other row whose bound does
// not exclude it, in ascending order. A row is skipped only when its distance would exceed the
// threshold (this block's k-th best, the query's shared one or max_distance), so the list holds
// every row of the block that a full scan's answer holds. `shared`: null when capacity < k, as a
// shorter list bounds nothing. With `labels`, the block's k best labels, each by its nearest row
// (offer); a full list still bounds the answer, as it names k labels at most that far.
std::size_t block_top_k(const HistogramMatrixView& database, const float* group_sums, const Query& query,
                        std::size_t first, std::size_t last, std::size_t capacity, float max_distance,
                        const std::uint32_t* labels, SharedThreshold* shared, Match* best) {
    const std::size_t group_stride = histogram_group_stride(database.dimension);
    const std::size_t row_count = last - first;
    std::array<float, rows_per_block> bounds;
    std::size_t bounded = 0;
    for (; bounded + rows_at_once <= row_count; bounded += rows_at_once)
        certified_lower_bounds<rows_at_once>(group_sums + (first + bounded) * group_stride, query.group_sums,
                                             group_stride, query.bound_slack, bounds.data() + bounded);
    for (; bounded < row_count; ++bounded)
        certified_lower_bounds<1>(group_sums + (first + bounded) * group_stride, query.group_sums, group_stride,
                                  query.bound_slack, bounds.data() + bounded);

    // Seeds: the rows of the capacity smallest bounds, smallest first (NaN bounds never qualify),
    // kept in a max-heap, so that most rows cost one comparison with its top.
    std::array<std::uint16_t, rows_per_block> seeds;
    std::size_t seed_count = 0;
    const auto smaller_bound = [&](std::uint16_t a, std::uint16_t b) {
        return bounds[a] < bounds[b] || (bounds[a] == bounds[b] && a < b);
    };
    const auto seeds_end = [&] { return seeds.begin() + static_cast<std::ptrdiff_t>(seed_count); };
    for (std::size_t row = 0; row < row_count; ++row) {
        const auto candidate = static_cast<std::uint16_t>(row);
        if (std::isnan(bounds[row]) || (seed_count == capacity && !smaller_bound(candidate, seeds[0])))
            continue;
        if (seed_count == capacity) {
            std::pop_heap(seeds.begin(), seeds_end(), smaller_bound);
            --seed_count;
        }
        seeds[seed_count++] = candidate;
        std::push_heap(seeds.begin(), seeds_end(), smaller_bound);
    }
    std::sort_heap(seeds.begin(), seeds_end(), smaller_bound);

    std::size_t count = 0;
    const auto threshold = [&] {
        const float limit = shared ? std::min(shared->load(), max_distance) : max_distance;
        return count == capacity ? std::min(best[count - 1].distance, limit) : limit;
    };
    const auto consider = [&](std::size_t row) {
        const float bound = threshold();
        if (bounds[row] > bound)
            return;
        offer({static_cast<std::uint32_t>(first + row),
               bounded_distance(database.data + (first + row) * database.stride, query.bins, database.dimension, bound)},
              bound, capacity, labels, best, count);
        if (shared && count == capacity)
            shared->lower_to(best[count - 1].distance);
    };
    for (std::size_t s = 0; s < seed_count; ++s)
        consider(seeds[s]);
    std::sort(seeds.begin(), seeds.begin() + static_cast<std::ptrdiff_t>(seed_count));

    std::size_t next_seed = 0;
    for (std::size_t row = 0; row < row_count; ++row) {
        if (next_seed < seed_count && seeds[next_seed] == row) {
            ++next_seed;
            continue;
        }
        consider(row);
    }
    return count;
}

void check_search_arguments(const HistogramMatrixView& database, std::size_t k, float max_distance) {
    check_histogram_layout(database);
    if (k == 0)
        throw std::invalid_argument("top_k: k must be at least 1");
    if (database.rows > std::size_t{std::numeric_limits<std::uint32_t>::max()})
        throw std::invalid_argument("top_k: the database has more rows than a 32-bit index can name");
    if (std::isnan(max_distance) || max_distance < 0.0f)
        throw std::invalid_argument("top_k_batch: max_distance must be >= 0 (inf for no limit)");
}

// query_at(q) gives the q-th query's bins (already checked, database.dimension of them); labels:
// null, or one per database row (checked).
template <class QueryAt>
std::vector<std::vector<Match>> search(const HistogramMatrixView& database, std::size_t query_count,
                                       QueryAt query_at, std::size_t k, float max_distance,
                                       const std::uint32_t* labels = nullptr) {
    std::vector<std::vector<Match>> results(query_count);
    if (database.rows == 0 || query_count == 0)
        return results;

    const std::size_t group_stride = histogram_group_stride(database.dimension);
    std::vector<float> computed_group_sums;
    const float* group_sums = database.group_sums;
    if (group_sums == nullptr) {
        computed_group_sums.resize(database.rows * group_stride);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, database.rows, 256),
                          [&](const tbb::blocked_range<std::size_t>& rows) {
            for (std::size_t row = rows.begin(); row != rows.end(); ++row)
                compute_group_sums(database.data + row * database.stride, database.dimension,
                                   computed_group_sums.data() + row * group_stride);
        });
        group_sums = computed_group_sums.data();
    }
    float largest_row_mass = 0.0f;
    for (std::size_t row = 0; row < database.rows; ++row) {
        // NaN sums (bad rows) drop out here; their bounds are NaN and skip nothing anyway.
        const float row_mass = group_sum_total(group_sums + row * group_stride, group_stride);
        largest_row_mass = std::max(largest_row_mass, row_mass);
    }
    std::vector<float> query_group_sums(query_count * group_stride);
    std::vector<Query> queries(query_count);
    for (std::size_t q = 0; q < query_count; ++q) {
        float* sums = query_group_sums.data() + q * group_stride;
        compute_group_sums(query_at(q), database.dimension, sums);
        queries[q] = {query_at(q), sums,
                      bound_slack(largest_row_mass, group_sum_total(sums, group_stride))};
    }

    const std::size_t block_count = (database.rows + rows_per_block - 1) / rows_per_block;
    const std::size_t capacity = std::min(k, rows_per_block);
    std::vector<Match> block_best(query_count * block_count * capacity);
    std::vector<std::size_t> block_found(query_count * block_count);
    std::vector<SharedThreshold> thresholds(capacity == k ? query_count : 0);

    tbb::parallel_for(tbb::blocked_range2d<std::size_t>(0, query_count, 1, 0, block_count, 1),
                      [&](const tbb::blocked_range2d<std::size_t>& range) {
        for (std::size_t q = range.rows().begin(); q != range.rows().end(); ++q) {
            for (std::size_t block = range.cols().begin(); block != range.cols().end(); ++block) {
                const std::size_t slot = q * block_count + block;
                const std::size_t first = block * rows_per_block;
                const std::size_t last = std::min(database.rows, first + rows_per_block);
                block_found[slot] = block_top_k(database, group_sums, queries[q], first, last, capacity, max_distance,
                                                labels, thresholds.empty() ? nullptr : &thresholds[q],
                                                block_best.data() + slot * capacity);
            }
        }
    }, tbb::simple_partitioner());

    for (std::size_t q = 0; q < query_count; ++q) {
        std::vector<Match>& merged = results[q];
        for (std::size_t block = 0; block < block_count; ++block) {
            const std::size_t slot = q * block_count + block;
            const Match* found = block_best.data() + slot * capacity;
            merged.insert(merged.end(), found, found + block_found[slot]);
        }
        // (distance, index) is a total order here: NaN distances never got into a block list.
        if (block_count > 1)
            std::sort(merged.begin(), merged.end(), precedes);
        if (labels != nullptr && block_count > 1) {
            std::unordered_set<std::uint32_t> listed;
            std::erase_if(merged, [&](const Match& match) { return !listed.insert(labels[match.index]).second; });
        }
        if (merged.size() > k)
            merged.resize(k);
    }
    return results;
}

}  // namespace

void check_histogram_layout(const HistogramMatrixView& view) {
    if (view.dimension == 0)
        throw std::invalid_argument("histogram matrix: dimension must be at least 1");
    if (view.stride < view.dimension || view.stride % histogram_stride_multiple != 0)
        throw std::invalid_argument("histogram matrix: stride " + std::to_string(view.stride) +
                                    " must be >= the dimension " + std::to_string(view.dimension) +
                                    " and a multiple of " + std::to_string(histogram_stride_multiple));
    if (view.rows > 0 && view.data == nullptr)
        throw std::invalid_argument("histogram matrix: null data with rows");
    if (std::bit_cast<std::uintptr_t>(view.data) % histogram_alignment_bytes != 0)
        throw std::invalid_argument("histogram matrix: data must be 64-byte aligned");
}

void check_histograms(const HistogramMatrixView& view) {
    check_histogram_layout(view);
    for (std::size_t row = 0; row < view.rows; ++row)
        check_bins(view.row(row), "histogram matrix", row);
}

HistogramMatrix::HistogramMatrix(std::size_t dimension)
    : dimension_(dimension), stride_(histogram_stride(dimension)) {
    if (dimension == 0)
        throw std::invalid_argument("HistogramMatrix: dimension must be at least 1");
}

void HistogramMatrix::append(std::span<const float> histogram) {
    if (histogram.size() != dimension_)
        throw std::invalid_argument("HistogramMatrix::append: histogram has " +
                                    std::to_string(histogram.size()) + " bins, the matrix " +
                                    std::to_string(dimension_));
    check_bins(histogram, "HistogramMatrix::append:", rows_);
    storage_.insert(storage_.end(), histogram.begin(), histogram.end());
    storage_.resize(storage_.size() + stride_ - dimension_, 0.0f);
    group_sums_.resize(group_sums_.size() + histogram_group_stride(dimension_));
    compute_group_sums(histogram.data(), dimension_,
                       group_sums_.data() + group_sums_.size() - histogram_group_stride(dimension_));
    ++rows_;
}

void HistogramMatrix::reserve(std::size_t rows) {
    storage_.reserve(rows * stride_);
    group_sums_.reserve(rows * histogram_group_stride(dimension_));
}

float chi_squared_distance(std::span<const float> a, std::span<const float> b) {
    if (a.size() != b.size())
        throw std::invalid_argument("chi_squared_distance: histograms of " + std::to_string(a.size()) +
                                    " and " + std::to_string(b.size()) + " bins");
    return bounded_distance(a.data(), b.data(), a.size(), std::numeric_limits<float>::infinity());
}

std::vector<Match> top_k(const HistogramMatrixView& database, std::span<const float> query, std::size_t k) {
    const float no_limit = std::numeric_limits<float>::infinity();
    check_search_arguments(database, k, no_limit);
    if (query.size() != database.dimension)
        throw std::invalid_argument("top_k: query has " + std::to_string(query.size()) +
                                    " bins, the database " + std::to_string(database.dimension));
    check_bins(query, "top_k: query", 0);
    auto results = search(database, 1, [&](std::size_t) { return query.data(); }, k, no_limit);
    return std::move(results.front());
}

std::vector<std::vector<Match>> top_k_batch(const HistogramMatrixView& database,
                                            const HistogramMatrixView& queries, std::size_t k,
                                            float max_distance, std::span<const std::uint32_t> row_labels) {
    check_search_arguments(database, k, max_distance);
    if (!row_labels.empty() && row_labels.size() != database.rows)
        throw std::invalid_argument("top_k_batch: " + std::to_string(row_labels.size()) + " row labels for " +
                                    std::to_string(database.rows) + " rows");
    check_histogram_layout(queries);
    if (queries.dimension != database.dimension)
        throw std::invalid_argument("top_k_batch: queries have " + std::to_string(queries.dimension) +
                                    " bins, the database " + std::to_string(database.dimension));
    for (std::size_t q = 0; q < queries.rows; ++q)
        check_bins(queries.row(q), "top_k_batch: query", q);
    return search(database, queries.rows, [&](std::size_t q) { return queries.row(q).data(); }, k,
                  max_distance, row_labels.empty() ? nullptr : row_labels.data());
}

}  // namespace vpod
