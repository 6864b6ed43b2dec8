#include "vpod/kernels/footprint.hpp"

#include <algorithm>

namespace vpod {
namespace {

/// Twice the signed area of the triangle o, a, b: > 0 when o -> a -> b turns counter-clockwise.
double cross(const Eigen::Vector2f& o, const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
    return (static_cast<double>(a.x()) - o.x()) * (static_cast<double>(b.y()) - o.y()) -
           (static_cast<double>(a.y()) - o.y()) * (static_cast<double>(b.x()) - o.x());
}

double distance_to_segment(const Eigen::Vector2f& p, const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
    const Eigen::Vector2d ab = (b - a).cast<double>(), ap = (p - a).cast<double>();
    const double length2 = ab.squaredNorm();
    const double t = length2 > 0 ? std::clamp(ap.dot(ab) / length2, 0.0, 1.0) : 0.0;
    return (ap - t * ab).norm();
}

}  // namespace

std::vector<Eigen::Vector2f> convex_footprint(const Points& points, const Indices* indices) {
    std::vector<Eigen::Vector2f> xy;
    const auto take = [&](Eigen::Index i) {
        if (points.col(i).allFinite()) xy.emplace_back(points(0, i), points(1, i));
    };
    if (indices)
        for (const std::uint32_t i : *indices) take(static_cast<Eigen::Index>(i));
    else
        for (Eigen::Index i = 0; i < points.cols(); ++i) take(i);
    std::sort(xy.begin(), xy.end(), [](const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
        return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
    });
    xy.erase(std::unique(xy.begin(), xy.end()), xy.end());
    if (xy.size() < 3) return xy;
    // Lower chain left to right, then upper chain right to left; each drops the points that do
    // not turn counter-clockwise.
    std::vector<Eigen::Vector2f> hull(2 * xy.size());
    std::size_t k = 0;
    for (const Eigen::Vector2f& p : xy) {
        while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
        hull[k++] = p;
    }
    for (std::size_t i = xy.size() - 1, lower = k + 1; i-- > 0;) {
        while (k >= lower && cross(hull[k - 2], hull[k - 1], xy[i]) <= 0) --k;
        hull[k++] = xy[i];
    }
    hull.resize(k - 1);  // the last point is the first
    return hull;
}

bool footprint_contains(const std::vector<Eigen::Vector2f>& hull, const Eigen::Vector2f& p, float margin) {
    if (hull.empty()) return false;
    if (hull.size() >= 3) {
        bool inside = true;
        for (std::size_t i = 0; i < hull.size() && inside; ++i)
            inside = cross(hull[i], hull[(i + 1) % hull.size()], p) >= 0;
        if (inside) return true;
    }
    for (std::size_t i = 0; i < hull.size(); ++i)
        if (distance_to_segment(p, hull[i], hull[(i + 1) % hull.size()]) <= margin) return true;
    return false;
}

double share_within_footprint(const Points& points, const Indices& indices, const std::vector<Eigen::Vector2f>& hull,
                              float margin) {
    std::size_t finite = 0, within = 0;
    for (const std::uint32_t i : indices) {
        const auto p = points.col(static_cast<Eigen::Index>(i));
        if (!p.allFinite()) continue;
        ++finite;
        within += footprint_contains(hull, {p.x(), p.y()}, margin);
    }
    return finite == 0 ? 0.0 : static_cast<double>(within) / static_cast<double>(finite);
}

}  // namespace vpod
