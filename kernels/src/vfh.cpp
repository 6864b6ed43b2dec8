// VFH as pcl::VFHEstimation (features/impl/vfh.hpp) and pcl::computePairFeatures
// (features/src/pfh.cpp) compute it in PCL 1.13: the same float and double operations on the
// same Eigen 4-vectors, so that every bin index matches PCL's.
//
// Parallelism without changing a bit: every contribution to a block is the same increment, so
// a bin's float value depends only on how many contributions it got. Points are binned in
// parallel into integer counts, and each count is then turned into PCL's value by the same
// repeated float additions PCL performs.

#include "vpod/kernels/vfh.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Geometry>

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

/// The Darboux-frame features of a pair: f1 = atan2(f1_y, f1_x) (kept as its two arguments so
/// that the bin can often be found without the call), f2, f3 (cosines) and f4 (distance).
struct PairFeatures {
    float f1_y, f1_x, f2, f3, f4;
};

/// Whether PCL swaps the pair's roles: acos(|cosine1|) > acos(|cosine2|). acos is decreasing with
/// slope at least 1 in magnitude and libm's acosf is within an ulp (1.2e-7 on [0, pi/2]), so
/// cosines more than 1e-6 apart decide it without the calls; closer ones, and cosines beyond 1
/// (where acosf gives NaN and PCL never swaps), ask acosf as PCL does.
bool swaps_roles(float cosine1, float cosine2) {
    const float a1 = std::fabs(cosine1), a2 = std::fabs(cosine2);
    // Written without a data-dependent branch on the common path: the answer is a coin toss.
    if (std::fabs(a2 - a1) > 1e-6f && a1 <= 1.0f && a2 <= 1.0f) return a2 > a1;
    return std::acos(a1) > std::acos(a2);
}

/// The features of the pair (p1, n1), (p2, n2) as pcl::computePairFeatures computes them; false
/// when the points coincide or the frame is degenerate. The normals' w must be 0.
bool pair_features(const Eigen::Vector4f& p1, const Eigen::Vector4f& n1, const Eigen::Vector4f& p2,
                   const Eigen::Vector4f& n2, PairFeatures& features) {
    Eigen::Vector4f delta = p2 - p1;
    delta[3] = 0.0f;
    const float distance = delta.norm();
    if (distance == 0.0f) return false;

    const Eigen::Vector4f normals[2] = {n1, n2};
    const float cosine1 = normals[0].dot(delta) / distance;
    const float cosine2 = normals[1].dot(delta) / distance;
    // The normal more orthogonal to the line becomes the source, so that the pair's features do
    // not depend on which point is called first. Selected by index: the choice is unpredictable.
    const int swap = swaps_roles(cosine1, cosine2) ? 1 : 0;
    const Eigen::Vector4f& source = normals[swap];
    const Eigen::Vector4f& target = normals[1 - swap];
    const float signs[2] = {1.0f, -1.0f};
    delta *= signs[swap];
    const float third[2] = {cosine1, -cosine2};
    const float f3 = third[swap];

    Eigen::Vector4f v = delta.cross3(source);
    v[3] = 0.0f;
    const float v_norm = v.norm();
    if (v_norm == 0.0f) return false;
    v /= v_norm;
    Eigen::Vector4f w = source.cross3(v);
    v[3] = 0.0f;
    w[3] = 0.0f;
    features = {w.dot(target), source.dot(target), v.dot(target), f3, distance};
    return true;
}

constexpr float kInverseTwoPi = 1.0f / (2.0f * static_cast<float>(std::numbers::pi));

/// PCL's bin of an angle in [-pi, pi], applied by PCL to the cosines f2, f3 as well.
std::size_t angle_bin(float value) {
    const double scaled = std::floor(
        kShapeBins * ((static_cast<double>(value) + std::numbers::pi) * static_cast<double>(kInverseTwoPi)));
    return static_cast<std::size_t>(std::clamp(scaled, 0.0, double(kShapeBins - 1)));
}

