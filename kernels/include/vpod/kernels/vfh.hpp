#pragma once
// The Viewpoint Feature Histogram (Rusu et al. 2010) of a cluster, bin for bin as PCL 1.13's
// pcl::VFHEstimation computes it, PCL's quirks included (the computed centroid's w = 1 that
// shrinks the viewpoint cosines and the distance normaliser, f2/f3 only reaching bins 15-29 of
// their blocks, shape blocks summing to 100 M / (N - 1)).
//
// Layout (308 floats): 0-44 f1 (Darboux angle), 45-89 f2, 90-134 f3, 135-179 f4 (distance to
// the centroid; all zero unless fill_size_component), 180-307 viewpoint (sums to 100).
//
// Invalid entries are skipped: a point with a non-finite coordinate, or a normal that is
// non-finite or zero, takes no part, and the result equals PCL's on the remaining points. With
// fewer than 2 valid points the cluster is refused with std::invalid_argument ("VFH of an
// invalid cluster ..."); no NaN ever reaches the output.

#include "vpod/kernels/types.hpp"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace vpod {

constexpr std::size_t kVfhBins = 308;
using VfhHistogram = std::array<float, kVfhBins>;

/// pcl::VFHEstimation's switches, with its defaults.
struct VfhParams {
    /// The sensor position (setViewPoint; PCL does not take it from the cloud).
    Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();
    /// Shape blocks in percent (100 / (N - 1) per pair) and viewpoint block summing to 100;
    /// otherwise raw counts.
    bool normalize_bins = true;
    /// Size block relative to the farthest point's distance, instead of 1 cm bins in metres.
    bool normalize_distances = false;
    /// Fill bins 135-179 (the size block); PCL leaves them zero by default.
    bool fill_size_component = false;
    /// Use this centroid instead of the points' mean (setCentroidToUse). Note that PCL treats
    /// a given centroid differently (w = 0), so even the exact mean changes blocks f4 and
    /// viewpoint.
    std::optional<Eigen::Vector3f> centroid;
    /// Use this centroid normal instead of the normals' mean (setNormalToUse); taken as is.
    std::optional<Eigen::Vector3f> centroid_normal;
};

/// VFH of all columns of `points` with their `normals` (3 x N, the same N).
/// Throws std::invalid_argument for mismatched sizes, a non-finite viewpoint, given centroid or
/// centroid normal, or fewer than 2 valid points.
VfhHistogram compute_vfh(const Points& points, const Eigen::Matrix3Xf& normals, const VfhParams& params = {});

/// VFH of the columns listed in `cluster`, in that order. Also std::out_of_range for an index
/// past the last column.
VfhHistogram compute_vfh(const Points& points, const Eigen::Matrix3Xf& normals, const Indices& cluster,
                         const VfhParams& params = {});

/// VFHs of many clusters of one cloud, computed in parallel; entry i belongs to clusters[i].
/// Throws as compute_vfh does, naming the first invalid cluster, before computing anything.
std::vector<VfhHistogram> compute_vfhs(const Points& points, const Eigen::Matrix3Xf& normals,
                                       std::span<const Indices> clusters, const VfhParams& params = {});

}  // namespace vpod
