#pragma once
// Occlusion of a mapped model by the world (paper IV-D). A model point p is hidden when some
// world point w lies inside the cone from the viewpoint v towards p (half-angle theta, the
// laser's angular error) at least min_gap nearer than p (the range noise):
//     angle(w - v, p - v) <= theta   and   |w - v| <= |p - v| - min_gap.
// The points of the cluster being explained are left out of the world first (a model must
// not hide itself), as the paper does.
//
// OcclusionScene is the fast form: an Embree BVH of the world points as discs facing the
// viewpoint, radius |w - v| tan(theta), so the cone test becomes one occlusion ray per model
// point (tfar = |p - v| - min_gap). Each cluster is its own instanced sub-scene, so excluding
// one costs an instance-mask test instead of a walk through its points (notes:
// embree-occlusion.md). Discs and cones differ at the cone's rim: the two forms agree on
// more than 99 % of points, the rest within ~0.2 % of theta or ~1 mm of the gap.
// visible_brute_force is the exact cone test, the oracle of the tests and benchmarks.

#include "vpod/kernels/types.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <memory>
#include <span>

namespace vpod {

struct OcclusionParams {
    /// Cone half-angle theta (degrees); must be in (0, 10]. 0.5 suits the simulated Hokuyo
    /// (0.25 deg steps, 0.25 deg beam divergence, encoder jitter).
    float cone_half_angle_deg = 0.5f;
    /// How much nearer than p an occluder must be (metres, >= 0): covers range noise (1 cm
    /// sigma) and centimetre pose errors of the candidate.
    float min_gap = 0.03f;
};

/// Largest |x|, |y| or |z| (metres) of the viewpoint, world points and model points. Embree
/// aborts on a ray from beyond ~1.8e18 m, and float geometry is far too coarse long before (a
/// ulp is 6 cm at 1e6 m), so coordinates are refused well inside both.
inline constexpr float max_occlusion_coordinate = 1e6f;

/// `excluded_cluster` value that leaves every world point in.
inline constexpr std::uint32_t no_cluster = std::numeric_limits<std::uint32_t>::max();

/// The world of one scan as seen from its viewpoint, built once per scan (and per params).
/// Const members are thread-safe. Move-only; no Embree type leaks out.
class OcclusionScene {
public:
    /// `world`: the scan (NaN columns skipped); `clusters`: disjoint index lists into it (the
    /// candidates' clusters; points in none always occlude). Throws std::invalid_argument for
    /// a non-finite viewpoint, a viewpoint or world point beyond max_occlusion_coordinate, bad
    /// params, an index out of range or in two clusters, more than 2^24 clusters;
    /// std::runtime_error if Embree fails.
    OcclusionScene(const Points& world, std::span<const Indices> clusters, const Eigen::Vector3f& viewpoint,
                   const OcclusionParams& params = {});
    ~OcclusionScene();
    OcclusionScene(OcclusionScene&&) noexcept;
    OcclusionScene& operator=(OcclusionScene&&) noexcept;

    /// visible_out[i] = 1 if model column i is visible, 0 if occluded, not finite or beyond
    /// max_occlusion_coordinate, with the points of every cluster in `excluded_clusters` left out
    /// (a candidate of two clusters verified as one object leaves both out). Parallel over
    /// blocks of rays; the same answer on any thread count. Model points in spatial order (e.g.
    /// as a voxel grid leaves them) trace about twice as fast. Throws std::invalid_argument when
    /// visible_out.size() != model.cols() or an excluded cluster does not exist.
    void visible(const Points& model, std::span<const std::uint32_t> excluded_clusters,
                 std::span<std::uint8_t> visible_out) const;
    /// The same with one cluster left out (no_cluster: none).
    void visible(const Points& model, std::uint32_t excluded_cluster, std::span<std::uint8_t> visible_out) const {
        visible(model, excluded_cluster == no_cluster ? std::span<const std::uint32_t>() : std::span(&excluded_cluster, 1),
                visible_out);
    }

    std::size_t cluster_count() const noexcept;
    const Eigen::Vector3f& viewpoint() const noexcept;
    const OcclusionParams& params() const noexcept;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// The exact cone test above, O(world x model); same arguments, checks and output as
/// OcclusionScene::visible. Parallel over model points, deterministic.
void visible_brute_force(const Points& world, std::span<const Indices> clusters, const Eigen::Vector3f& viewpoint,
                         const OcclusionParams& params, const Points& model,
                         std::span<const std::uint32_t> excluded_clusters, std::span<std::uint8_t> visible_out);
/// The same with one cluster left out (no_cluster: none).
inline void visible_brute_force(const Points& world, std::span<const Indices> clusters, const Eigen::Vector3f& viewpoint,
                                const OcclusionParams& params, const Points& model, std::uint32_t excluded_cluster,
                                std::span<std::uint8_t> visible_out) {
    visible_brute_force(world, clusters, viewpoint, params, model,
                        excluded_cluster == no_cluster ? std::span<const std::uint32_t>() : std::span(&excluded_cluster, 1),
                        visible_out);
}

}  // namespace vpod
