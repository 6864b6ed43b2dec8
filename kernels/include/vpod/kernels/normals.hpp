#pragma once
// Surface normals and curvature by PCA of each point's neighbourhood, computed the way PCL 1.13's
// pcl::NormalEstimation does (single-pass shifted float covariance, PCL's analytic eigen33 in
// float, orientation towards a viewpoint), so that results agree with PCL to float precision.

#include "vpod/kernels/types.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vpod {

/// The largest NormalParams::k: every query costs k, so a larger k (PCL accepts any) makes
/// the estimate quadratic rather than smoother.
inline constexpr std::size_t kMaxNormalNeighbors = 1000;

/// How each point's neighbourhood is chosen and where the sensor was.
struct NormalParams {
    /// k nearest neighbours, the query point itself included (PCL's k-search), at most
    /// kMaxNormalNeighbors. When k > 0 it wins and `radius` is ignored; k = 0 selects the
    /// radius search.
    std::size_t k = 0;
    /// Every point closer than `radius` (strictly, like PCL), the query included. Used when
    /// k == 0 and must then be > 0.
    float radius = 0.03f;
    /// Normals are flipped to face this point: n is negated iff (viewpoint - p) . n < 0. In a
    /// braced initialiser write Eigen::Vector3f::Zero(), not {}: Eigen leaves {} uninitialised.
    Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();
};

/// One entry per queried point, in query order.
struct SurfaceNormals {
    /// Unit normals, 3 x N; a zero column where `valid` is 0.
    Eigen::Matrix3Xf normals;
    /// Surface variation lambda0 / (lambda0 + lambda1 + lambda2), in [0, 1/3]; 0 where invalid.
    std::vector<float> curvature;
    /// 1 for an estimated normal; 0 for a NaN point or one with fewer than 3 neighbours.
    std::vector<std::uint8_t> valid;

    std::size_t size() const noexcept { return valid.size(); }
};

/// Normals of every column of `points`, neighbours taken among all valid points. Exact
/// duplicate points are searched once: a radius neighbourhood counts a point's copies in its
/// covariance sums as a weight (not copy by copy, so their float sums may differ from PCL's in
/// the last bits), and the work stays near-linear however many copies there are.
/// Throws std::invalid_argument for k > kMaxNormalNeighbors, k == 0 with radius <= 0 or not
/// finite, or a non-finite viewpoint.
SurfaceNormals estimate_normals(const Points& points, const NormalParams& params = {});

/// Normals of the columns listed in `subset` (e.g. one cluster), neighbours taken only among
/// those same points; entry i belongs to points.col(subset[i]). Same errors as above, and
/// std::out_of_range for an index past the last column.
SurfaceNormals estimate_cluster_normals(const Points& points, const Indices& subset,
                                        const NormalParams& params = {});

}  // namespace vpod
