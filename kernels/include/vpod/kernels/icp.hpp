#pragma once
// Rigid ICP (paper IV-C): refines the centroid alignment of a partial model (source) onto its
// cluster (target). The target's nearest-neighbour index is built once per cluster and shared by
// every candidate aligned onto it, from any number of threads.
//
// Each iteration pairs every source point with its nearest target point closer than
// max_correspondence_distance and fits the motion to the pairs, sums in double: point to point,
// the closed-form fit (Kabsch / Umeyama without scale); point to plane, the linearised
// least-squares fit of the distances along the target's normals (PCL's
// TransformationEstimationPointToPlaneLLS, turned about the pairs' centroid rather than the
// origin). One ICP runs on one thread: the detector
// parallelises over candidates, so results never depend on the thread count.

#include "vpod/kernels/types.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <memory>
#include <span>

namespace vpod {

/// A k-d tree over the finite points of a cloud (a cluster), for ICP's correspondences. The
/// points are copied: the cloud need not outlive the index. Const members are thread-safe.
class PointIndex {
public:
    explicit PointIndex(const Points& points);
    /// With a normal per point (3 x points.cols(); a zero column: none), for point-to-plane ICP.
    /// Throws std::invalid_argument for another column count.
    PointIndex(const Points& points, const Eigen::Matrix3Xf& normals);
    ~PointIndex();
    PointIndex(PointIndex&&) noexcept;
    PointIndex& operator=(PointIndex&&) noexcept;

    /// Finite points indexed.
    std::size_t size() const noexcept;
    /// Whether it was built with normals.
    bool has_normals() const noexcept;

    /// One search result: the point's column in the indexed cloud (no_point when none was
    /// found), its squared distance to the query, its coordinates and its normal (zero when the
    /// index has none for it).
    static constexpr std::uint32_t no_point = std::numeric_limits<std::uint32_t>::max();
    struct Nearest {
        std::uint32_t index = no_point;
        float squared_distance = std::numeric_limits<float>::infinity();
        Eigen::Vector3f point = Eigen::Vector3f::Zero();
        Eigen::Vector3f normal = Eigen::Vector3f::Zero();
    };

    /// The nearest indexed point strictly closer than max_distance. The bound prunes the
    /// search from its start, so a small one is much cheaper than an unbounded search.
    Nearest nearest(const Eigen::Vector3f& query, float max_distance) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// The motions an update may make.
enum class IcpMotion {
    rigid,    ///< any rotation and translation (Kabsch)
    /// A turn about the vertical z axis and any translation: an upright source stays upright,
    /// as furniture on a level floor does, whatever the pairs of a partial view pull towards.
    upright,
    /// A turn about z and a horizontal shift: the source also keeps its height (furniture on the
    /// same floor as its model).
    planar,
};

/// "rigid", "upright", "planar".
const char* icp_motion_name(IcpMotion motion);

/// What an update minimises.
enum class IcpMetric {
    point_to_point,  ///< squared distances of the pairs
    /// Squared distances along the target point's normal, linearised in the rotation angles:
    /// a plane-shaped target lets the source slide along it instead of pinning each point to its
    /// pair, so a partial view settles in a few updates rather than creeping. A pair whose
    /// target point has no normal counts its point-to-point distance. Needs a PointIndex with
    /// normals.
    point_to_plane,
};

/// "point_to_point", "point_to_plane".
const char* icp_metric_name(IcpMetric metric);

struct IcpParams {
    /// Pairs farther apart than this (metres) are not correspondences; must be > 0. It must
    /// cover the centroid alignment's error, and it also bounds every search (hence the speed).
    float max_correspondence_distance = 0.10f;
    /// Rigid updates at most; 0 only evaluates the initial transform.
    std::uint32_t max_iterations = 50;
    /// Converged when one update moves by less than both epsilons (metres, degrees): 0.1 mm
    /// and 0.01 deg are far below what verification (2 cm radius, 3 cm gap) can tell apart.
    double translation_epsilon = 1e-4;
    double rotation_epsilon_deg = 1e-2;
    /// Source points used: a larger source is subsampled to at most this many by a fixed
    /// stride k = ceil(finite / max) (every k-th finite point, the same points every call).
    /// 1,000 points fix six degrees of freedom far beyond the scan's centimetre noise and keep
    /// a 10k-point model within a few milliseconds.
    std::uint32_t max_source_points = 1000;
    /// Coarse to fine: the first iterations use at most this many of those points (again a
    /// fixed stride), until an update moves less than 10 x the epsilons; the rest run on all
    /// of them to convergence. Most iterations close the initial gap, which a quarter of the
    /// points close as well. >= max_source_points turns the coarse phase off; must be >= 3.
    std::uint32_t coarse_source_points = 250;
    IcpMotion motion = IcpMotion::rigid;
    IcpMetric metric = IcpMetric::point_to_point;
    /// Point to plane only: each pair's point-to-point distance also counts, with this weight
    /// (>= 0; 0 is PCL's pure point-to-plane objective). Along the normals alone a partial view
    /// whose surfaces are mostly one plane (a table top, a seat) leaves the slide along it
    /// nearly free, and its least-squares step can throw the source out of reach of its pairs;
    /// a small weight holds those directions to the pairs and leaves the others to the planes.
    double point_to_point_weight = 0;
};

struct IcpResult {
    /// Maps source points onto the target (applied after `initial`, i.e. the full transform).
    Eigen::Matrix4f transform = Eigen::Matrix4f::Identity();
    /// Root mean square distance of the correspondences at `transform` (metres); NaN if none.
    float rms = std::numeric_limits<float>::quiet_NaN();
    /// Correspondences at `transform`, counted over the (subsampled) source points used.
    std::uint32_t correspondences = 0;
    std::uint32_t source_points_used = 0;
    std::uint32_t iterations = 0;
    /// Which of the starts was refined (0 with one initial transform).
    std::uint32_t start = 0;
    /// True when an update fell below both epsilons; false when max_iterations ran out or
    /// fewer than 3 correspondences were left (no update is possible from there).
    bool converged = false;
};

/// Aligns `source` (finite columns; NaN columns skipped) onto the indexed target, starting
/// from `initial` (e.g. the centroid translation). Throws std::invalid_argument for a
/// non-positive or non-finite correspondence distance or epsilon, max_source_points or
/// coarse_source_points < 3, a non-finite or non-rigid `initial` (last row not 0 0 0 1), a
/// negative or non-finite point_to_point_weight, or point_to_plane with a target built without
/// normals.
IcpResult align_icp(const Points& source, const PointIndex& target, const Eigen::Matrix4f& initial = Eigen::Matrix4f::Identity(),
                    const IcpParams& params = {});

/// The same from several starts (e.g. a model turned about its vertical): each runs the coarse
/// phase, and the one that ends it with the most correspondences (then the smallest squared
/// error, then the earlier) is refined; without a coarse phase (coarse_source_points >=
/// max_source_points or a small source) each runs to the end and the best is kept. One start
/// gives align_icp's result. Throws as align_icp does, and for no start.
IcpResult align_icp(const Points& source, const PointIndex& target, std::span<const Eigen::Matrix4f> starts,
                    const IcpParams& params = {});

/// Angle (degrees, 0..180) between the world's up axis z and the image of z under `rotation`:
/// how far an upright object is tipped. A yaw alone gives 0. The detector rejects large tilts.
double tilt_from_upright_deg(const Eigen::Matrix3f& rotation);

}  // namespace vpod
