// VFH as pcl::VFHEstimation (features/impl/vfh.hpp) and pcl::computePairFeatures
// (features/src/pfh.cpp) compute it in PCL 1.13: per point the same float and double operations
// PCL's Eigen 4-vector code performs, in the same order, so that every bin index matches PCL's;
// they run on blocks of points at a time, which the compiler turns into SIMD.
//
// Parallelism without changing a bit: every contribution to a block is the same increment, so
// a bin's float value depends only on how many contributions it got. Points are binned in
// parallel into integer counts, and each count is then turned into PCL's value by the same
// repeated float additions PCL performs.

#include "vpod/kernels/vfh.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

constexpr int kShapeBins = 45;
constexpr int kViewpointBins = 128;
constexpr std::size_t kSizeBlock = 3 * kShapeBins;
constexpr std::size_t kViewpointBlock = 4 * kShapeBins;
constexpr std::size_t kGrainSize = 2048;

using BinCounts = std::array<std::uint32_t, kVfhBins>;

/// What every point of one cluster is compared with.
struct ClusterFrame {
    Eigen::Vector4f centroid;         // w = 1 when computed, 0 when given (PCL's quirk)
    Eigen::Vector4f centroid_normal;  // w = 0, not re-normalised
    Eigen::Vector4f view_direction;   // unit 4-vector from the centroid to the viewpoint
    double distance_normaliser = 1.0;
    bool fill_size_component = false;
    bool normalize_distances = false;
};

bool is_valid_entry(const Points& points, const Eigen::Matrix3Xf& normals, std::uint32_t index) {
    return points.col(index).allFinite() && normals.col(index).allFinite() &&
           !normals.col(index).isZero(0.0f);
}

Eigen::Vector4f as_point(const Points& points, std::uint32_t index) {
    return {points(0, index), points(1, index), points(2, index), 1.0f};
}

Eigen::Vector4f as_normal(const Eigen::Matrix3Xf& normals, std::uint32_t index) {
    return {normals(0, index), normals(1, index), normals(2, index), 0.0f};
}

/// Whether PCL swaps the pair's roles: acos(|cosine1|) > acos(|cosine2|), for the cosines the
/// quick test of `bin_block` could not decide (closer than 1e-6, or beyond 1 where acosf gives NaN
/// and PCL never swaps).
bool swaps_roles_exactly(float cosine1, float cosine2) {
    return std::acos(std::fabs(cosine1)) > std::acos(std::fabs(cosine2));
}

constexpr float kInverseTwoPi = 1.0f / (2.0f * static_cast<float>(std::numbers::pi));

/// floor(value) clamped to [0, last], as PCL's bins clamp; NaN gives 0, as PCL's int cast does on
/// x86. Truncation is floor on the non-negative values left after clamping, and unlike
/// std::floor (a libm call on baseline x86-64) it vectorises.
template <typename Real>
int clamped_floor(Real value, Real last) {
    return static_cast<int>(std::max(Real(0), std::min(value, last)));
}

/// PCL's bin of an angle in [-pi, pi], applied by PCL to the cosines f2, f3 as well.
int angle_bin(float value) {
    return clamped_floor(
        kShapeBins * ((static_cast<double>(value) + std::numbers::pi) * static_cast<double>(kInverseTwoPi)),
        double(kShapeBins - 1));
}

/// atan(t) for t in [0, 1] to about 1e-10: one reduction to |t| <= tan(pi/8), then the Taylor
/// series to t^21.
double atan_unit(double t) {
    const bool reduced = t > 0.41421356237309503;
    t = reduced ? (t - 1.0) / (t + 1.0) : t;
    const double t2 = t * t;
    double series = 1.0 / 21.0;
    for (int k = 19; k >= 1; k -= 2) series = 1.0 / k - t2 * series;
    return (reduced ? std::numbers::pi / 4.0 : 0.0) + t * series;
}

