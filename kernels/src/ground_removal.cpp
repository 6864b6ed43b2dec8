#include "vpod/kernels/ground_removal.hpp"

#include <Eigen/Eigenvalues>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

// Candidates are scored on an evenly strided subset of this many points at most: enough to rank
// floors, and the final inliers are counted on every point.
constexpr std::size_t kScoringPoints = 20000;

bool is_valid(const Points& points, std::size_t i) { return points.col(static_cast<Eigen::Index>(i)).allFinite(); }

/// splitmix64: a counter-based generator, so that candidate t draws the same points whichever
/// thread evaluates it.
std::uint64_t mix(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

struct Plane {
    Eigen::Vector3d normal;  // unit, normal.z() >= 0
    double offset;           // normal . p + offset = 0

    double distance(const Eigen::Vector3f& p) const { return std::abs(normal.dot(p.cast<double>()) + offset); }
};

std::optional<Plane> plane_through(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                   double min_cos_tilt) {
    Eigen::Vector3d normal = (b - a).cross(c - a);
    const double norm = normal.norm();
    if (!(norm > 1e-12)) return std::nullopt;
    normal /= norm;
    if (normal.z() < 0.0) normal = -normal;
    if (normal.z() < min_cos_tilt) return std::nullopt;
    return Plane{normal, -normal.dot(a)};
}

std::size_t count_within(const Points& points, const Indices& subset, const Plane& plane, float threshold) {
    std::size_t count = 0;
    for (const std::uint32_t i : subset) count += plane.distance(points.col(i)) <= threshold ? 1 : 0;
    return count;
}

/// Least-squares plane through the given points (normal = least eigenvector of the covariance).
std::optional<Plane> fit_plane(const Points& points, const Indices& members) {
    if (members.size() < 3) return std::nullopt;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const std::uint32_t i : members) centroid += points.col(i).cast<double>();
    centroid /= static_cast<double>(members.size());
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (const std::uint32_t i : members) {
        const Eigen::Vector3d d = points.col(i).cast<double>() - centroid;
        covariance += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
    Eigen::Vector3d normal = solver.eigenvectors().col(0);
    if (!normal.allFinite()) return std::nullopt;
    if (normal.z() < 0.0) normal = -normal;
    return Plane{normal, -normal.dot(centroid)};
}

}  // namespace

Indices above_ground(const Points& points, float min_z) {
    if (!std::isfinite(min_z)) throw std::invalid_argument("above_ground: min_z must be finite, got " + std::to_string(min_z));
    Indices kept;
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (points.col(i).allFinite() && points(2, i) >= min_z) kept.push_back(static_cast<std::uint32_t>(i));
    return kept;
}

GroundPlane fit_ground_plane(const Points& points, const GroundPlaneParams& params) {
    if (!(params.distance_threshold > 0.0f) || !std::isfinite(params.distance_threshold))
        throw std::invalid_argument("fit_ground_plane: distance_threshold must be positive and finite");
    if (params.iterations == 0) throw std::invalid_argument("fit_ground_plane: iterations must be at least 1");
    if (!(params.max_tilt_deg >= 0.0f && params.max_tilt_deg <= 90.0f))
        throw std::invalid_argument("fit_ground_plane: max_tilt_deg must be in [0, 90]");

    Indices valid;
    for (std::size_t i = 0; i < static_cast<std::size_t>(points.cols()); ++i)
        if (is_valid(points, i)) valid.push_back(static_cast<std::uint32_t>(i));
    GroundPlane result;
    result.off_plane = valid;
    if (valid.size() < 3) return result;

    Indices scoring;
    const std::size_t stride = (valid.size() + kScoringPoints - 1) / kScoringPoints;
    for (std::size_t i = 0; i < valid.size(); i += stride) scoring.push_back(valid[i]);

    const double min_cos_tilt = std::cos(static_cast<double>(params.max_tilt_deg) * std::numbers::pi / 180.0);
    std::vector<std::optional<Plane>> candidates(params.iterations);
    std::vector<std::size_t> scores(params.iterations, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, params.iterations), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
            std::uint64_t state = mix(params.seed ^ mix(t));
            std::array<std::uint32_t, 3> sample{};
            for (std::uint32_t& s : sample) {
                state = mix(state);
                s = valid[state % valid.size()];
            }
            const auto point = [&](std::uint32_t i) { return Eigen::Vector3d(points.col(i).cast<double>()); };
            candidates[t] = plane_through(point(sample[0]), point(sample[1]), point(sample[2]), min_cos_tilt);
            if (candidates[t]) scores[t] = count_within(points, scoring, *candidates[t], params.distance_threshold);
        }
    });
    std::optional<std::size_t> best;
    for (std::size_t t = 0; t < candidates.size(); ++t)
        if (candidates[t] && (!best || scores[t] > scores[*best])) best = t;
    if (!best) return result;

    const auto split = [&](const Plane& plane, Indices& on, Indices& off) {
        on.clear();
        off.clear();
        for (const std::uint32_t i : valid) (plane.distance(points.col(i)) <= params.distance_threshold ? on : off).push_back(i);
    };
    Plane plane = *candidates[*best];
    Indices on, off;
    split(plane, on, off);
    if (const std::optional<Plane> refined = fit_plane(points, on)) {
        Indices refined_on, refined_off;
        split(*refined, refined_on, refined_off);
        if (refined_on.size() >= on.size()) {
            plane = *refined;
            on.swap(refined_on);
            off.swap(refined_off);
        }
    }
    result.found = true;
    result.coefficients = Eigen::Vector4d(plane.normal.x(), plane.normal.y(), plane.normal.z(), plane.offset).cast<float>();
    result.off_plane = std::move(off);
    result.inlier_count = on.size();
    return result;
}

}  // namespace vpod
