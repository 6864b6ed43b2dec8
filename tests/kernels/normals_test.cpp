// PCA normals: planes and spheres whose answer is known, PCL's orientation rule, the defined
// results for degenerate neighbourhoods, subsets, and the same bits for any thread count.
#include "vpod/kernels/normals.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// A square grid of side × side points in the plane z = height, 1 cm apart.
Points grid_plane(int side, float height = 0.0f) {
    Points points(3, side * side);
    for (int i = 0; i < side; ++i)
        for (int j = 0; j < side; ++j)
            points.col(i * side + j) = Eigen::Vector3f(0.01f * float(i), 0.01f * float(j), height);
    return points;
}

/// Points on the sphere of `radius` around the origin within 30 degrees of its north pole.
Points sphere_cap(int count, float radius, std::mt19937& random) {
    std::uniform_real_distribution<float> azimuth(0.0f, 6.2831853f);
    std::uniform_real_distribution<float> height(std::cos(0.5236f), 1.0f);
    Points points(3, count);
    for (int i = 0; i < count; ++i) {
        const float z = height(random);
        const float ring = std::sqrt(1.0f - z * z);
        const float a = azimuth(random);
        points.col(i) = radius * Eigen::Vector3f(ring * std::cos(a), ring * std::sin(a), z);
    }
    return points;
}

/// A gently curved, noisy surface z = f(x, y), 0.5 m square.
Points noisy_surface(int count, std::mt19937& random) {
    std::uniform_real_distribution<float> position(0.0f, 0.5f);
    std::normal_distribution<float> noise(0.0f, 0.001f);
    Points points(3, count);
    for (int i = 0; i < count; ++i) {
        const float x = position(random), y = position(random);
        points.col(i) = Eigen::Vector3f(x, y, 0.2f * x * x - 0.1f * y + noise(random));
    }
    return points;
}

void expect_no_nan(const SurfaceNormals& result) {
    EXPECT_FALSE(result.normals.hasNaN());
    for (float c : result.curvature) EXPECT_FALSE(std::isnan(c));
}

TEST(Normals, PlaneHasUnitNormalTowardsTheViewpointAndZeroCurvature) {
    const Points plane = grid_plane(20);
    for (const NormalParams& params : {NormalParams{0, 0.025f, Eigen::Vector3f(0, 0, 1)},
                                       NormalParams{10, 0.0f, Eigen::Vector3f(0.1f, 0.1f, 2)}}) {
        const SurfaceNormals result = estimate_normals(plane, params);
        ASSERT_EQ(result.size(), 400u);
        for (Eigen::Index i = 0; i < plane.cols(); ++i) {
            ASSERT_EQ(result.valid[i], 1) << i;
            EXPECT_NEAR(result.normals(0, i), 0.0f, 1e-6f);
            EXPECT_NEAR(result.normals(1, i), 0.0f, 1e-6f);
            EXPECT_FLOAT_EQ(result.normals(2, i), 1.0f);
            // An exactly flat patch has a zero determinant, hence PCL's exact 0.
            EXPECT_EQ(result.curvature[i], 0.0f);
        }
    }
}

TEST(Normals, FlipsTowardsAViewpointOnTheOtherSide) {
    const Points plane = grid_plane(10, 0.5f);
    const SurfaceNormals below = estimate_normals(plane, NormalParams{8, 0.0f, Eigen::Vector3f(0, 0, -1)});
    const SurfaceNormals above = estimate_normals(plane, NormalParams{8, 0.0f, Eigen::Vector3f(0, 0, 3)});
    for (Eigen::Index i = 0; i < plane.cols(); ++i) {
        EXPECT_FLOAT_EQ(below.normals(2, i), -1.0f);
        EXPECT_FLOAT_EQ(above.normals(2, i), 1.0f);
    }
}

