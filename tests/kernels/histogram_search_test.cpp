#include "vpod/kernels/histogram_search.hpp"
#include "../support/vfh_like_histograms.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

using vpod::test::vfh_like;

constexpr std::size_t vfh_bins = 308;
const float inf = std::numeric_limits<float>::infinity();
const float nan = std::numeric_limits<float>::quiet_NaN();

HistogramMatrix matrix_of(std::size_t dimension, const std::vector<std::vector<float>>& rows) {
    HistogramMatrix matrix(dimension);
    for (const auto& row : rows)
        matrix.append(row);
    return matrix;
}

// Uniform bins with about a third of them zero, so that both-zero bins occur between rows.
HistogramMatrix random_histograms(std::size_t rows, std::size_t dimension, std::uint32_t seed) {
    std::mt19937 generator(seed);
    std::uniform_real_distribution<float> bin(0.0f, 10.0f);
    std::bernoulli_distribution empty(0.35);
    HistogramMatrix matrix(dimension);
    matrix.reserve(rows);
    std::vector<float> histogram(dimension);
    for (std::size_t r = 0; r < rows; ++r) {
        for (float& value : histogram)
            value = empty(generator) ? 0.0f : bin(generator);
        matrix.append(histogram);
    }
    return matrix;
}

double reference_distance(std::span<const float> a, std::span<const float> b) {
    double sum = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const double total = double{a[i]} + double{b[i]};
        if (total > 0.0)
            sum += (double{a[i]} - double{b[i]}) * (double{a[i]} - double{b[i]}) / total;
    }
    return sum;
}

TEST(ChiSquaredDistance, HandComputedCases) {
    // (1-0)²/1 + skipped + 0 + (0-3)²/3 = 1 + 3.
    const std::vector<float> a{1, 0, 2, 0};
    const std::vector<float> b{0, 0, 2, 3};
    EXPECT_EQ(chi_squared_distance(a, b), 4.0f);
    EXPECT_EQ(chi_squared_distance(b, a), 4.0f);
    EXPECT_EQ(chi_squared_distance(a, a), 0.0f);
    // 4/4 + 4/6, no ½ factor.
    EXPECT_FLOAT_EQ(chi_squared_distance(std::vector<float>{1, 2}, std::vector<float>{3, 4}),
                    1.0f + 4.0f / 6.0f);
    // 19 bins (two full lane groups and a tail), each (1-3)²/4 = 1.
    EXPECT_EQ(chi_squared_distance(std::vector<float>(19, 1.0f), std::vector<float>(19, 3.0f)), 19.0f);
    EXPECT_EQ(chi_squared_distance(std::vector<float>{}, std::vector<float>{}), 0.0f);
    EXPECT_THROW(chi_squared_distance(a, std::vector<float>{1, 2, 3}), std::invalid_argument);
}

TEST(ChiSquaredDistance, FollowsTheDocumentedSummationOrder) {
    const HistogramMatrix rows = random_histograms(40, vfh_bins + 3, 11);
    for (std::size_t r = 0; r + 1 < rows.rows(); r += 2) {
        const auto a = rows.row(r);
        const auto b = rows.row(r + 1);
        float lanes[8] = {};
        for (std::size_t i = 0; i < a.size(); ++i)
            if (a[i] + b[i] > 0.0f)
                lanes[i % 8] += (a[i] - b[i]) * (a[i] - b[i]) / (a[i] + b[i]);
        const float expected =
            ((lanes[0] + lanes[4]) + (lanes[2] + lanes[6])) + ((lanes[1] + lanes[5]) + (lanes[3] + lanes[7]));
        EXPECT_EQ(std::bit_cast<std::uint32_t>(chi_squared_distance(a, b)),
                  std::bit_cast<std::uint32_t>(expected));
    }
}

