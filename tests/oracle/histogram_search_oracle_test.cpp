// Chi-squared top-k against the oracle PCL's VFH tutorial uses: FLANN's linear (brute-force)
// index with flann::ChiSquareDistance<float>, plus pcl::CS_Norm for single distances.
//
// FLANN adds the bins in order, vpod in eight interleaved partial sums, so distances agree to a
// relative 1e-5 (observed: about 1e-7) and the rankings agree except where two rows' FLANN
// distances are within that tolerance of each other (a near-tie, counted and bounded below).

#include "vpod/kernels/histogram_search.hpp"
#include "../support/vfh_like_histograms.hpp"

#include <flann/flann.hpp>
#include <gtest/gtest.h>
#include <pcl/common/norms.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <random>
#include <vector>

namespace vpod {
namespace {

using vpod::test::vfh_like;

constexpr std::size_t vfh_bins = 308;
constexpr double distance_tolerance = 1e-5;

HistogramMatrix uniform_histograms(std::size_t rows, std::uint32_t seed) {
    std::mt19937 generator(seed);
    std::uniform_real_distribution<float> bin(0.0f, 1.0f);
    HistogramMatrix matrix(vfh_bins);
    std::vector<float> histogram(vfh_bins);
    for (std::size_t r = 0; r < rows; ++r) {
        for (float& value : histogram)
            value = bin(generator);
        matrix.append(histogram);
    }
    return matrix;
}


// Queries are noisy copies of database rows, as a seen object's descriptor is of its model's.
void vfh_like_data(std::size_t rows, std::size_t query_count, std::uint32_t seed, HistogramMatrix& database,
                   HistogramMatrix& queries) {
    std::mt19937 generator(seed);
    for (std::size_t r = 0; r < rows; ++r)
        database.append(vfh_like(generator));
    std::uniform_int_distribution<std::size_t> pick(0, rows - 1);
    std::normal_distribution<float> noise(0.0f, 0.3f);
    for (std::size_t q = 0; q < query_count; ++q) {
        const auto source = database.row(pick(generator));
        std::vector<float> query(source.begin(), source.end());
        for (float& value : query)
            value = value > 0.0f ? std::max(0.0f, value + noise(generator)) : 0.0f;
        queries.append(query);
    }
}

struct Agreement {
    std::size_t near_ties = 0;
    double worst_relative_error = 0.0;
};

// FLANN reads the padded rows in place through its byte stride.
Agreement compare_with_flann(const HistogramMatrix& database, const HistogramMatrix& queries, std::size_t k) {
    flann::Matrix<float> rows(const_cast<float*>(database.data()), database.rows(), database.dimension(),
                              database.stride() * sizeof(float));
    flann::Matrix<float> query_rows(const_cast<float*>(queries.data()), queries.rows(), queries.dimension(),
                                    queries.stride() * sizeof(float));
    flann::Index<flann::ChiSquareDistance<float>> index(rows, flann::LinearIndexParams());
    index.buildIndex();
    std::vector<std::vector<std::size_t>> flann_indices;
    std::vector<std::vector<float>> flann_distances;
    index.knnSearch(query_rows, flann_indices, flann_distances, static_cast<int>(k), flann::SearchParams());

    const auto results = top_k_batch(database.view(), queries.view(), k);
    const flann::ChiSquareDistance<float> flann_distance;
    Agreement agreement;
    for (std::size_t q = 0; q < queries.rows(); ++q) {
        EXPECT_EQ(results[q].size(), flann_indices[q].size());
        for (std::size_t rank = 0; rank < std::min(results[q].size(), flann_indices[q].size()); ++rank) {
            const Match& match = results[q][rank];
            const double expected = flann_distances[q][rank];
            const double error = std::abs(match.distance - expected) / std::max(expected, 1e-30);
            agreement.worst_relative_error = std::max(agreement.worst_relative_error, error);
            EXPECT_LE(error, distance_tolerance) << "query " << q << " rank " << rank;
            if (match.index != flann_indices[q][rank]) {
                ++agreement.near_ties;
                const double ours_by_flann =
                    flann_distance(database.row(match.index).data(), queries.row(q).data(), vfh_bins);
                EXPECT_NEAR(ours_by_flann, expected, distance_tolerance * expected)
                    << "query " << q << " rank " << rank << ": row " << match.index << " vs FLANN's row "
                    << flann_indices[q][rank] << " is no near-tie";
            }
        }
    }
    return agreement;
}

void report(const char* data, const Agreement& agreement) {
    std::cout << data << ": " << agreement.near_ties << " near-tie swaps, worst relative distance error "
              << agreement.worst_relative_error << '\n';
}

TEST(HistogramSearchOracle, UniformHistogramsMatchFlannLinearSearch) {
    const HistogramMatrix database = uniform_histograms(1300, 1);
    const HistogramMatrix queries = uniform_histograms(50, 2);
    for (const std::size_t k : {std::size_t{5}, std::size_t{50}}) {
        const Agreement agreement = compare_with_flann(database, queries, k);
        report(k == 5 ? "uniform k=5" : "uniform k=50", agreement);
        EXPECT_LE(agreement.near_ties, 2u * k);
    }
}

TEST(HistogramSearchOracle, VfhLikeHistogramsMatchFlannLinearSearch) {
    HistogramMatrix database(vfh_bins);
    HistogramMatrix queries(vfh_bins);
    vfh_like_data(1300, 50, 3, database, queries);
    for (const std::size_t k : {std::size_t{6}, std::size_t{50}}) {
        const Agreement agreement = compare_with_flann(database, queries, k);
        report(k == 6 ? "VFH-like k=6" : "VFH-like k=50", agreement);
        EXPECT_LE(agreement.near_ties, k);
    }
}

TEST(HistogramSearchOracle, TiesComeOutByIndexAsInFlann) {
    HistogramMatrix database(vfh_bins);
    HistogramMatrix queries(vfh_bins);
    vfh_like_data(40, 3, 4, database, queries);
    HistogramMatrix repeated(vfh_bins);
    for (int copy = 0; copy < 30; ++copy)
        for (std::size_t r = 0; r < database.rows(); ++r)
            repeated.append(database.row(r));
    const Agreement agreement = compare_with_flann(repeated, queries, 25);
    EXPECT_EQ(agreement.near_ties, 0u);
}

TEST(HistogramSearchOracle, SingleDistancesMatchFlannAndPclCsNorm) {
    HistogramMatrix database(vfh_bins);
    HistogramMatrix queries(vfh_bins);
    vfh_like_data(200, 200, 5, database, queries);
    const flann::ChiSquareDistance<float> flann_distance;
    for (std::size_t r = 0; r < database.rows(); ++r) {
        const float* a = database.row(r).data();
        const float* b = queries.row(r).data();
        const double ours = chi_squared_distance(database.row(r), queries.row(r));
        const double flann_value = flann_distance(a, b, vfh_bins);
        const double pcl_value = pcl::CS_Norm(a, b, static_cast<int>(vfh_bins));
        EXPECT_NEAR(ours, flann_value, distance_tolerance * flann_value) << "row " << r;
        EXPECT_NEAR(ours, pcl_value, distance_tolerance * pcl_value) << "row " << r;
    }
}

TEST(HistogramSearchOracle, UncheckedBadBinsBehaveAsInFlann) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const std::vector<std::vector<float>> pairs_a{{-1, 2, 3}, {-3, 1, 0}, {nan, 1, 2}, {-1, -1, 4}};
    const std::vector<std::vector<float>> pairs_b{{1, 2, 1}, {1, 1, 0}, {1, nan, 2}, {3, -2, 4}};
    const flann::ChiSquareDistance<float> flann_distance;
    for (std::size_t i = 0; i < pairs_a.size(); ++i)
        EXPECT_EQ(chi_squared_distance(pairs_a[i], pairs_b[i]),
                  flann_distance(pairs_a[i].data(), pairs_b[i].data(), pairs_a[i].size()))
            << "pair " << i;
}

}  // namespace
}  // namespace vpod