TEST(Normals, SphereNormalsAreRadialAndCurved) {
    std::mt19937 random(3);
    const float radius = 0.1f;
    const Points cap = sphere_cap(3000, radius, random);
    // Viewpoint at the centre: normals point inwards.
    const SurfaceNormals result = estimate_normals(cap, NormalParams{0, 0.02f, Eigen::Vector3f::Zero()});
    std::size_t valid = 0;
    for (Eigen::Index i = 0; i < cap.cols(); ++i) {
        if (!result.valid[i]) continue;
        ++valid;
        // PCA tilts the normal towards the neighbourhood's centroid (one-sided at the rim):
        // at most about r / R * 0.42 = 0.085 rad.
        const Eigen::Vector3f inward = -cap.col(i).normalized();
        EXPECT_GT(result.normals.col(i).dot(inward), std::cos(0.1f)) << i;
        EXPECT_NEAR(result.normals.col(i).norm(), 1.0f, 1e-5f);
        EXPECT_GT(result.curvature[i], 0.0f);
        EXPECT_LT(result.curvature[i], 1.0f / 3.0f);
    }
    EXPECT_GT(valid, 2900u);
}

TEST(Normals, AgreesWithADoublePrecisionEigensolver) {
    std::mt19937 random(5);
    const Points surface = noisy_surface(5000, random);
    const NormalParams params{12, 0.0f, Eigen::Vector3f(0, 0, 5)};
    const SurfaceNormals result = estimate_normals(surface, params);
    // Reference: brute-force 12-NN, two-pass double covariance, Eigen's self-adjoint solver.
    for (Eigen::Index i = 0; i < surface.cols(); i += 97) {
        std::vector<std::pair<float, Eigen::Index>> by_distance;
        for (Eigen::Index j = 0; j < surface.cols(); ++j)
            by_distance.emplace_back((surface.col(j) - surface.col(i)).squaredNorm(), j);
        std::partial_sort(by_distance.begin(), by_distance.begin() + 12, by_distance.end());
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (int n = 0; n < 12; ++n) mean += surface.col(by_distance[n].second).cast<double>();
        mean /= 12.0;
        Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
        for (int n = 0; n < 12; ++n) {
            const Eigen::Vector3d d = surface.col(by_distance[n].second).cast<double>() - mean;
            covariance += d * d.transpose();
        }
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
        const Eigen::Vector3d expected = solver.eigenvectors().col(0);
        ASSERT_EQ(result.valid[i], 1);
        EXPECT_GT(std::abs(result.normals.col(i).cast<double>().dot(expected)), std::cos(2e-3)) << i;
        const double curvature = solver.eigenvalues()(0) / solver.eigenvalues().sum();
        EXPECT_NEAR(result.curvature[i], curvature, 1e-4 * std::max(curvature, 1e-2)) << i;
    }
}

TEST(Normals, KSearchCountsTheQueryPoint) {
    // Three points: with k = 3 each neighbourhood is the whole triangle (query included), so all
    // three get the triangle's normal; with k = 2 nobody has 3 neighbours.
    Points triangle(3, 3);
    triangle << 0, 1, 0, 0, 0, 1, 0, 0, 0;
    const SurfaceNormals three = estimate_normals(triangle, NormalParams{3, 0.0f, Eigen::Vector3f(0, 0, 1)});
    for (int i = 0; i < 3; ++i) {
        ASSERT_EQ(three.valid[i], 1);
        EXPECT_FLOAT_EQ(three.normals(2, i), 1.0f);
    }
    const SurfaceNormals two = estimate_normals(triangle, NormalParams{2, 0.0f, Eigen::Vector3f(0, 0, 1)});
    for (int i = 0; i < 3; ++i) EXPECT_EQ(two.valid[i], 0);
}

TEST(Normals, RadiusIsStrict) {
    // The corners of a unit square: at radius 1 nobody has a neighbour, just above it two each.
    Points square(3, 4);
    square << 0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0;
    EXPECT_EQ(estimate_normals(square, NormalParams{0, 1.0f, Eigen::Vector3f::Zero()}).valid,
              (std::vector<std::uint8_t>{0, 0, 0, 0}));
    const SurfaceNormals wider = estimate_normals(square, NormalParams{0, 1.01f, Eigen::Vector3f::Zero()});
    EXPECT_EQ(wider.valid, (std::vector<std::uint8_t>{1, 1, 1, 1}));
}