TEST(ChiSquaredDistance, UncheckedBadBinsAreSkippedAsInFlann) {
    // Bin sums -> 0 (skipped), NaN (skipped), 4 (counted: 0).
    EXPECT_EQ(chi_squared_distance(std::vector<float>{-1, nan, 2}, std::vector<float>{1, 1, 2}), 0.0f);
    // A negative bin whose sum is still positive counts: (-1-3)²/2.
    EXPECT_EQ(chi_squared_distance(std::vector<float>{-1}, std::vector<float>{3}), 8.0f);
}

TEST(HistogramMatrix, PadsRowsToSixteenFloatsOnCacheLines) {
    HistogramMatrix matrix(vfh_bins);
    EXPECT_EQ(matrix.stride(), 320u);
    EXPECT_EQ(histogram_stride(16), 16u);
    EXPECT_EQ(histogram_stride(17), 32u);
    std::vector<float> histogram(vfh_bins);
    std::iota(histogram.begin(), histogram.end(), 1.0f);
    for (int r = 0; r < 3; ++r)
        matrix.append(histogram);
    ASSERT_EQ(matrix.rows(), 3u);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(matrix.data()) % 64, 0u);
    for (std::size_t r = 0; r < 3; ++r) {
        EXPECT_TRUE(std::equal(histogram.begin(), histogram.end(), matrix.row(r).begin()));
        for (std::size_t pad = vfh_bins; pad < matrix.stride(); ++pad)
            EXPECT_EQ(matrix.data()[r * matrix.stride() + pad], 0.0f);
    }
    EXPECT_NO_THROW(check_histograms(matrix.view()));
}

TEST(HistogramMatrix, RefusesBadHistograms) {
    EXPECT_THROW(HistogramMatrix(0), std::invalid_argument);
    HistogramMatrix matrix(3);
    EXPECT_THROW(matrix.append(std::vector<float>{1, 2}), std::invalid_argument);
    EXPECT_THROW(matrix.append(std::vector<float>{1, -0.5f, 2}), std::invalid_argument);
    EXPECT_THROW(matrix.append(std::vector<float>{1, nan, 2}), std::invalid_argument);
    EXPECT_THROW(matrix.append(std::vector<float>{inf, 1, 2}), std::invalid_argument);
    EXPECT_EQ(matrix.rows(), 0u);
    matrix.append(std::vector<float>{0, 0, 0});
    EXPECT_EQ(matrix.rows(), 1u);
}

TEST(HistogramMatrixView, LayoutAndValuesAreChecked) {
    alignas(64) std::array<float, 64> buffer{};
    const HistogramMatrixView good{buffer.data(), 4, 10, 16};
    EXPECT_NO_THROW(check_histogram_layout(good));
    EXPECT_NO_THROW(check_histograms(good));
    EXPECT_THROW(check_histogram_layout({buffer.data() + 1, 3, 10, 16}), std::invalid_argument);
    EXPECT_THROW(check_histogram_layout({buffer.data(), 2, 10, 24}), std::invalid_argument);
    EXPECT_THROW(check_histogram_layout({buffer.data(), 2, 20, 16}), std::invalid_argument);
    EXPECT_THROW(check_histogram_layout({buffer.data(), 2, 0, 16}), std::invalid_argument);
    EXPECT_THROW(check_histogram_layout({nullptr, 1, 10, 16}), std::invalid_argument);
    EXPECT_NO_THROW(check_histogram_layout({nullptr, 0, 10, 16}));
    EXPECT_THROW(top_k({buffer.data() + 1, 3, 10, 16}, std::vector<float>(10), 1), std::invalid_argument);

    buffer[16 + 9] = -1.0f;
    EXPECT_THROW(check_histograms(good), std::invalid_argument);
    buffer[16 + 9] = 0.0f;
    buffer[16 + 12] = nan;  // padding is never read
    EXPECT_NO_THROW(check_histograms(good));
}