/// The scaled f1 bin position 45 (atan2(y, x) + pi) / 2 pi from a double-precision angle (NaN
/// when x = y = 0). Within 1e-5 of a bin edge atan2f and the float f1 may move it across (they
/// move it by under 4e-6 there), so `bin_block` then calls atan2f as PCL does.
double approximate_f1_position(float y, float x) {
    const double ax = std::fabs(static_cast<double>(x)), ay = std::fabs(static_cast<double>(y));
    const bool steep = ay > ax, left = x < 0.0f;
    double angle = atan_unit(std::min(ax, ay) / std::max(ax, ay));
    angle = (steep ? std::numbers::pi / 2.0 : 0.0) + (steep ? -1.0 : 1.0) * angle;
    angle = std::copysign((left ? std::numbers::pi : 0.0) + (left ? -1.0 : 1.0) * angle, static_cast<double>(y));
    return kShapeBins * ((angle + std::numbers::pi) * static_cast<double>(kInverseTwoPi));
}

/// Points are taken kBlock at a time into x/y/z arrays so that each step below runs as SIMD over
/// the block. Every lane performs exactly the float operations that PCL's Eigen 4-vector code
/// performs for its point, in the same order (a 4-vector dot is (x x' + z z') + (y y' + w w'));
/// only where a sign of zero can reach atan2 is the w term kept, as "+ 0.0f".
constexpr std::size_t kBlock = 16;
using Lanes = std::array<float, kBlock>;
using WideLanes = std::array<double, kBlock>;
using LaneBins = std::array<int, kBlock>;

/// Elementwise correctly rounded sqrt, as PCL's scalar sqrtf. Not std::sqrt, whose errno path keeps
/// GCC from vectorising, nor Eigen's array sqrt, which under EIGEN_FAST_MATH (Eigen's default) is
/// rsqrt plus one Newton step and can be an ulp off, enough to move a point across a bin edge.
Lanes lane_sqrt(const Lanes& squares) {
    Lanes roots;
#if defined(__SSE__)
    static_assert(kBlock % 4 == 0);
    for (std::size_t i = 0; i < kBlock; i += 4)
        _mm_storeu_ps(roots.data() + i, _mm_sqrt_ps(_mm_loadu_ps(squares.data() + i)));
#else
    for (std::size_t i = 0; i < kBlock; ++i) roots[i] = std::sqrt(squares[i]);
#endif
    return roots;
}