TEST(Normals, DegenerateInputsGiveInvalidZeroNormals) {
    EXPECT_EQ(estimate_normals(Points(3, 0)).size(), 0u);

    Points one(3, 1);
    one << 0, 0, 0;
    const SurfaceNormals single = estimate_normals(one, NormalParams{5, 0.0f, Eigen::Vector3f::Zero()});
    EXPECT_EQ(single.valid, std::vector<std::uint8_t>{0});

    const Points all_nan = Points::Constant(3, 50, kNaN);
    const SurfaceNormals nan_result = estimate_normals(all_nan);
    EXPECT_EQ(nan_result.valid, std::vector<std::uint8_t>(50, 0));
    EXPECT_TRUE(nan_result.normals.isZero(0.0f));
    expect_no_nan(nan_result);

    // Coincident and collinear neighbourhoods span no plane.
    const Points duplicates = Points::Constant(3, 20, 0.5f);
    Points collinear(3, 20);
    for (int i = 0; i < 20; ++i)
        collinear.col(i) = Eigen::Vector3f(0.001f * float(i), 0.002f * float(i), 0.0f);
    for (const Points* degenerate : {&duplicates, static_cast<const Points*>(&collinear)}) {
        const SurfaceNormals result =
            estimate_normals(*degenerate, NormalParams{6, 0.0f, Eigen::Vector3f::Zero()});
        EXPECT_EQ(result.valid, std::vector<std::uint8_t>(20, 0));
        EXPECT_TRUE(result.normals.isZero(0.0f));
        expect_no_nan(result);
    }

    // NaN points among good ones: only they are invalid, and they are nobody's neighbour.
    Points mixed = grid_plane(6);
    mixed.col(4).setConstant(kNaN);
    mixed.col(20).x() = kNaN;
    const SurfaceNormals result = estimate_normals(mixed, NormalParams{0, 0.015f, Eigen::Vector3f(0, 0, 1)});
    for (Eigen::Index i = 0; i < mixed.cols(); ++i)
        EXPECT_EQ(result.valid[i], (i == 4 || i == 20) ? 0 : 1) << i;
    expect_no_nan(result);
}

TEST(Normals, RefusesInvalidParameters) {
    const Points plane = grid_plane(4);
    EXPECT_THROW(estimate_normals(plane, NormalParams{0, 0.0f, Eigen::Vector3f::Zero()}),
                 std::invalid_argument);
    EXPECT_THROW(estimate_normals(plane, NormalParams{0, -1.0f, Eigen::Vector3f::Zero()}),
                 std::invalid_argument);
    EXPECT_THROW(estimate_normals(plane, NormalParams{0, kNaN, Eigen::Vector3f::Zero()}),
                 std::invalid_argument);
    EXPECT_THROW(estimate_normals(plane, NormalParams{5, 0.03f, Eigen::Vector3f(kNaN, 0, 0)}),
                 std::invalid_argument);
    EXPECT_THROW(
        estimate_cluster_normals(plane, Indices{0, 16}, NormalParams{5, 0.0f, Eigen::Vector3f::Zero()}),
        std::out_of_range);
    EXPECT_THROW(estimate_normals(plane, NormalParams{kMaxNormalNeighbors + 1, 0.03f, Eigen::Vector3f::Zero()}),
                 std::invalid_argument);
    EXPECT_THROW(estimate_normals(plane, NormalParams{0, std::numeric_limits<float>::infinity(), Eigen::Vector3f::Zero()}),
                 std::invalid_argument);
    EXPECT_NO_THROW(estimate_normals(plane, NormalParams{kMaxNormalNeighbors, 0.03f, Eigen::Vector3f::Zero()}));
    // k wins over the radius, so a k search ignores a meaningless radius.
    EXPECT_NO_THROW(estimate_normals(plane, NormalParams{5, -1.0f, Eigen::Vector3f::Zero()}));
}