TEST(TopK, ViewOverForeignMemoryIgnoresPadding) {
    alignas(64) std::array<float, 48> buffer{};
    std::fill(buffer.begin(), buffer.end(), nan);
    const std::array<std::array<float, 3>, 3> rows{{{5, 0, 0}, {1, 1, 0}, {0, 0, 9}}};
    for (std::size_t r = 0; r < rows.size(); ++r)
        std::copy(rows[r].begin(), rows[r].end(), buffer.begin() + static_cast<std::ptrdiff_t>(r * 16));
    const std::vector<float> query{1, 1, 1};
    const auto matches = top_k({buffer.data(), 3, 3, 16}, query, 3);
    // Row 1: 0 + 0 + 1; row 0: 16/6 + 1 + 1; row 2: 1 + 1 + 64/10.
    ASSERT_EQ(matches.size(), 3u);
    EXPECT_EQ(matches[0], (Match{1, 1.0f}));
    EXPECT_EQ(matches[1].index, 0u);
    EXPECT_EQ(matches[2].index, 2u);
    EXPECT_FLOAT_EQ(matches[1].distance, 16.0f / 6.0f + 2.0f);
    EXPECT_FLOAT_EQ(matches[2].distance, 2.0f + 6.4f);
}

TEST(TopK, UncheckedRowWithNaNDistanceIsNeverAMatch) {
    alignas(64) std::array<float, 32> buffer{};
    buffer[0] = inf;  // (inf - 1)² / inf = NaN
    buffer[16] = 2.0f;
    const auto matches = top_k({buffer.data(), 2, 1, 16}, std::vector<float>{1}, 2);
    ASSERT_EQ(matches.size(), 1u);
    EXPECT_EQ(matches[0].index, 1u);
}

TEST(TopK, EqualDistancesComeOutByIndex) {
    const HistogramMatrix database = matrix_of(2, {{4, 0}, {1, 2}, {0, 2}, {2, 1}, {1, 2}, {2, 1}, {0, 0}});
    const std::vector<float> query{1, 2};
    // Distances by row: 9/5 + 2 = 3.8, 0, 1, 1/3 + 1/3, 0, 1/3 + 1/3, 1 + 2 = 3.
    const auto matches = top_k(database.view(), query, 5);
    const std::vector<std::uint32_t> expected{1, 4, 3, 5, 2};
    ASSERT_EQ(matches.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i)
        EXPECT_EQ(matches[i].index, expected[i]) << "rank " << i;
    EXPECT_EQ(matches[0].distance, 0.0f);
    EXPECT_EQ(matches[2].distance, matches[3].distance);
    // Cutting through a tie keeps the lower index.
    const auto three = top_k(database.view(), query, 3);
    ASSERT_EQ(three.size(), 3u);
    EXPECT_EQ(three[2].index, 3u);
    EXPECT_EQ(top_k(database.view(), query, 1).front().index, 1u);
}

TEST(TopK, TiesAcrossDatabaseBlocksComeOutByIndex) {
    // 2,000 identical rows span four 512-row blocks: the first k indices win.
    HistogramMatrix database(4);
    for (int r = 0; r < 2000; ++r)
        database.append(std::vector<float>{1, 2, 3, 4});
    const auto matches = top_k(database.view(), std::vector<float>{4, 3, 2, 1}, 600);
    ASSERT_EQ(matches.size(), 600u);
    for (std::size_t i = 0; i < matches.size(); ++i)
        ASSERT_EQ(matches[i].index, i);
}

TEST(TopK, KLargerThanTheDatabaseReturnsEverythingSorted) {
    const HistogramMatrix database = random_histograms(37, 20, 5);
    const auto matches = top_k(database.view(), database.row(3), 100);
    ASSERT_EQ(matches.size(), 37u);
    EXPECT_EQ(matches[0], (Match{3, 0.0f}));
    for (std::size_t i = 1; i < matches.size(); ++i)
        EXPECT_LT(matches[i - 1].distance, matches[i].distance);
    std::vector<std::uint32_t> indices;
    for (const Match& match : matches)
        indices.push_back(match.index);
    std::sort(indices.begin(), indices.end());
    for (std::uint32_t i = 0; i < indices.size(); ++i)
        EXPECT_EQ(indices[i], i);
}

