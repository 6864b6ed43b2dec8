#pragma once
// Ground removal (paper IV-B: the sensor height is known, so points below a z level are
// discarded; the world frame is z up with the floor at z = 0), and, for a floor that is not
// level, a seeded RANSAC plane fit.

#include "vpod/kernels/types.hpp"

#include <Eigen/Core>

#include <cstdint>

namespace vpod {

/// Indices of the finite points with z >= min_z (a point exactly at min_z is kept; the CLI's
/// "--ground-z Z" removes z < Z), ascending. Throws std::invalid_argument for a min_z that is
/// not finite (NaN would remove every point).
Indices above_ground(const Points& points, float min_z);

struct GroundPlaneParams {
    /// A point is on the plane iff its distance to it is <= this (metres); must be > 0.
    float distance_threshold = 0.02f;
    /// Candidate planes tried, each through three points; must be >= 1.
    std::uint32_t iterations = 500;
    /// Candidates whose normal is further than this from the z axis are not floors (degrees,
    /// in [0, 90]).
    float max_tilt_deg = 15.0f;
    /// Seeds the sampling; the same seed gives the same plane on any thread count.
    std::uint64_t seed = 1;
};

struct GroundPlane {
    /// false when no candidate within the tilt limit was found (fewer than three valid points,
    /// or all samples degenerate or too steep); then off_plane holds every finite point.
    bool found = false;
    /// (a, b, c, d) with a unit normal pointing up (c > 0): a x + b y + c z + d = 0, fitted by
    /// least squares to the inliers of the best candidate.
    Eigen::Vector4f coefficients = Eigen::Vector4f(0.0f, 0.0f, 1.0f, 0.0f);
    /// Finite points whose distance to the plane exceeds distance_threshold, ascending.
    Indices off_plane;
    /// Number of finite points on the plane.
    std::size_t inlier_count = 0;
};

/// The dominant near-horizontal plane (the candidate with the most points on it; ties go to the
/// earlier candidate). Throws std::invalid_argument for bad parameters.
GroundPlane fit_ground_plane(const Points& points, const GroundPlaneParams& params = {});

}  // namespace vpod