TEST(Normals, SubsetUsesOnlyItsOwnPoints) {
    // A plane with a cloud of clutter just above it: the cluster's normals must ignore it.
    std::mt19937 random(9);
    std::uniform_real_distribution<float> coordinate(0.0f, 0.1f);
    Points scene(3, 100 + 300);
    scene.leftCols(100) = grid_plane(10);
    for (Eigen::Index i = 100; i < scene.cols(); ++i)
        scene.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), 0.2f * coordinate(random));
    Indices cluster;
    for (std::uint32_t i = 0; i < 100; ++i) cluster.push_back(99 - i);

    const NormalParams params{0, 0.025f, Eigen::Vector3f(0, 0, 1)};
    const SurfaceNormals of_subset = estimate_cluster_normals(scene, cluster, params);
    const SurfaceNormals of_copy = estimate_normals(select_points(scene, cluster), params);
    EXPECT_EQ(of_subset.normals, of_copy.normals);
    EXPECT_EQ(of_subset.curvature, of_copy.curvature);
    EXPECT_EQ(of_subset.valid, of_copy.valid);
    for (std::size_t i = 0; i < cluster.size(); ++i) EXPECT_FLOAT_EQ(of_subset.normals(2, i), 1.0f);

    // Without the subset the clutter tilts the plane's normals.
    const SurfaceNormals of_scene = estimate_normals(scene, params);
    int tilted = 0;
    for (Eigen::Index i = 0; i < 100; ++i) tilted += of_scene.normals(2, i) < 0.999f;
    EXPECT_GT(tilted, 10);
}

/// The normal and curvature of a neighbourhood (a list of columns, copies repeated) in double
/// precision: mean-centred covariance and Eigen's self-adjoint solver. False, checking nothing,
/// for a neighbourhood of two distinct points (its copies), which has no normal.
bool expect_reference_normal(const Points& points, const std::vector<Eigen::Index>& neighbourhood,
                             const SurfaceNormals& result, Eigen::Index i) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Eigen::Index j : neighbourhood) mean += points.col(j).cast<double>();
    mean /= static_cast<double>(neighbourhood.size());
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (const Eigen::Index j : neighbourhood) {
        const Eigen::Vector3d d = points.col(j).cast<double>() - mean;
        covariance += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
    if (solver.eigenvalues()(1) < 1e-9 * solver.eigenvalues()(2)) return false;
    EXPECT_EQ(result.valid[static_cast<std::size_t>(i)], 1) << i;
    EXPECT_GT(std::abs(result.normals.col(i).cast<double>().dot(solver.eigenvectors().col(0))), std::cos(2e-3)) << i;
    const double curvature = solver.eigenvalues()(0) / solver.eigenvalues().sum();
    EXPECT_NEAR(result.curvature[static_cast<std::size_t>(i)], curvature, 1e-4 * std::max(curvature, 1e-2)) << i;
    return true;
}