TEST(TopK, DistancesAreExactlyChiSquaredDistance) {
    const HistogramMatrix database = random_histograms(1300, vfh_bins, 6);
    const HistogramMatrix queries = random_histograms(5, vfh_bins, 7);
    const auto results = top_k_batch(database.view(), queries.view(), 1300);
    for (std::size_t q = 0; q < queries.rows(); ++q) {
        ASSERT_EQ(results[q].size(), 1300u);
        for (const Match& match : results[q])
            ASSERT_EQ(match.distance, chi_squared_distance(database.row(match.index), queries.row(q)));
    }
}

TEST(TopK, InvalidArgumentsThrow) {
    const HistogramMatrix database = random_histograms(10, 8, 1);
    const HistogramMatrix queries = random_histograms(2, 8, 2);
    const HistogramMatrix other_dimension = random_histograms(2, 9, 3);
    EXPECT_THROW(top_k(database.view(), queries.row(0), 0), std::invalid_argument);
    EXPECT_THROW(top_k(database.view(), std::vector<float>(9, 1.0f), 1), std::invalid_argument);
    const std::vector<float> negative_bin{1, 1, 1, -1, 1, 1, 1, 1};
    const std::vector<float> nan_bin{1, 1, 1, nan, 1, 1, 1, 1};
    EXPECT_THROW(top_k(database.view(), negative_bin, 1), std::invalid_argument);
    EXPECT_THROW(top_k(database.view(), nan_bin, 1), std::invalid_argument);
    EXPECT_THROW(top_k_batch(database.view(), queries.view(), 0), std::invalid_argument);
    EXPECT_THROW(top_k_batch(database.view(), other_dimension.view(), 1), std::invalid_argument);
    EXPECT_THROW(top_k_batch(database.view(), queries.view(), 1, nan), std::invalid_argument);
    EXPECT_THROW(top_k_batch(database.view(), queries.view(), 1, -1.0f), std::invalid_argument);
}

TEST(TopK, EmptyDatabaseOrNoQueries) {
    const HistogramMatrix empty(5);
    EXPECT_TRUE(top_k(empty.view(), std::vector<float>(5, 1.0f), 3).empty());
    const HistogramMatrix queries = random_histograms(4, 5, 9);
    const auto results = top_k_batch(empty.view(), queries.view(), 3);
    ASSERT_EQ(results.size(), 4u);
    for (const auto& matches : results)
        EXPECT_TRUE(matches.empty());
    EXPECT_TRUE(top_k_batch(queries.view(), empty.view(), 3).empty());
}

TEST(TopK, MaxDistanceDropsFartherMatches) {
    const HistogramMatrix database = matrix_of(1, {{3}, {1}, {2}, {0}, {5}});
    const HistogramMatrix queries = matrix_of(1, {{1}, {100}});
    // Query 1: rows 1 (0), 2 (1/3), 3 (1), 0 (1), 4 (16/6).
    const auto results = top_k_batch(database.view(), queries.view(), 4, 1.0f);
    ASSERT_EQ(results.size(), 2u);
    ASSERT_EQ(results[0].size(), 4u);  // a distance equal to max_distance is kept
    EXPECT_EQ(results[0][0], (Match{1, 0.0f}));
    EXPECT_EQ(results[0][1].index, 2u);
    EXPECT_EQ(results[0][2], (Match{0, 1.0f}));
    EXPECT_EQ(results[0][3], (Match{3, 1.0f}));
    EXPECT_TRUE(results[1].empty());
    const auto tight = top_k_batch(database.view(), queries.view(), 4, 0.5f);
    ASSERT_EQ(tight[0].size(), 2u);
    EXPECT_EQ(tight[0][1].index, 2u);
    EXPECT_EQ(top_k_batch(database.view(), queries.view(), 4, 0.0f)[0], (std::vector<Match>{{1, 0.0f}}));
}

