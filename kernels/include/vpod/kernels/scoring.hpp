#pragma once
// Verification scores (paper IV-E, V-B). A point "has a match" when a point of the other set
// lies within the radius r: squared distance <= r² in float, the boundary included.
//  - one-way: the fraction of the visible model points with a world point within r;
//  - two-way: the fraction of the cluster's points with a visible model point within r, which
//    stops a small model from scoring well inside a wall;
//  - evidence: a fraction over fewer than a minimum count of points is reported as 0.
// One-way queries a RadiusGrid of the world, built once per scan; two-way queries one of the
// visible model points near the cluster (within r of its bounding box), built per call, with
// each of the cluster's points.

#include "vpod/kernels/types.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

namespace vpod {

/// A voxel hash of points with cell edge 2r: the ball of radius r around any query meets at
/// most 2 x 2 x 2 cells, and the query's own cell (looked at first) usually holds a match.
/// The points are copied, in cell order. Const members are thread-safe. Move-only.
class RadiusGrid {
public:
    /// Indexes the finite columns of `points` (with `subset`, only those columns). Throws
    /// std::invalid_argument for a radius <= 0 or not finite, an index out of range, or a
    /// cloud wider than 2^21 cells along an axis.
    RadiusGrid(const Points& points, float radius, const Indices* subset = nullptr);
    ~RadiusGrid();
    RadiusGrid(RadiusGrid&&) noexcept;
    RadiusGrid& operator=(RadiusGrid&&) noexcept;

    float radius() const noexcept;
    /// Finite points indexed.
    std::size_t size() const noexcept;
    /// Whether an indexed point lies within radius of `query` (false for a non-finite query).
    bool any_within(const Eigen::Vector3f& query) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// How many points median_spacing measures at most.
inline constexpr std::size_t kSpacingSamples = 1024;

/// How far apart a cloud's points lie: the median, over its finite points (with `subset`, those
/// columns alone; every n-th, in that order, when there are more than kSpacingSamples), of the
/// distance to the nearest other one (0 for fewer than two). A scan's clusters show their
/// sensor's sampling at their range: about 1 cm for a dense laser on a 1 cm voxel grid, 4-5 cm
/// for a 1 deg laser 2-3 m away. Parallel; the same value on any thread count. Throws
/// std::invalid_argument for a subset index out of range.
float median_spacing(const Points& points, const Indices* subset = nullptr);

/// matched of total points, with the minimum-evidence rule.
struct MatchCount {
    std::uint32_t matched = 0;
    std::uint32_t total = 0;
    /// matched / total, or 0 when total < min_evidence (and when total == 0).
    double fraction(std::uint32_t min_evidence = 1) const {
        return total == 0 || total < min_evidence ? 0.0 : static_cast<double>(matched) / total;
    }
};

/// One-way score: of the model columns with visible[i] != 0 (all finite columns when visible
/// is empty), those with a world point within world.radius(). Throws std::invalid_argument
/// when visible is neither empty nor model.cols() long. Parallel; exact counts on any threads.
MatchCount score_one_way(const RadiusGrid& world, const Points& model, std::span<const std::uint8_t> visible = {});

/// Two-way score: of the finite columns of `cluster`, those with a visible model point within
/// `radius`. Same visible rule and errors as score_one_way, and std::invalid_argument for a
/// radius <= 0 or not finite.
MatchCount score_two_way(const Points& cluster, float radius, const Points& model,
                         std::span<const std::uint8_t> visible = {});

}  // namespace vpod
