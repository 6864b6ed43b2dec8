// PCA normals. The arithmetic follows PCL 1.13 step by step (pcl::computeMeanAndCovarianceMatrix,
// pcl::eigen33, pcl::solvePlaneParameters, pcl::flipNormalTowardsViewpoint): the same float
// operations in the same order, so that a neighbourhood listed in the same order gives the same
// bits as PCL and any other order differs only in the last bits of the covariance sums.

#include "vpod/kernels/normals.hpp"

#include "duplicates.hpp"
#include "point_kd_tree.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace vpod {
namespace {

using detail::Neighbor;

/// The smallest eigenpair of a symmetric 3x3 matrix.
struct SmallestEigen {
    float value;
    Eigen::Vector3f vector;
};

/// Roots of x^2 - b x + c = 0 plus the root 0, for a matrix with a (numerically) zero
/// determinant. The discriminant is formed in double, as PCL's `4.0 * c` makes it.
void quadratic_roots(float b, float c, Eigen::Vector3f& roots) {
    roots(0) = 0.0f;
    float discriminant = static_cast<float>(static_cast<double>(b * b) - 4.0 * static_cast<double>(c));
    if (discriminant < 0.0f) discriminant = 0.0f;
    const float root = std::sqrt(discriminant);
    roots(2) = 0.5f * (b + root);
    roots(1) = 0.5f * (b - root);
}

/// Eigenvalues of a symmetric matrix with entries in [-1, 1] from the closed-form solution of
/// its characteristic cubic, ascending (PCL's computeRoots).
Eigen::Vector3f characteristic_roots(const Eigen::Matrix3f& m) {
    const float c0 = m(0, 0) * m(1, 1) * m(2, 2) + 2.0f * m(0, 1) * m(0, 2) * m(1, 2) -
                     m(0, 0) * m(1, 2) * m(1, 2) - m(1, 1) * m(0, 2) * m(0, 2) - m(2, 2) * m(0, 1) * m(0, 1);
    const float c1 = m(0, 0) * m(1, 1) - m(0, 1) * m(0, 1) + m(0, 0) * m(2, 2) - m(0, 2) * m(0, 2) +
                     m(1, 1) * m(2, 2) - m(1, 2) * m(1, 2);
    const float c2 = m(0, 0) + m(1, 1) + m(2, 2);

    Eigen::Vector3f roots;
    if (std::abs(c0) < std::numeric_limits<float>::epsilon()) {
        quadratic_roots(c2, c1, roots);
        return roots;
    }
    const float inv3 = static_cast<float>(1.0 / 3.0);
    const float sqrt3 = std::sqrt(3.0f);
    const float c2_over_3 = c2 * inv3;
    float a_over_3 = (c1 - c2 * c2_over_3) * inv3;
    if (a_over_3 > 0.0f) a_over_3 = 0.0f;
    const float half_b = 0.5f * (c0 + c2_over_3 * (2.0f * c2_over_3 * c2_over_3 - c1));
    float q = half_b * half_b + a_over_3 * a_over_3 * a_over_3;
    if (q > 0.0f) q = 0.0f;

    const float rho = std::sqrt(-a_over_3);
    const float theta = std::atan2(std::sqrt(-q), half_b) * inv3;
    const float cos_theta = std::cos(theta);
    const float sin_theta = std::sin(theta);
    roots(0) = c2_over_3 + 2.0f * rho * cos_theta;
    roots(1) = c2_over_3 - rho * (cos_theta + sqrt3 * sin_theta);
    roots(2) = c2_over_3 - rho * (cos_theta - sqrt3 * sin_theta);

    // The swaps on >= (not >) are PCL's; they decide which of two equal roots ends up first.
    if (roots(0) >= roots(1)) std::swap(roots(0), roots(1));
    if (roots(1) >= roots(2)) {
        std::swap(roots(1), roots(2));
        if (roots(0) >= roots(1)) std::swap(roots(0), roots(1));
    }
    // A covariance matrix has no negative eigenvalue; rounding made one, so treat it as singular.
    if (roots(0) <= 0.0f) quadratic_roots(c2, c1, roots);
    return roots;
}

/// PCL's eigen33: scale into [-1, 1], solve the cubic, and take the longest cross product of
/// two rows of (A - lambda0 I) as the eigenvector.
SmallestEigen smallest_eigenpair(const Eigen::Matrix3f& covariance) {
    float scale = covariance.cwiseAbs().maxCoeff();
    if (scale <= std::numeric_limits<float>::min()) scale = 1.0f;
    Eigen::Matrix3f scaled = covariance / scale;
    const Eigen::Vector3f roots = characteristic_roots(scaled);
    scaled.diagonal().array() -= roots(0);

    Eigen::Matrix3f cross_products;
    cross_products << scaled.row(0).cross(scaled.row(1)), scaled.row(0).cross(scaled.row(2)),
        scaled.row(1).cross(scaled.row(2));
    Eigen::Index longest = 0;
    const float length = cross_products.rowwise().norm().maxCoeff(&longest);
    return {roots(0) * scale, cross_products.row(longest).transpose() / length};
}

/// Covariance of the listed points, normalised by their count, accumulated in list order after
/// shifting by the first one (PCL's single-pass shifted estimate). weight(index) is how many
/// copies of the point the list entry stands for (1 but for collapsed duplicates: a float
/// product by 1 is exact, so that weight changes nothing on distinct points).
template <class Weight>
Eigen::Matrix3f shifted_covariance(const Points& points, const std::vector<Neighbor>& neighbours, const Weight& weight) {
    const Eigen::Vector3f shift = points.col(neighbours.front().index);
    std::array<float, 9> sums{};
    std::size_t total = 0;
    for (const Neighbor& neighbour : neighbours) {
        const float x = points(0, neighbour.index) - shift.x();
        const float y = points(1, neighbour.index) - shift.y();
        const float z = points(2, neighbour.index) - shift.z();
        const std::uint32_t copies = weight(neighbour.index);
        const auto w = static_cast<float>(copies);
        total += copies;
        sums[0] += w * (x * x);
        sums[1] += w * (x * y);
        sums[2] += w * (x * z);
        sums[3] += w * (y * y);
        sums[4] += w * (y * z);
        sums[5] += w * (z * z);
        sums[6] += w * x;
        sums[7] += w * y;
        sums[8] += w * z;
    }
    const auto count = static_cast<float>(total);
    for (float& sum : sums) sum /= count;
    Eigen::Matrix3f covariance;
    covariance(0, 0) = sums[0] - sums[6] * sums[6];
    covariance(1, 0) = sums[1] - sums[6] * sums[7];
    covariance(2, 0) = sums[2] - sums[6] * sums[8];
    covariance(1, 1) = sums[3] - sums[7] * sums[7];
    covariance(2, 1) = sums[4] - sums[7] * sums[8];
    covariance(2, 2) = sums[5] - sums[8] * sums[8];
    covariance(0, 1) = covariance(1, 0);
    covariance(0, 2) = covariance(2, 0);
    covariance(1, 2) = covariance(2, 1);
    return covariance;
}

struct Workspace {
    detail::SearchScratch scratch;
    std::vector<Neighbor> neighbours;
};

void check_params(const NormalParams& params) {
    if (params.k > kMaxNormalNeighbors)
        throw std::invalid_argument("normals: k must be at most " + std::to_string(kMaxNormalNeighbors) + " (got " +
                                    std::to_string(params.k) + ")");
    if (params.k == 0 && !(params.radius > 0.0f && std::isfinite(params.radius)))
        throw std::invalid_argument("normals: radius must be positive and finite when k is 0 (got " +
                                    std::to_string(params.radius) + ")");
    if (!params.viewpoint.allFinite()) throw std::invalid_argument("normals: the viewpoint must be finite");
}

/// Normals of the columns in `subset` (all columns when it is null), neighbours taken among the
/// same columns.
SurfaceNormals estimate(const Points& points, const Indices* subset, const NormalParams& params) {
    const std::size_t count = subset != nullptr ? subset->size() : static_cast<std::size_t>(points.cols());
    SurfaceNormals result;
    result.normals.setZero(3, static_cast<Eigen::Index>(count));
    result.curvature.assign(count, 0.0f);
    result.valid.assign(count, 0);
    if (count == 0) return result;
    const auto column_of = [&](std::size_t i) {
        return subset != nullptr ? (*subset)[i] : static_cast<std::uint32_t>(i);
    };

    // The entries with a finite point, and the copies of each coordinate the search needs: k
    // for the k nearest (ties go to the smaller column, so the copies beyond the k smallest are
    // never chosen), one for a radius search, whose neighbours then count with their copies.
    std::vector<std::uint32_t> columns;
    std::vector<std::uint32_t> entries;
    for (std::size_t i = 0; i < count; ++i)
        if (points.col(column_of(i)).allFinite()) {
            columns.push_back(column_of(i));
            entries.push_back(static_cast<std::uint32_t>(i));
        }
    const detail::DuplicateCopies copies = detail::cap_duplicates(points, columns, params.k > 0 ? params.k : 1);
    const bool collapsed = !copies.left_out.empty();
    Indices searched;
    std::vector<std::uint32_t> copies_of_column;
    if (collapsed) {
        for (const std::uint32_t position : copies.kept) searched.push_back(columns[position]);
        if (params.k == 0) {
            copies_of_column.assign(static_cast<std::size_t>(points.cols()), 1);
            for (std::size_t j = 0; j < copies.kept.size(); ++j) copies_of_column[searched[j]] = copies.copies[j];
        }
    }
    const detail::PointKdTree tree(points, collapsed ? &searched : subset);
    const std::size_t k = std::min(params.k, tree.size());
    tbb::enumerable_thread_specific<Workspace> workspaces;
    const std::size_t queries = collapsed ? copies.kept.size() : count;
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, queries, 256), [&](const tbb::blocked_range<std::size_t>& range) {
            Workspace& workspace = workspaces.local();
            for (std::size_t q = range.begin(); q != range.end(); ++q) {
                const std::size_t i = collapsed ? entries[copies.kept[q]] : q;
                const Eigen::Vector3f point = points.col(column_of(i));
                if (!point.allFinite()) continue;
                if (k > 0)
                    tree.nearest(point, k, workspace.neighbours, workspace.scratch);
                else
                    // Tree order is fixed by the tree alone, so skipping the sort keeps results
                    // independent of the thread count.
                    tree.within(point, params.radius, workspace.neighbours, workspace.scratch, false);
                Eigen::Matrix3f covariance;
                if (copies_of_column.empty()) {
                    if (workspace.neighbours.size() < 3) continue;
                    covariance = shifted_covariance(points, workspace.neighbours, [](std::uint32_t) { return 1u; });
                } else {
                    std::size_t total = 0;
                    for (const Neighbor& neighbour : workspace.neighbours) total += copies_of_column[neighbour.index];
                    if (total < 3) continue;
                    covariance = shifted_covariance(points, workspace.neighbours,
                                                    [&](std::uint32_t index) { return copies_of_column[index]; });
                }
                const SmallestEigen eigen = smallest_eigenpair(covariance);
                // Coincident or collinear neighbourhoods leave no plane: PCL reports NaN, we invalid.
                if (!eigen.vector.allFinite()) continue;

                Eigen::Vector3f normal = eigen.vector;
                const float to_viewpoint_x = params.viewpoint.x() - point.x();
                const float to_viewpoint_y = params.viewpoint.y() - point.y();
                const float to_viewpoint_z = params.viewpoint.z() - point.z();
                if (to_viewpoint_x * normal.x() + to_viewpoint_y * normal.y() + to_viewpoint_z * normal.z() <
                    0.0f)
                    normal = -normal;

                const float trace = covariance(0, 0) + covariance(1, 1) + covariance(2, 2);
                result.normals.col(static_cast<Eigen::Index>(i)) = normal;
                result.curvature[i] = trace != 0.0f ? std::abs(eigen.value / trace) : 0.0f;
                result.valid[i] = 1;
            }
        });
    // A copy's neighbourhood is its leader's: the same coordinates query the same tree.
    for (const auto& [position, leader] : copies.left_out) {
        const std::size_t i = entries[position], from = entries[leader];
        result.normals.col(static_cast<Eigen::Index>(i)) = result.normals.col(static_cast<Eigen::Index>(from));
        result.curvature[i] = result.curvature[from];
        result.valid[i] = result.valid[from];
    }
    return result;
}

}  // namespace

SurfaceNormals estimate_normals(const Points& points, const NormalParams& params) {
    check_params(params);
    return estimate(points, nullptr, params);
}

SurfaceNormals estimate_cluster_normals(const Points& points, const Indices& subset,
                                        const NormalParams& params) {
    check_params(params);
    for (std::uint32_t index : subset)
        if (index >= points.cols())
            throw std::out_of_range("normals: subset index " + std::to_string(index) +
                                    " is past the last of " + std::to_string(points.cols()) + " points");
    return estimate(points, &subset, params);
}

}  // namespace vpod