TEST(TopK, SameAnswerForOneAndTwoThreads) {
    const HistogramMatrix database = random_histograms(1300, vfh_bins, 21);
    const HistogramMatrix queries = random_histograms(50, vfh_bins, 22);
    for (const std::size_t k : {std::size_t{5}, std::size_t{700}}) {
        std::vector<std::vector<Match>> one_thread;
        std::vector<std::vector<Match>> two_threads;
        {
            tbb::global_control control(tbb::global_control::max_allowed_parallelism, 1);
            one_thread = top_k_batch(database.view(), queries.view(), k);
        }
        {
            tbb::global_control control(tbb::global_control::max_allowed_parallelism, 2);
            two_threads = top_k_batch(database.view(), queries.view(), k);
        }
        ASSERT_EQ(one_thread.size(), 50u);
        for (std::size_t q = 0; q < one_thread.size(); ++q) {
            ASSERT_EQ(one_thread[q].size(), k);
            EXPECT_EQ(one_thread[q], two_threads[q]) << "query " << q << ", k " << k;
            EXPECT_EQ(one_thread[q], top_k(database.view(), queries.row(q), k)) << "query " << q;
        }
    }
}

// Against a double-precision brute force: the same ranking, except where two rows' exact
// distances lie within 1e-6 relative of each other (float rounding may then order them either way).
TEST(TopK, MatchesADoublePrecisionBruteForce) {
    const HistogramMatrix database = random_histograms(1300, vfh_bins, 31);
    const HistogramMatrix queries = random_histograms(50, vfh_bins, 32);
    constexpr std::size_t k = 10;
    const auto results = top_k_batch(database.view(), queries.view(), k);
    std::size_t near_ties = 0;
    for (std::size_t q = 0; q < queries.rows(); ++q) {
        std::vector<double> exact(database.rows());
        std::vector<std::uint32_t> order(database.rows());
        for (std::uint32_t r = 0; r < database.rows(); ++r) {
            exact[r] = reference_distance(database.row(r), queries.row(q));
            order[r] = r;
        }
        std::stable_sort(order.begin(), order.end(), [&](auto x, auto y) { return exact[x] < exact[y]; });
        ASSERT_EQ(results[q].size(), k);
        for (std::size_t rank = 0; rank < k; ++rank) {
            const Match& match = results[q][rank];
            EXPECT_NEAR(match.distance, exact[match.index], 1e-6 * exact[match.index]);
            if (match.index != order[rank]) {
                ++near_ties;
                EXPECT_NEAR(exact[match.index], exact[order[rank]], 1e-6 * exact[order[rank]])
                    << "query " << q << " rank " << rank;
            }
        }
    }
    EXPECT_LE(near_ties, 2u);
}

// The search skips rows by a lower bound on the distance; these compare it with a scan that
// computes every row's distance, which it must match bit for bit (index and float distance).
std::vector<Match> full_scan(const HistogramMatrixView& database, std::span<const float> query, std::size_t k,
                             float max_distance = inf, std::span<const std::uint32_t> labels = {}) {
    std::vector<Match> all;
    for (std::uint32_t r = 0; r < database.rows; ++r) {
        const float distance = chi_squared_distance(database.row(r), query);
        if (distance <= max_distance)
            all.push_back({r, distance});
    }
    std::sort(all.begin(), all.end(), [](const Match& a, const Match& b) {
        return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
    });
    if (!labels.empty()) {
        std::vector<Match> first_of_label;
        std::vector<bool> seen(*std::max_element(labels.begin(), labels.end()) + 1);
        for (const Match& match : all)
            if (!seen[labels[match.index]]) {
                seen[labels[match.index]] = true;
                first_of_label.push_back(match);
            }
        all = std::move(first_of_label);
    }
    if (all.size() > k)
        all.resize(k);
    return all;
}


// VFH-shaped rows, some repeated or with bins swapped inside a group of 8 (same group sums, so the
// same bound, different distances); queries are noisy copies of rows, so most rows are skipped.
struct VfhSearch {
    HistogramMatrix database{vfh_bins};
    HistogramMatrix queries{vfh_bins};
};