/// Bins the `count` (<= kBlock) points valid[first ...] against the cluster's centroid, as
/// pcl::computePairFeatures(centroid, centroid normal, point, normal) and VFHEstimation's binning
/// do. The centroid plays p1: the normal more orthogonal to the line becomes the source (PCL's
/// swap), so that the features do not depend on which point is called first.
void bin_block(const ClusterFrame& frame, const Points& points, const Eigen::Matrix3Xf& normals,
               const Indices& valid, std::size_t first, std::size_t count, BinCounts& counts) {
    Lanes dx, dy, dz, nx, ny, nz;
    for (std::size_t lane = 0; lane < kBlock; ++lane) {
        // Lanes past `count` repeat the last point; they are computed and never counted.
        const std::uint32_t index = valid[first + std::min(lane, count - 1)];
        dx[lane] = points(0, index) - frame.centroid[0];
        dy[lane] = points(1, index) - frame.centroid[1];
        dz[lane] = points(2, index) - frame.centroid[2];
        nx[lane] = normals(0, index);
        ny[lane] = normals(1, index);
        nz[lane] = normals(2, index);
    }
    const float mx = frame.centroid_normal[0], my = frame.centroid_normal[1], mz = frame.centroid_normal[2];
    const float ex = frame.view_direction[0], ey = frame.view_direction[1], ez = frame.view_direction[2];

    Lanes squares, cosine1, cosine2;
    LaneBins viewpoint_bins, undecided, swap;
    for (std::size_t i = 0; i < kBlock; ++i) squares[i] = (dx[i] * dx[i] + dz[i] * dz[i]) + dy[i] * dy[i];
    const Lanes distance = lane_sqrt(squares);
    for (std::size_t i = 0; i < kBlock; ++i) {
        const double alpha = (static_cast<double>((nx[i] * ex + nz[i] * ez) + ny[i] * ey) + 1.0) * 0.5;
        viewpoint_bins[i] = clamped_floor(alpha * kViewpointBins, double(kViewpointBins - 1));
        cosine1[i] = ((mx * dx[i] + mz * dz[i]) + my * dy[i]) / distance[i];
        cosine2[i] = ((nx[i] * dx[i] + nz[i] * dz[i]) + ny[i] * dy[i]) / distance[i];
        // acos is decreasing with slope at least 1 in magnitude and acosf is within an ulp
        // (1.2e-7 on [0, pi/2]), so cosines more than 1e-6 apart decide the swap without it.
        const float a1 = std::fabs(cosine1[i]), a2 = std::fabs(cosine2[i]);
        undecided[i] = !(std::fabs(a2 - a1) > 1e-6f && a1 <= 1.0f && a2 <= 1.0f);
        swap[i] = a2 > a1;
    }
    for (std::size_t i = 0; i < count; ++i)
        if (undecided[i] && distance[i] != 0.0f) swap[i] = swaps_roles_exactly(cosine1[i], cosine2[i]);

    Lanes sx, sy, sz, tx, ty, tz, vx, vy, vz, f3;
    for (std::size_t i = 0; i < kBlock; ++i) {
        const bool s = swap[i] != 0;
        sx[i] = s ? nx[i] : mx;
        sy[i] = s ? ny[i] : my;
        sz[i] = s ? nz[i] : mz;
        tx[i] = s ? mx : nx[i];
        ty[i] = s ? my : ny[i];
        tz[i] = s ? mz : nz[i];
        f3[i] = s ? -cosine2[i] : cosine1[i];
        const float lx = s ? -dx[i] : dx[i], ly = s ? -dy[i] : dy[i], lz = s ? -dz[i] : dz[i];
        vx[i] = ly * sz[i] - lz * sy[i];
        vy[i] = lz * sx[i] - lx * sz[i];
        vz[i] = lx * sy[i] - ly * sx[i];
        squares[i] = (vx[i] * vx[i] + vz[i] * vz[i]) + vy[i] * vy[i];
    }
    const Lanes v_norm = lane_sqrt(squares);

    Lanes f1_y, f1_x;
    LaneBins f1_bins, f2_bins, f3_bins, size_bins{};
    WideLanes f1_position;
    for (std::size_t i = 0; i < kBlock; ++i) {
        const float ux = vx[i] / v_norm[i], uy = vy[i] / v_norm[i], uz = vz[i] / v_norm[i];
        const float wx = sy[i] * uz - sz[i] * uy;
        const float wy = sz[i] * ux - sx[i] * uz;
        const float wz = sx[i] * uy - sy[i] * ux;
        f1_y[i] = (wx * tx[i] + wz * tz[i]) + (wy * ty[i] + 0.0f);
        f1_x[i] = (sx[i] * tx[i] + sz[i] * tz[i]) + (sy[i] * ty[i] + 0.0f);
        const float f2 = (ux * tx[i] + uz * tz[i]) + uy * ty[i];
        f2_bins[i] = angle_bin(f2);
        f3_bins[i] = angle_bin(f3[i]);
    }
    for (std::size_t i = 0; i < kBlock; ++i) {
        f1_position[i] = approximate_f1_position(f1_y[i], f1_x[i]);
        f1_bins[i] = clamped_floor(f1_position[i], double(kShapeBins - 1));
    }
    if (frame.fill_size_component) {
        for (std::size_t i = 0; i < kBlock; ++i)
            size_bins[i] = frame.normalize_distances
                               ? clamped_floor(kShapeBins * (static_cast<double>(distance[i]) /
                                                             frame.distance_normaliser),
                                               double(kShapeBins - 1))
                               // pcl_round(float) of centimetres; distance >= 0.
                               : clamped_floor(distance[i] * 100.0f + 0.5f, float(kShapeBins - 1));
    }

    for (std::size_t i = 0; i < count; ++i) {
        ++counts[kViewpointBlock + viewpoint_bins[i]];
        // PCL skips coincident points and degenerate frames.
        if (distance[i] == 0.0f || v_norm[i] == 0.0f) continue;
        const double position = f1_position[i];
        const double edge_distance = std::fabs(position - clamped_floor(position + 0.5, 64.0));
        // NaN (x = y = 0) fails the test too.
        const int f1_bin = edge_distance > 1e-5 ? f1_bins[i] : angle_bin(std::atan2(f1_y[i], f1_x[i]));
        ++counts[f1_bin];
        ++counts[kShapeBins + f2_bins[i]];
        ++counts[2 * kShapeBins + f3_bins[i]];
        if (frame.fill_size_component) ++counts[kSizeBlock + size_bins[i]];
    }
}

