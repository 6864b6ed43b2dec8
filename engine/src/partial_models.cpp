#include "vpod/engine/model_database.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

bool finite_column(const Points& points, Eigen::Index i) { return points.col(i).allFinite(); }

/// Cuts along one axis. `removal[i]` orders the points by how early they go: the smallest
/// first. Cut k keeps the points with removal >= min + k x step (NaN never compares true).
void cuts_along(CutKind kind, const std::vector<float>& removal, const PartialModelParams& params,
                std::vector<PartialCut>& out) {
    float low = std::numeric_limits<float>::infinity(), high = -low;
    for (float r : removal)
        if (std::isfinite(r)) low = std::min(low, r), high = std::max(high, r);
    if (!(low <= high)) return;
    float extent = high - low;
    for (int k = 1; extent > params.max_extent_m + kExtentTolerance; ++k) {
        const float plane = low + static_cast<float>(k) * params.step_m;
        PartialCut cut;
        cut.kind = kind;
        cut.cut_m = static_cast<float>(k) * params.step_m;
        cut.plane = plane;
        float kept_low = std::numeric_limits<float>::infinity();
        for (std::size_t i = 0; i < removal.size(); ++i)
            if (removal[i] >= plane) {
                cut.points.push_back(static_cast<std::uint32_t>(i));
                kept_low = std::min(kept_low, removal[i]);
            }
        if (cut.points.empty()) return;
        extent = high - kept_low;
        // A cut that overshoots t (a gap in the points, or a step wider than t) is not made.
        if (extent < params.min_extent_m - kExtentTolerance) return;
        cut.remaining_extent_m = extent;
        out.push_back(std::move(cut));
    }
}

}  // namespace

std::string_view cut_kind_name(CutKind kind) {
    switch (kind) {
        case CutKind::full: return "full";
        case CutKind::bottom: return "bottom";
        case CutKind::left: return "left";
        case CutKind::right: return "right";
    }
    return "unknown";
}

float cut_coordinate(CutKind kind, const Eigen::Vector3f& left, const Eigen::Vector3f& point) {
    switch (kind) {
        case CutKind::bottom: return point.z();
        case CutKind::left: return -left.dot(point);  // the leftmost go first
        case CutKind::right: return left.dot(point);
        case CutKind::full: break;
    }
    throw std::invalid_argument("cut_coordinate: a full model has no cut axis");
}

Eigen::Vector3f left_axis(const Points& points, const Eigen::Vector3f& viewpoint) {
    if (!viewpoint.allFinite()) throw std::invalid_argument("left_axis: the viewpoint is not finite");
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::size_t count = 0;
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (finite_column(points, i)) sum += points.col(i).cast<double>(), ++count;
    if (count == 0) throw std::invalid_argument("left_axis: no finite point");
    const Eigen::Vector3d centroid = sum / static_cast<double>(count);
    Eigen::Vector2d d = (centroid - viewpoint.cast<double>()).head<2>();
    if (d.norm() < 1e-3)
        throw std::invalid_argument("left_axis: the viewpoint is straight above or below the points; no left or right");
    d.normalize();
    return Eigen::Vector3f(static_cast<float>(-d.y()), static_cast<float>(d.x()), 0.0f);  // z x d
}

void validate_partial_model_params(const PartialModelParams& params) {
    if (!(params.step_m > 0) || !std::isfinite(params.step_m))
        throw std::invalid_argument("cut step " + std::to_string(params.step_m) + " m is not finite and > 0");
    if (!(params.min_extent_m >= 0) || !(params.min_extent_m <= params.max_extent_m) ||
        !std::isfinite(params.max_extent_m))
        throw std::invalid_argument("extents " + std::to_string(params.min_extent_m) + " to " +
                                    std::to_string(params.max_extent_m) + " m are not 0 <= min <= max, finite");
}

std::vector<PartialCut> partial_models(const Points& points, const Eigen::Vector3f& viewpoint,
                                       const PartialModelParams& params) {
    validate_partial_model_params(params);
    const Eigen::Vector3f left = left_axis(points, viewpoint);

    const std::size_t n = static_cast<std::size_t>(points.cols());
    std::vector<PartialCut> cuts;
    std::vector<float> removal(n);
    for (const CutKind kind : {CutKind::bottom, CutKind::left, CutKind::right}) {
        for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3f p = points.col(static_cast<Eigen::Index>(i));
            removal[i] = p.allFinite() ? cut_coordinate(kind, left, p) : std::numeric_limits<float>::quiet_NaN();
        }
        cuts_along(kind, removal, params, cuts);
    }
    return cuts;
}

}  // namespace vpod