VfhSearch vfh_search(std::size_t rows, std::size_t query_count, std::uint32_t seed) {
    VfhSearch search;
    std::mt19937 generator(seed);
    std::uniform_int_distribution<std::size_t> pick(0, rows - 1);
    for (std::size_t r = 0; r < rows; ++r) {
        if (r > 0 && r % 7 == 0) {
            const auto source = search.database.row(pick(generator) % r);
            std::vector<float> copy(source.begin(), source.end());
            if (r % 14 == 0)
                std::swap(copy[16], copy[19]);
            search.database.append(copy);
        } else {
            search.database.append(vfh_like(generator));
        }
    }
    std::normal_distribution<float> noise(0.0f, 0.3f);
    for (std::size_t q = 0; q < query_count; ++q) {
        const auto source = search.database.row(pick(generator));
        std::vector<float> query(source.begin(), source.end());
        for (float& value : query)
            value = value > 0.0f ? std::max(0.0f, value + noise(generator)) : 0.0f;
        search.queries.append(query);
    }
    return search;
}

void expect_same_as_full_scan(const HistogramMatrixView& database, const HistogramMatrixView& queries,
                              std::size_t k, float max_distance = inf, std::span<const std::uint32_t> labels = {}) {
    std::vector<std::vector<Match>> one_thread;
    std::vector<std::vector<Match>> two_threads;
    {
        tbb::global_control control(tbb::global_control::max_allowed_parallelism, 1);
        one_thread = top_k_batch(database, queries, k, max_distance, labels);
    }
    {
        tbb::global_control control(tbb::global_control::max_allowed_parallelism, 2);
        two_threads = top_k_batch(database, queries, k, max_distance, labels);
    }
    ASSERT_EQ(one_thread.size(), queries.rows);
    for (std::size_t q = 0; q < queries.rows; ++q) {
        const auto expected = full_scan(database, queries.row(q), k, max_distance, labels);
        ASSERT_EQ(one_thread[q], expected) << "query " << q << ", k " << k << ", rows " << database.rows;
        ASSERT_EQ(two_threads[q], expected) << "query " << q << ", k " << k << ", rows " << database.rows;
    }
}

TEST(TopKBound, GroupSumsAreStoredBesideTheMatrix) {
    EXPECT_EQ(histogram_group_stride(vfh_bins), 40u);
    EXPECT_EQ(histogram_group_stride(8), 4u);
    EXPECT_EQ(histogram_group_stride(33), 8u);
    const HistogramMatrix matrix = random_histograms(3, 19, 4);
    const HistogramMatrixView view = matrix.view();
    ASSERT_NE(view.group_sums, nullptr);
    for (std::size_t r = 0; r < 3; ++r) {
        const auto row = matrix.row(r);
        const float* sums = view.group_sums + r * histogram_group_stride(19);
        float first = 0.0f;
        for (std::size_t bin = 0; bin < 8; ++bin)
            first += row[bin];
        EXPECT_EQ(sums[0], first);
        EXPECT_EQ(sums[2], row[16] + row[17] + row[18]);
        EXPECT_EQ(sums[3], 0.0f);
    }
}

TEST(TopKBound, SkippingRowsNeverChangesVfhResults) {
    for (const std::size_t rows : {std::size_t{1}, std::size_t{6}, std::size_t{1300}, std::size_t{4500}}) {
        const VfhSearch search = vfh_search(rows, 30, static_cast<std::uint32_t>(rows));
        // k above 16 seeds every block, and above the block size (2048) no block can bound the others.
        for (const std::size_t k : {std::size_t{1}, std::size_t{5}, std::size_t{16}, std::size_t{40}, std::size_t{300},
                                    std::size_t{2500}})
            expect_same_as_full_scan(search.database.view(), search.queries.view(), k);
        expect_same_as_full_scan(search.database.view(), search.queries.view(), 5, 60.0f);
        // The same rows through a view without the stored sums: the search computes them.
        HistogramMatrixView bare = search.database.view();
        bare.group_sums = nullptr;
        expect_same_as_full_scan(bare, search.queries.view(), 5);
    }
}

