// ESF: a distribution over the 640 bins, repeatable for a seed, blind to where the cloud is and
// how large, telling shapes apart by more than its sampling noise; its blocks behave as their
// names say (a filled plane is all "in", two far blobs mostly "out"); degenerate clouds and bad
// arguments.
#include "vpod/kernels/esf.hpp"
#include "vpod/kernels/histogram_search.hpp"

#include "../support/box_surface.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr std::size_t kBlock = 64;

float distance(const EsfHistogram& a, const EsfHistogram& b) { return chi_squared_distance(a, b); }

float block_mass(const EsfHistogram& h, std::size_t block) {
    return std::accumulate(h.begin() + static_cast<std::ptrdiff_t>(block * kBlock),
                           h.begin() + static_cast<std::ptrdiff_t>((block + 1) * kBlock), 0.0f);
}

/// A noisy sphere of radius 0.3 m (points on its surface only).
Points sphere(int count, std::uint32_t seed) {
    std::mt19937 random(seed);
    std::normal_distribution<float> gaussian(0.0f, 1.0f);
    Points points(3, count);
    for (int i = 0; i < count; ++i) {
        Eigen::Vector3f d(gaussian(random), gaussian(random), gaussian(random));
        points.col(i) = 0.3f * d.normalized();
    }
    return points;
}

/// A filled square of side 0.5 m on a 1 cm grid in the z = 0 plane.
Points filled_square() {
    Points points(3, 51 * 51);
    for (int i = 0; i < 51; ++i)
        for (int j = 0; j < 51; ++j) points.col(i * 51 + j) = Eigen::Vector3f(0.01f * static_cast<float>(i), 0.01f * static_cast<float>(j), 0.0f);
    return points;
}

const Points& box() {
    static const Points points = test::box_surface({0, 0, 0}, {0.4f, 0.5f, 0.8f});
    return points;
}

TEST(Esf, IsADistributionOverItsBins) {
    const std::optional<EsfHistogram> h = compute_esf(box());
    ASSERT_TRUE(h);
    for (float bin : *h) {
        EXPECT_TRUE(std::isfinite(bin));
        EXPECT_GE(bin, 0.0f);
    }
    EXPECT_NEAR(std::accumulate(h->begin(), h->end(), 0.0), 1.0, 1e-5);
    // A3, D3 and D2 (three blocks each) and the ratios (one): every function has mass.
    for (std::size_t first : {0u, 3u, 6u})
        EXPECT_GT(block_mass(*h, first) + block_mass(*h, first + 1) + block_mass(*h, first + 2), 0.0f) << first;
    EXPECT_GT(block_mass(*h, 9), 0.0f);
}

TEST(Esf, RepeatsForASeedAndVariesOnlyByNoiseAcrossSeeds) {
    EsfParams other;
    other.seed = 12345;
    const EsfHistogram a = *compute_esf(box());
    EXPECT_EQ(a, *compute_esf(box()));
    const EsfHistogram b = *compute_esf(box(), other);
    EXPECT_NE(a, b);
    const float noise = distance(a, b);
    const float between = distance(a, *compute_esf(sphere(8000, 3)));
    EXPECT_LT(noise, 0.05f);
    EXPECT_GT(between, 10 * noise) << "a box and a sphere must differ by far more than sampling noise";
}

TEST(Esf, IgnoresPositionAndSize) {
    const EsfHistogram h = *compute_esf(box());
    // Doubling is exact in binary floating point, so every scaled coordinate is the same.
    EXPECT_EQ(h, *compute_esf(Points(2.0f * box())));
    const Points moved = box().colwise() + Eigen::Vector3f(3.7f, -12.1f, 0.9f);
    EXPECT_LT(distance(h, *compute_esf(moved)), 0.01f);
}

TEST(Esf, SkipsNonFiniteColumnsAndReadsTheListedOnes) {
    const Points& points = box();
    Points with_nan(3, 2 * points.cols());
    Indices odd;
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        with_nan.col(2 * i) = Eigen::Vector3f(kNaN, 0, 0);
        with_nan.col(2 * i + 1) = points.col(i);
        odd.push_back(static_cast<std::uint32_t>(2 * i + 1));
    }
    const EsfHistogram h = *compute_esf(points);
    EXPECT_EQ(h, *compute_esf(with_nan));
    EXPECT_EQ(h, *compute_esf(with_nan, odd));
    EXPECT_THROW(compute_esf(points, Indices{0, static_cast<std::uint32_t>(points.cols())}), std::out_of_range);
}

TEST(Esf, BlocksSayWhetherLinesRunInsideTheShape) {
    // Every line between two points of a filled square runs through occupied cells.
    const EsfHistogram plane = *compute_esf(filled_square());
    EXPECT_GT(block_mass(plane, 0), 0.99f * (block_mass(plane, 0) + block_mass(plane, 1) + block_mass(plane, 2)));
    EXPECT_EQ(block_mass(plane, 7), 0.0f);  // D2 out

    // Two small blobs 2 m apart: lines between them cross empty space.
    Points blobs(3, 2000);
    blobs << sphere(1000, 5).array() * 0.1f, (sphere(1000, 6).array() * 0.1f).colwise() + Eigen::Array3f(2, 0, 0);
    const EsfHistogram apart = *compute_esf(blobs);
    EXPECT_GT(block_mass(apart, 7), 0.3f * (block_mass(apart, 6) + block_mass(apart, 7) + block_mass(apart, 8)));
}

TEST(Esf, RefusesDegenerateClouds) {
    EXPECT_FALSE(compute_esf(Points(3, 0)));
    EXPECT_FALSE(compute_esf(Points(Points::Random(3, 2))));
    EXPECT_FALSE(compute_esf(Points(Points::Ones(3, 500))));  // one point, many times
    Points two_places(3, 500);
    for (int i = 0; i < 500; ++i) two_places.col(i) = Eigen::Vector3f(static_cast<float>(i % 2), 0.0f, 0.0f);
    EXPECT_FALSE(compute_esf(two_places));  // every triple repeats a place: no triangle at all
    Points nan_only(3, 10);
    nan_only.setConstant(kNaN);
    EXPECT_FALSE(compute_esf(nan_only));
}

TEST(Esf, ATightBudgetKeepsTheTriplesItFound) {
    EsfParams params;
    params.samples = 50;
    params.attempts_per_sample = 1;
    // Four points: most draws repeat a point, so fewer than 50 triples are found in 50 draws.
    Points four(3, 4);
    four << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
    const std::optional<EsfHistogram> h = compute_esf(Points(0.3f * four), params);
    ASSERT_TRUE(h);
    EXPECT_NEAR(std::accumulate(h->begin(), h->end(), 0.0), 1.0, 1e-5);
}

TEST(Esf, RefusesBadParameters) {
    EsfParams no_samples;
    no_samples.samples = 0;
    EXPECT_THROW(compute_esf(box(), no_samples), std::invalid_argument);
    EsfParams no_attempts;
    no_attempts.attempts_per_sample = 0;
    EXPECT_THROW(compute_esf(box(), no_attempts), std::invalid_argument);
}

}  // namespace
}  // namespace vpod