BinCounts add(BinCounts a, const BinCounts& b) {
    for (std::size_t i = 0; i < kVfhBins; ++i) a[i] += b[i];
    return a;
}

/// The index (into `valid`) of the point farthest from the centroid, the first on ties
/// (pcl::getMaxDistance).
std::size_t farthest_point(const Points& points, const Indices& valid, const Eigen::Vector3f& centroid) {
    struct Farthest {
        float distance;
        std::size_t position;
    };
    const auto better = [](const Farthest& a, const Farthest& b) {
        return a.distance > b.distance || (a.distance == b.distance && a.position < b.position);
    };
    const Farthest best = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, valid.size(), kGrainSize), Farthest{-1.0f, 0},
        [&](const tbb::blocked_range<std::size_t>& range, Farthest found) {
            for (std::size_t i = range.begin(); i != range.end(); ++i) {
                const Eigen::Vector3f point = points.col(valid[i]);
                const Farthest candidate{(centroid - point).norm(), i};
                if (better(candidate, found)) found = candidate;
            }
            return found;
        },
        [&](const Farthest& a, const Farthest& b) { return better(a, b) ? a : b; });
    return best.position;
}

ClusterFrame make_frame(const Points& points, const Eigen::Matrix3Xf& normals, const Indices& valid,
                        const VfhParams& params) {
    ClusterFrame frame;
    frame.fill_size_component = params.fill_size_component;
    frame.normalize_distances = params.normalize_distances;
    const float count = static_cast<float>(valid.size());

    if (params.centroid) {
        frame.centroid << *params.centroid, 0.0f;
    } else {
        frame.centroid.setZero();
        for (std::uint32_t index : valid) frame.centroid.head<3>() += points.col(index);
        frame.centroid /= count;
        frame.centroid[3] = 1.0f;
    }

    if (params.centroid_normal) {
        frame.centroid_normal << *params.centroid_normal, 0.0f;
    } else {
        frame.centroid_normal.setZero();
        for (std::uint32_t index : valid) frame.centroid_normal += as_normal(normals, index);
        frame.centroid_normal /= count;
    }

    const Eigen::Vector4f viewpoint(params.viewpoint.x(), params.viewpoint.y(), params.viewpoint.z(), 0.0f);
    frame.view_direction = viewpoint - frame.centroid;
    frame.view_direction.normalize();

    if (params.fill_size_component && params.normalize_distances) {
        Eigen::Vector4f farthest =
            as_point(points, valid[farthest_point(points, valid, frame.centroid.head<3>())]);
        farthest[3] = 0.0f;
        frame.distance_normaliser = static_cast<double>((frame.centroid - farthest).norm());
    }
    return frame;
}

/// PCL's bin value after `count` contributions of `increment`: repeated float additions.
float accumulate(std::uint32_t count, float increment) {
    float value = 0.0f;
    for (std::uint32_t i = 0; i < count; ++i) value += increment;
    return value;
}