TEST(TopKBound, SkippingRowsNeverChangesRandomResults) {
    std::mt19937 generator(99);
    for (std::uint32_t trial = 0; trial < 40; ++trial) {
        const std::size_t dimension = std::uniform_int_distribution<std::size_t>(1, 70)(generator);
        const std::size_t rows = std::uniform_int_distribution<std::size_t>(1, 2500)(generator);
        const HistogramMatrix database = random_histograms(rows, dimension, 1000 + trial);
        // Half the queries are database rows (distance 0, then near ties), half random.
        HistogramMatrix queries(dimension);
        const HistogramMatrix random_queries = random_histograms(4, dimension, 2000 + trial);
        for (std::size_t q = 0; q < 4; ++q) {
            queries.append(database.row((q * 977) % rows));
            queries.append(random_queries.row(q));
        }
        for (const std::size_t k : {std::size_t{1}, std::size_t{3}, std::size_t{17}})
            expect_same_as_full_scan(database.view(), queries.view(), k);
    }
}

TEST(TopKBound, ExtremeMagnitudesAndCoarseBinsAreNotSkippedWrongly) {
    // Bins spanning 1e-30 .. 1e30 (so sums underflow or nearly overflow), and integer counts with
    // many exact ties at the k-th distance.
    std::mt19937 generator(5);
    std::uniform_real_distribution<float> exponent(-30.0f, 30.0f);
    std::uniform_int_distribution<int> count(0, 3);
    for (const float scale : {1e-30f, 1.0f, 1e30f}) {
        HistogramMatrix database(24);
        HistogramMatrix queries(24);
        std::vector<float> histogram(24);
        for (std::size_t r = 0; r < 600; ++r) {
            for (float& value : histogram)
                value = scale == 1.0f ? std::pow(10.0f, exponent(generator))
                                      : scale * static_cast<float>(count(generator));
            (r < 590 ? database : queries).append(histogram);
        }
        expect_same_as_full_scan(database.view(), queries.view(), 5);
        expect_same_as_full_scan(database.view(), queries.view(), 1);
    }
}

/// Rows and 10 queries of 12 bins, each bin a count 0-2: thousands of rows share each distance.
struct CountSearch {
    HistogramMatrix database{12};
    HistogramMatrix queries{12};
};

CountSearch small_counts(std::size_t rows, std::uint32_t seed) {
    CountSearch search;
    std::mt19937 generator(seed);
    std::uniform_int_distribution<int> count(0, 2);
    std::vector<float> histogram(12);
    for (std::size_t r = 0; r < rows + 10; ++r) {
        for (float& value : histogram)
            value = static_cast<float>(count(generator));
        (r < rows ? search.database : search.queries).append(histogram);
    }
    return search;
}

TEST(TopKBound, TiesAtTheKthDistanceAcrossBlocksComeOutByIndex) {
    // The threshold one block shares with the others often equals distances of rows elsewhere,
    // earlier and later.
    const CountSearch search = small_counts(6990, 17);
    for (const std::size_t k : {std::size_t{1}, std::size_t{5}, std::size_t{40}, std::size_t{700}})
        expect_same_as_full_scan(search.database.view(), search.queries.view(), k);
}

TEST(TopKBound, AListLongerThanABlockTakesRowsFartherThanAWholeBlock) {
    // The first 2048 rows (one block) all lie nearer the query than any later row: a k of 2500
    // needs 452 rows farther than every row of that block, which its full list must not exclude.
    HistogramMatrix database(4);
    for (std::size_t r = 0; r < 4500; ++r) {
        const float offset = static_cast<float>(r) * (r < 2048 ? 1e-4f : 1e-2f);
        database.append(std::vector<float>{1.0f + offset, 1.0f, 2.0f, 3.0f});
    }
    HistogramMatrix queries(4);
    queries.append(std::vector<float>{1.0f, 1.0f, 2.0f, 3.0f});
    expect_same_as_full_scan(database.view(), queries.view(), 2500);
    EXPECT_EQ(top_k(database.view(), queries.row(0), 2500).back().index, 2499u);
}

