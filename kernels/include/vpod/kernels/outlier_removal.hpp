#pragma once
// Outlier removal (paper IV-B: drop points "not near any surface", the strays a laser scanner
// leaves on occlusion boundaries), with PCL 1.13's semantics. Both return the indices of the
// kept points in ascending (input) order. Non-finite points are never kept (PCL's
// StatisticalOutlierRemoval would keep NaN points; vpod does not pass them on).

#include "vpod/kernels/types.hpp"

#include <cstdint>

namespace vpod {

/// pcl::StatisticalOutlierRemoval: d(p) = mean distance from p to its mean_k nearest valid
/// neighbours (p itself excluded); with m and s the mean and the sample standard deviation of d
/// over the valid points, p is an outlier iff d(p) > m + std_multiplier * s (strict).
/// The largest StatisticalOutlierParams::mean_k: every point's search costs k, so a larger k
/// (PCL accepts any) makes the filter quadratic rather than more useful.
inline constexpr std::uint32_t kMaxMeanK = 1000;

struct StatisticalOutlierParams {
    /// Neighbours per point; must be in [1, kMaxMeanK]. With fewer valid points, each uses all
    /// the others.
    std::uint32_t mean_k = 50;
    /// The multiplier of s (PCL's setStddevMulThresh); may be negative.
    double std_multiplier = 1.0;
};

/// pcl::RadiusOutlierRemoval on a non-dense cloud: p is kept iff at least min_neighbors other
/// valid points lie strictly closer than radius (squared distances compared in float).
struct RadiusOutlierParams {
    /// Neighbourhood radius in metres; must be > 0.
    float radius = 0.05f;
    /// Neighbours needed besides the point itself (PCL's setMinNeighborsInRadius). More than
    /// the cloud's other valid points keeps nothing.
    std::uint32_t min_neighbors = 2;
};

/// Kept indices. Fewer than two valid points: all valid points are kept (no statistics).
/// Throws std::invalid_argument for mean_k outside [1, kMaxMeanK] or a non-finite
/// std_multiplier. Exact duplicate points are searched once, so both filters stay near-linear
/// however many copies of a point a cloud holds.
Indices statistical_outlier_removal(const Points& points, const StatisticalOutlierParams& params = {});

/// Kept indices. Throws std::invalid_argument for radius <= 0 or not finite.
Indices radius_outlier_removal(const Points& points, const RadiusOutlierParams& params = {});

}  // namespace vpod
