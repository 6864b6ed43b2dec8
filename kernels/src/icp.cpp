#include "vpod/kernels/icp.hpp"

#include "point_kd_tree.hpp"

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vpod {

struct PointIndex::Impl {
    // Leaves of 10 points: measured 10-15 % faster bounded 1-NN than FLANN's 15 on 10k clusters.
    static constexpr std::size_t kLeafSize = 10;
    Impl(const Points& points, Eigen::Matrix3Xf point_normals)
        : tree(points, nullptr, kLeafSize), normals(std::move(point_normals)) {}
    detail::PointKdTree tree;
    Eigen::Matrix3Xf normals;  ///< by column of the indexed cloud; empty: none
};

PointIndex::PointIndex(const Points& points) : impl_(std::make_unique<Impl>(points, Eigen::Matrix3Xf())) {}

PointIndex::PointIndex(const Points& points, const Eigen::Matrix3Xf& normals) {
    if (normals.cols() != points.cols())
        throw std::invalid_argument("PointIndex: " + std::to_string(normals.cols()) + " normals for " +
                                    std::to_string(points.cols()) + " points");
    impl_ = std::make_unique<Impl>(points, normals);
}

PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

std::size_t PointIndex::size() const noexcept { return impl_->tree.size(); }

bool PointIndex::has_normals() const noexcept { return impl_->normals.cols() > 0; }

PointIndex::Nearest PointIndex::nearest(const Eigen::Vector3f& query, float max_distance) const {
    const std::optional<detail::PointKdTree::Nearest> found = impl_->tree.nearest_within(query, max_distance);
    if (!found) return {};
    const Eigen::Vector3f normal = has_normals() ? Eigen::Vector3f(impl_->normals.col(found->index)) : Eigen::Vector3f::Zero();
    return {found->index, found->squared_distance, found->point, normal};
}

namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
// The system of the parameters a motion kind may move (3 to 6): sized at run time, stored in place,
// so that an ICP update allocates nothing.
using MotionMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
using MotionVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;

/// Sums over the correspondences at one transform, in double: Umeyama's moments, and for point to
/// plane the normal equations J^T J x = -J^T r of the residuals r = n . (a - b), J = [a x n, n],
/// x = (alpha, beta, gamma, t) (PCL's linearisation).
struct Pairs {
    std::uint32_t count = 0;
    double squared_error = 0;
    Eigen::Vector3d source_sum = Eigen::Vector3d::Zero(), target_sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();  // sum of source * target^T
    Matrix6d plane_jtj = Matrix6d::Zero();
    Vector6d plane_jtr = Vector6d::Zero();

    void add_plane_residual(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& normal,
                            double weight = 1) {
        Vector6d j;
        j << a.cross(normal), normal;
        plane_jtj.selfadjointView<Eigen::Upper>().rankUpdate(j, weight);
        plane_jtr += weight * j * normal.dot(a - b);
    }
    /// |a - b|^2 as the residuals along the three axes.
    void add_point_residual(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double weight) {
        for (int axis = 0; axis < 3; ++axis) add_plane_residual(a, b, Eigen::Vector3d::Unit(axis), weight);
    }
};

/// Pairs each transformed source point with its nearest target point within the bound.
Pairs correspond(const std::vector<Eigen::Vector3f>& source, const PointIndex& target, const Eigen::Matrix4d& transform,
                 const IcpParams& params) {
    const float max_distance = params.max_correspondence_distance;
    const Eigen::Matrix3f rotation = transform.topLeftCorner<3, 3>().cast<float>();
    const Eigen::Vector3f translation = transform.topRightCorner<3, 1>().cast<float>();
    Pairs pairs;
    for (const Eigen::Vector3f& s : source) {
        const Eigen::Vector3f moved = rotation * s + translation;
        const PointIndex::Nearest nearest = target.nearest(moved, max_distance);
        if (nearest.index == PointIndex::no_point) continue;
        const Eigen::Vector3d a = moved.cast<double>(), b = nearest.point.cast<double>();
        ++pairs.count;
        pairs.squared_error += nearest.squared_distance;
        pairs.source_sum += a;
        pairs.target_sum += b;
        pairs.cross += a * b.transpose();
        if (params.metric != IcpMetric::point_to_plane) continue;
        if (nearest.normal.isZero()) {
            pairs.add_point_residual(a, b, 1);
        } else {
            pairs.add_plane_residual(a, b, nearest.normal.cast<double>());
            if (params.point_to_point_weight > 0) pairs.add_point_residual(a, b, params.point_to_point_weight);
        }
    }
    return pairs;
}

/// The point-to-plane motion: the normal equations restricted to the parameters `kind` may move
/// (rigid all six; upright gamma and t; planar gamma, tx and ty), solved by the pseudo-inverse,
/// R = Rz(gamma) Ry(beta) Rx(alpha) as PCL builds it, but turning about the pairs' source
/// centroid c rather than the origin: PCL's linearisation about the origin couples a turn with a
/// shift by the lever arm, so that a few degrees' step on a cluster metres from the sensor
/// misses by centimetres and ICP oscillates. The sums were taken about the origin: with
/// a = a' + c, J = [a x n, n] = A J' for A = [[I, [c]x], [0, I]], so J'J'^T = A^-1 (J J^T) A^-T and
/// J' r = A^-1 (J r). Where c is the origin this is PCL's step. A direction the pairs leave
/// (nearly) undetermined, with a curvature below 1e-9 of the largest, gets no motion: a flat
/// target lets the source slide along it, and a least-squares step would be noise. nullopt when
/// no direction is determined.
std::optional<Eigen::Matrix4d> fit_plane_motion(const Pairs& pairs, IcpMotion kind) {
    const Eigen::Vector3d c = pairs.source_sum / pairs.count;
    Matrix6d to_centroid = Matrix6d::Identity();  // A^-1
    to_centroid.topRightCorner<3, 3>() << 0, c.z(), -c.y(), -c.z(), 0, c.x(), c.y(), -c.x(), 0;
    const Matrix6d jtj = to_centroid * Matrix6d(pairs.plane_jtj.selfadjointView<Eigen::Upper>()) * to_centroid.transpose();
    const Vector6d jtr = to_centroid * pairs.plane_jtr;

    const int first = kind == IcpMotion::rigid ? 0 : 2;
    const int size = kind == IcpMotion::planar ? 3 : 6 - first;
    const Eigen::SelfAdjointEigenSolver<MotionMatrix> eigen(MotionMatrix(jtj.block(first, first, size, size)));
    const MotionVector curvature = eigen.eigenvalues();
    if (eigen.info() != Eigen::Success || !(curvature.maxCoeff() > 0)) return std::nullopt;
    const MotionVector along = eigen.eigenvectors().transpose() * -jtr.segment(first, size);
    MotionVector step = MotionVector::Zero(size);
    for (int i = 0; i < size; ++i)
        if (curvature(i) > 1e-9 * curvature.maxCoeff()) step += eigen.eigenvectors().col(i) * (along(i) / curvature(i));
    Vector6d x = Vector6d::Zero();
    x.segment(first, size) = step;
    if (!x.allFinite()) return std::nullopt;
    const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(x(2), Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(x(1), Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(x(0), Eigen::Vector3d::UnitX()))
                                         .toRotationMatrix();
    Eigen::Matrix4d motion = Eigen::Matrix4d::Identity();
    motion.topLeftCorner<3, 3>() = rotation;
    motion.topRightCorner<3, 1>() = c - rotation * c + x.tail<3>();
    return motion;
}

/// The motion of the allowed kind minimising the pairs' squared distances, from H = sum (a - ā)
/// (b - b̄)^T. Rigid (Kabsch): H = U S V^T, R = V diag(1, 1, det(V U^T)) U^T. Upright: the turn
/// about z by atan2(H01 - H10, H00 + H11), which maximises the horizontal part of the trace.
/// Either way t = b̄ - R ā; planar keeps only its horizontal part, which for a turn about z is
/// still the best shift. Point to plane fits fit_plane_motion instead, and this where that is
/// undetermined.
Eigen::Matrix4d fit_motion(const Pairs& pairs, IcpMotion kind, IcpMetric metric) {
    if (metric == IcpMetric::point_to_plane)
        if (const std::optional<Eigen::Matrix4d> motion = fit_plane_motion(pairs, kind)) return *motion;
    const double n = pairs.count;
    const Eigen::Vector3d a = pairs.source_sum / n, b = pairs.target_sum / n;
    const Eigen::Matrix3d h = pairs.cross - n * a * b.transpose();
    Eigen::Matrix4d motion = Eigen::Matrix4d::Identity();
    if (kind != IcpMotion::rigid) {
        const double yaw = std::atan2(h(0, 1) - h(1, 0), h(0, 0) + h(1, 1));
        motion.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    } else {
        const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
        Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
        d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
        motion.topLeftCorner<3, 3>() = svd.matrixV() * d * svd.matrixU().transpose();
    }
    motion.topRightCorner<3, 1>() = b - motion.topLeftCorner<3, 3>() * a;
    if (kind == IcpMotion::planar) motion(2, 3) = 0;
    return motion;
}

double rotation_angle_deg(const Eigen::Matrix3d& rotation) {
    const double c = std::clamp((rotation.trace() - 1.0) / 2.0, -1.0, 1.0);
    return std::acos(c) * 180.0 / std::numbers::pi;
}

void check(const IcpParams& params, const PointIndex& target, const Eigen::Matrix4f& initial) {
    if (params.metric == IcpMetric::point_to_plane && !target.has_normals())
        throw std::invalid_argument("align_icp: point_to_plane needs a target index built with normals");
    const auto positive = [](double v) { return v > 0 && std::isfinite(v); };
    if (!positive(params.max_correspondence_distance))
        throw std::invalid_argument("align_icp: max_correspondence_distance must be positive and finite");
    if (!positive(params.translation_epsilon) || !positive(params.rotation_epsilon_deg))
        throw std::invalid_argument("align_icp: the convergence epsilons must be positive and finite");
    if (!(params.point_to_point_weight >= 0) || !std::isfinite(params.point_to_point_weight))
        throw std::invalid_argument("align_icp: point_to_point_weight must be finite and >= 0");
    if (params.max_source_points < 3 || params.coarse_source_points < 3)
        throw std::invalid_argument("align_icp: max_source_points and coarse_source_points must be at least 3");
    const Eigen::Matrix3f r = initial.topLeftCorner<3, 3>();
    if (!initial.allFinite() || initial.row(3) != Eigen::RowVector4f(0, 0, 0, 1) ||
        !(r.transpose() * r).isApprox(Eigen::Matrix3f::Identity(), 1e-3f) || r.determinant() < 0)
        throw std::invalid_argument("align_icp: initial must be a finite rigid transform");
}

/// Every stride-th point of `points`, stride = ceil(size / max): a fixed subsample, so equal
/// inputs give equal results.
std::vector<Eigen::Vector3f> every_nth(const std::vector<Eigen::Vector3f>& points, std::size_t max) {
    const std::size_t stride = std::max<std::size_t>((points.size() + max - 1) / max, 1);
    std::vector<Eigen::Vector3f> kept;
    kept.reserve(points.size() / stride + 1);
    for (std::size_t j = 0; j < points.size(); j += stride) kept.push_back(points[j]);
    return kept;
}

/// Where a phase of ICP left off: its transform, the pairs evaluated there, the updates made so far
/// (both phases together) and whether the last one was a small step.
struct Phase {
    Eigen::Matrix4d transform;
    Pairs pairs;
    std::uint32_t iterations = 0;
    bool small_step = false;
};

/// Continues `phase` on `points` until a step moves less than `scale` x the epsilons, fewer than
/// 3 pairs are left or max_iterations updates have been made in all; each pass evaluates the
/// transform first, so the pairs are those of the transform it stops at.
void run_phase(Phase& phase, const std::vector<Eigen::Vector3f>& points, const PointIndex& target, double scale,
               const IcpParams& params) {
    for (;;) {
        phase.pairs = correspond(points, target, phase.transform, params);
        if (phase.small_step || phase.pairs.count < 3 || phase.iterations == params.max_iterations) return;
        const Eigen::Matrix4d motion = fit_motion(phase.pairs, params.motion, params.metric);
        phase.transform = motion * phase.transform;
        ++phase.iterations;
        phase.small_step = motion.topRightCorner<3, 1>().norm() < scale * params.translation_epsilon &&
                           rotation_angle_deg(motion.topLeftCorner<3, 3>()) < scale * params.rotation_epsilon_deg;
    }
}

/// More pairs, then the smaller squared error; the earlier start keeps ties.
bool fits_better(const Pairs& a, const Pairs& b) {
    return a.count != b.count ? a.count > b.count : a.squared_error < b.squared_error;
}

}  // namespace

IcpResult align_icp(const Points& source, const PointIndex& target, std::span<const Eigen::Matrix4f> starts,
                    const IcpParams& params) {
    if (starts.empty()) throw std::invalid_argument("align_icp: at least one initial transform is needed");
    for (const Eigen::Matrix4f& initial : starts) check(params, target, initial);
    std::vector<Eigen::Vector3f> finite;
    finite.reserve(static_cast<std::size_t>(source.cols()));
    for (Eigen::Index i = 0; i < source.cols(); ++i)
        if (source.col(i).allFinite()) finite.push_back(source.col(i));
    const std::vector<Eigen::Vector3f> used = every_nth(finite, params.max_source_points);
    const std::vector<Eigen::Vector3f> coarse = every_nth(used, params.coarse_source_points);

    // The coarse phase ends at a step below kCoarseFactor x the epsilons: from there on the fine
    // points decide where ICP settles. Without a coarse phase the starts compete on the fine one.
    constexpr double kCoarseFactor = 10;
    const bool two_phase = coarse.size() != used.size();
    IcpResult result;
    Phase best;
    for (std::size_t s = 0; s < starts.size(); ++s) {
        Phase phase{starts[s].cast<double>(), {}, 0, false};
        run_phase(phase, two_phase ? coarse : used, target, two_phase ? kCoarseFactor : 1, params);
        if (s == 0 || fits_better(phase.pairs, best.pairs)) {
            best = std::move(phase);
            result.start = static_cast<std::uint32_t>(s);
        }
    }
    if (two_phase) {
        best.small_step = false;
        run_phase(best, used, target, 1, params);
    }

    result.transform = best.transform.cast<float>();
    result.correspondences = best.pairs.count;
    result.rms = best.pairs.count == 0 ? std::numeric_limits<float>::quiet_NaN()
                                       : static_cast<float>(std::sqrt(best.pairs.squared_error / best.pairs.count));
    result.source_points_used = static_cast<std::uint32_t>(used.size());
    result.iterations = best.iterations;
    result.converged = best.small_step;
    return result;
}

IcpResult align_icp(const Points& source, const PointIndex& target, const Eigen::Matrix4f& initial,
                    const IcpParams& params) {
    return align_icp(source, target, std::span<const Eigen::Matrix4f>(&initial, 1), params);
}

const char* icp_motion_name(IcpMotion motion) {
    switch (motion) {
        case IcpMotion::rigid: return "rigid";
        case IcpMotion::upright: return "upright";
        case IcpMotion::planar: return "planar";
    }
    return "?";
}

const char* icp_metric_name(IcpMetric metric) {
    switch (metric) {
        case IcpMetric::point_to_point: return "point_to_point";
        case IcpMetric::point_to_plane: return "point_to_plane";
    }
    return "?";
}

double tilt_from_upright_deg(const Eigen::Matrix3f& rotation) {
    const double z = std::clamp(static_cast<double>(rotation(2, 2)), -1.0, 1.0);
    return std::acos(z) * 180.0 / std::numbers::pi;
}

}  // namespace vpod