// Labels as a model database has them: runs of rows (a view and its cuts) share one, and some
// labels recur far apart; few labels, so most rows lose to a nearer row of their own label.
std::vector<std::uint32_t> runs_of_labels(std::size_t rows, std::uint32_t label_count, std::uint32_t seed) {
    std::mt19937 generator(seed);
    std::uniform_int_distribution<std::uint32_t> pick(0, label_count - 1);
    std::uniform_int_distribution<std::size_t> run_length(1, 30);
    std::vector<std::uint32_t> labels;
    while (labels.size() < rows) labels.resize(std::min(rows, labels.size() + run_length(generator)), pick(generator));
    return labels;
}

TEST(TopKLabels, OneRowPerLabelAsAFullScanKeepsTheFirstOfEach) {
    for (const std::size_t rows : {std::size_t{6}, std::size_t{1300}, std::size_t{4500}}) {
        const VfhSearch search = vfh_search(rows, 20, static_cast<std::uint32_t>(rows) + 7);
        for (const std::uint32_t label_count : {1u, 40u, 400u}) {
            const std::vector<std::uint32_t> labels = runs_of_labels(rows, label_count, label_count);
            for (const std::size_t k : {std::size_t{1}, std::size_t{5}, std::size_t{40}, std::size_t{300}})
                expect_same_as_full_scan(search.database.view(), search.queries.view(), k, inf, labels);
            expect_same_as_full_scan(search.database.view(), search.queries.view(), 5, 60.0f, labels);
        }
    }
}

TEST(TopKLabels, TiesBetweenRowsOfOneLabelKeepTheLowerIndex) {
    // Many rows at each distance, within a label and across the blocks' seam.
    const CountSearch search = small_counts(5990, 23);
    const HistogramMatrix& database = search.database;
    const HistogramMatrix& queries = search.queries;
    const std::vector<std::uint32_t> labels = runs_of_labels(database.rows(), 300, 5);
    for (const std::size_t k : {std::size_t{1}, std::size_t{5}, std::size_t{40}})
        expect_same_as_full_scan(database.view(), queries.view(), k, inf, labels);
    // Every row its own label is the plain search.
    std::vector<std::uint32_t> own(database.rows());
    std::iota(own.begin(), own.end(), 0u);
    EXPECT_EQ(top_k_batch(database.view(), queries.view(), 40, inf, own), top_k_batch(database.view(), queries.view(), 40));
    EXPECT_THROW(top_k_batch(database.view(), queries.view(), 5, inf, std::span(own).first(10)), std::invalid_argument);
}

TEST(TopKBound, UncheckedNegativeBinsAreNeverSkipped) {
    // Row 1 has a negative bin: the group bound does not hold for it, yet its FLANN-style distance
    // (bins with a sum <= 0 skipped) is the smallest. Row 2 has a NaN bin (skipped in the distance).
    constexpr std::size_t dimension = 16;
    alignas(64) std::array<float, 4 * 16> buffer{};
    for (std::size_t bin = 0; bin < dimension; ++bin) {
        buffer[bin] = 9.0f;            // far from the query
        buffer[16 + bin] = 1.0f;       // equal to the query but for bin 0
        buffer[32 + bin] = 2.0f;
        buffer[48 + bin] = 5.0f;
    }
    buffer[16] = -50.0f;  // sum with the query's 1: <= 0, so skipped: distance 0
    buffer[32] = nan;
    const HistogramMatrixView database{buffer.data(), 4, dimension, 16};
    const std::vector<float> query(dimension, 1.0f);
    const auto matches = top_k(database, query, 2);
    ASSERT_EQ(matches.size(), 2u);
    EXPECT_EQ(matches[0], (Match{1, 0.0f}));
    EXPECT_EQ(matches[1].index, 2u);
    EXPECT_EQ(matches, full_scan(database, query, 2));
}

}  // namespace
}  // namespace vpod