/// atan(t) for t in [0, 1] to about 1e-10: one reduction to |t| <= tan(pi/8), then the Taylor
/// series to t^21.
double atan_unit(double t) {
    const int reduced = t > 0.41421356237309503 ? 1 : 0;
    const double arguments[2] = {t, (t - 1.0) / (t + 1.0)};
    const double bases[2] = {0.0, std::numbers::pi / 4.0};
    t = arguments[reduced];
    const double t2 = t * t;
    double series = 1.0 / 21.0;
    for (int k = 19; k >= 1; k -= 2) series = 1.0 / k - t2 * series;
    return bases[reduced] + t * series;
}

/// The bin of f1 = atan2f(y, x) exactly as PCL finds it. A double-precision angle decides unless
/// it lies within 1e-5 of a bin edge (atan2f and the float f1 move it by under 4e-6 there); then
/// atan2f itself is called, as PCL does.
std::size_t atan2_bin(float y, float x) {
    const double ax = std::fabs(static_cast<double>(x)), ay = std::fabs(static_cast<double>(y));
    const double big = std::max(ax, ay);
    if (big > 0.0) {
        // Octant and half-plane fix-ups by table, not branches: signs are random.
        const int steep = ay > ax ? 1 : 0;
        const int left = x < 0.0f ? 1 : 0;
        const double steep_base[2] = {0.0, std::numbers::pi / 2.0}, steep_sign[2] = {1.0, -1.0};
        const double left_base[2] = {0.0, std::numbers::pi}, left_sign[2] = {1.0, -1.0};
        double angle = atan_unit(std::min(ax, ay) / big);
        angle = steep_base[steep] + steep_sign[steep] * angle;
        angle = std::copysign(left_base[left] + left_sign[left] * angle, static_cast<double>(y));
        const double scaled = kShapeBins * ((angle + std::numbers::pi) * static_cast<double>(kInverseTwoPi));
        const double edge_distance = std::fabs(scaled - std::floor(scaled + 0.5));
        if (edge_distance > 1e-5)
            return static_cast<std::size_t>(std::clamp(std::floor(scaled), 0.0, double(kShapeBins - 1)));
    }
    return angle_bin(std::atan2(y, x));
}

std::size_t size_bin(const ClusterFrame& frame, float distance) {
    if (frame.normalize_distances) {
        const double scaled =
            std::floor(kShapeBins * (static_cast<double>(distance) / frame.distance_normaliser));
        return static_cast<std::size_t>(std::clamp(scaled, 0.0, double(kShapeBins - 1)));
    }
    // pcl_round(float) of centimetres; distance >= 0.
    const float centimetres = std::floor(distance * 100.0f + 0.5f);
    return static_cast<std::size_t>(std::clamp(centimetres, 0.0f, float(kShapeBins - 1)));
}

std::size_t viewpoint_bin(const ClusterFrame& frame, const Eigen::Vector4f& normal) {
    const double alpha = (static_cast<double>(normal.dot(frame.view_direction)) + 1.0) * 0.5;
    const double scaled = std::floor(alpha * kViewpointBins);
    return static_cast<std::size_t>(std::clamp(scaled, 0.0, double(kViewpointBins - 1)));
}

void bin_point(const ClusterFrame& frame, const Eigen::Vector4f& point, const Eigen::Vector4f& normal,
               BinCounts& counts) {
    ++counts[kViewpointBlock + viewpoint_bin(frame, normal)];
    PairFeatures features;
    if (!pair_features(frame.centroid, frame.centroid_normal, point, normal, features)) return;
    ++counts[atan2_bin(features.f1_y, features.f1_x)];
    ++counts[kShapeBins + angle_bin(features.f2)];
    ++counts[2 * kShapeBins + angle_bin(features.f3)];
    if (frame.fill_size_component) ++counts[kSizeBlock + size_bin(frame, features.f4)];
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
            for (std::size_t i = range.begin(); i != range.end(); ++i)
                bin_point(frame, as_point(points, valid[i]), as_normal(normals, valid[i]), partial);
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