VfhHistogram vfh_of_valid(const Points& points, const Eigen::Matrix3Xf& normals, const Indices& valid,
                          const VfhParams& params) {
    const ClusterFrame frame = make_frame(points, normals, valid, params);
    const BinCounts counts = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, valid.size(), kGrainSize), BinCounts{},
        [&](const tbb::blocked_range<std::size_t>& range, BinCounts partial) {
            for (std::size_t first = range.begin(); first < range.end(); first += kBlock)
                bin_block(frame, points, normals, valid, first, std::min(kBlock, range.end() - first), partial);
            return partial;
        },
        add);

    const float shape_increment =
        params.normalize_bins ? 100.0f / static_cast<float>(valid.size() - 1) : 1.0f;
    const float viewpoint_increment =
        params.normalize_bins ? static_cast<float>(100.0 / static_cast<double>(valid.size())) : 1.0f;
    VfhHistogram histogram;
    for (std::size_t bin = 0; bin < kVfhBins; ++bin)
        histogram[bin] =
            accumulate(counts[bin], bin < kViewpointBlock ? shape_increment : viewpoint_increment);
    return histogram;
}

void check_inputs(const Points& points, const Eigen::Matrix3Xf& normals, const VfhParams& params) {
    if (normals.cols() != points.cols())
        throw std::invalid_argument("VFH: " + std::to_string(normals.cols()) + " normals for " +
                                    std::to_string(points.cols()) + " points");
    if (!params.viewpoint.allFinite()) throw std::invalid_argument("VFH: the viewpoint must be finite");
    if (params.centroid && !params.centroid->allFinite())
        throw std::invalid_argument("VFH: the given centroid must be finite");
    if (params.centroid_normal && !params.centroid_normal->allFinite())
        throw std::invalid_argument("VFH: the given centroid normal must be finite");
}

/// The valid entries of `cluster`, in order; throws when fewer than 2 remain.
Indices valid_entries(const Points& points, const Eigen::Matrix3Xf& normals, const Indices& cluster,
                      const std::string& what) {
    Indices valid;
    valid.reserve(cluster.size());
    for (std::uint32_t index : cluster) {
        if (index >= points.cols())
            throw std::out_of_range("VFH: " + what + " has index " + std::to_string(index) +
                                    " past the last of " + std::to_string(points.cols()) + " points");
        if (is_valid_entry(points, normals, index)) valid.push_back(index);
    }
    if (valid.size() < 2)
        throw std::invalid_argument("VFH of an invalid cluster: " + what + " has " +
                                    std::to_string(valid.size()) +
                                    " valid points (finite point, finite non-zero normal) of " +
                                    std::to_string(cluster.size()) + "; at least 2 are needed");
    return valid;
}

Indices all_columns(const Points& points) {
    Indices columns(static_cast<std::size_t>(points.cols()));
    for (std::size_t i = 0; i < columns.size(); ++i) columns[i] = static_cast<std::uint32_t>(i);
    return columns;
}

}  // namespace

VfhHistogram compute_vfh(const Points& points, const Eigen::Matrix3Xf& normals, const VfhParams& params) {
    return compute_vfh(points, normals, all_columns(points), params);
}

VfhHistogram compute_vfh(const Points& points, const Eigen::Matrix3Xf& normals, const Indices& cluster,
                         const VfhParams& params) {
    check_inputs(points, normals, params);
    return vfh_of_valid(points, normals, valid_entries(points, normals, cluster, "the cluster"), params);
}

std::vector<VfhHistogram> compute_vfhs(const Points& points, const Eigen::Matrix3Xf& normals,
                                       std::span<const Indices> clusters, const VfhParams& params) {
    check_inputs(points, normals, params);
    std::vector<Indices> valid(clusters.size());
    for (std::size_t i = 0; i < clusters.size(); ++i)
        valid[i] = valid_entries(points, normals, clusters[i], "cluster " + std::to_string(i));

    std::vector<VfhHistogram> histograms(clusters.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, clusters.size(), 1),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                          for (std::size_t i = range.begin(); i != range.end(); ++i)
                              histograms[i] = vfh_of_valid(points, normals, valid[i], params);
                      });
    return histograms;
}

}  // namespace vpod