TEST(Normals, DuplicatePointsCountWithEveryCopy) {
    // A noisy surface, then 1 to 6 more copies of 300 of its points: a neighbourhood holds
    // every copy (the k nearest among ties by index, a radius search all of them).
    std::mt19937 random(21);
    const Points surface = noisy_surface(3000, random);
    std::vector<Eigen::Index> originals;
    std::vector<Eigen::Index> copied;
    for (Eigen::Index i = 0; i < 300; ++i)
        for (Eigen::Index c = 0; c <= i % 6; ++c) copied.push_back(i * 10);
    Points points(3, surface.cols() + static_cast<Eigen::Index>(copied.size()));
    points.leftCols(surface.cols()) = surface;
    for (std::size_t c = 0; c < copied.size(); ++c) points.col(surface.cols() + static_cast<Eigen::Index>(c)) = surface.col(copied[c]);

    const auto by_distance = [&](Eigen::Index i) {
        std::vector<std::pair<float, Eigen::Index>> all;
        for (Eigen::Index j = 0; j < points.cols(); ++j) all.emplace_back((points.col(j) - points.col(i)).squaredNorm(), j);
        std::sort(all.begin(), all.end());
        return all;
    };
    const NormalParams k_search{12, 0.0f, Eigen::Vector3f(0, 0, 5)};
    const NormalParams radius_search{0, 0.02f, Eigen::Vector3f(0, 0, 5)};
    const SurfaceNormals nearest = estimate_normals(points, k_search);
    const SurfaceNormals within = estimate_normals(points, radius_search);
    int checked = 0;
    for (Eigen::Index i = 0; i < points.cols(); i += (i < 3000 ? 10 : 7)) {
        const auto all = by_distance(i);
        std::vector<Eigen::Index> k_nearest, inside;
        for (std::size_t n = 0; n < 12; ++n) k_nearest.push_back(all[n].second);
        for (const auto& [squared, j] : all)
            if (squared < 0.02f * 0.02f) inside.push_back(j);
        checked += expect_reference_normal(points, k_nearest, nearest, i) ? 1 : 0;
        if (inside.size() >= 3) checked += expect_reference_normal(points, inside, within, i) ? 1 : 0;
    }
    EXPECT_GT(checked, 800);
    // A copy's normal is its original's, to the bit.
    for (std::size_t c = 0; c < copied.size(); ++c) {
        const Eigen::Index copy = surface.cols() + static_cast<Eigen::Index>(c);
        for (const SurfaceNormals* result : {&nearest, &within}) {
            EXPECT_EQ(result->normals.col(copy), result->normals.col(copied[c])) << copy;
            EXPECT_EQ(result->curvature[static_cast<std::size_t>(copy)], result->curvature[static_cast<std::size_t>(copied[c])]);
            EXPECT_EQ(result->valid[static_cast<std::size_t>(copy)], result->valid[static_cast<std::size_t>(copied[c])]);
        }
    }
}

TEST(Normals, ManyCopiesOfOnePointStayLinear) {
    // 200,000 "no return" points at the origin beside a plane: a radius search per copy would
    // list every copy, 4 * 10^10 neighbours in all.
    Points points = Points::Zero(3, 200000 + 400);
    points.rightCols(400) = grid_plane(20);
    points.rightCols(400).row(0).array() += 0.1f;
    for (const NormalParams& params : {NormalParams{10, 0.0f, Eigen::Vector3f(0, 0, 1)},
                                       NormalParams{0, 0.03f, Eigen::Vector3f(0, 0, 1)}}) {
        const SurfaceNormals result = estimate_normals(points, params);
        // The copies have no plane (a zero covariance); the plane has its normal.
        for (std::size_t i = 0; i < 200000; i += 997) EXPECT_EQ(result.valid[i], 0) << i;
        for (Eigen::Index i = 200000; i < points.cols(); ++i) {
            ASSERT_EQ(result.valid[static_cast<std::size_t>(i)], 1) << i;
            EXPECT_FLOAT_EQ(result.normals(2, i), 1.0f) << i;
        }
    }
}

TEST(Normals, SameBitsForOneAndTwoThreads) {
    std::mt19937 random(17);
    Points surface = noisy_surface(40000, random);
    surface.col(7).setConstant(kNaN);
    for (const NormalParams& params : {NormalParams{10, 0.0f, Eigen::Vector3f(0, 0, 2)},
                                       NormalParams{0, 0.01f, Eigen::Vector3f(0, 0, 2)}}) {
        SurfaceNormals one, two;
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
            one = estimate_normals(surface, params);
        }
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
            two = estimate_normals(surface, params);
        }
        EXPECT_EQ(one.normals, two.normals);
        EXPECT_EQ(one.curvature, two.curvature);
        EXPECT_EQ(one.valid, two.valid);
    }
}

}  // namespace
}  // namespace vpod
