#pragma once
// A seeded synthetic office scan for the benchmarks, until the scanner issue brings the real
// simulated Hokuyo: rays from a pan-tilt laser at (0, 0, 1.5) m, z up, cast analytically
// against boxes (floor, four walls, two tables, four chairs, a cabinet), with Gaussian range
// noise. Same geometry and seed, same points.

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

namespace vpod::bench {

struct SyntheticOfficeParams {
    double horizontal_step_deg = 0.25;  ///< 270 degree scan line
    double tilt_step_deg = 0.5;         ///< tilt from -60 to +20 degrees
    double range_noise_m = 0.01;
    unsigned seed = 1;
};

namespace detail {

struct Box {
    Eigen::Vector3d min, max;
};

inline void add_table(std::vector<Box>& boxes, double x, double y, double length, double width) {
    const double top = 0.74, leg = 0.05;
    boxes.push_back({{x - length / 2, y - width / 2, top - 0.03}, {x + length / 2, y + width / 2, top}});
    for (double sx : {-1.0, 1.0})
        for (double sy : {-1.0, 1.0}) {
            const double cx = x + sx * (length / 2 - leg), cy = y + sy * (width / 2 - leg);
            boxes.push_back({{cx - leg / 2, cy - leg / 2, 0.0}, {cx + leg / 2, cy + leg / 2, top - 0.03}});
        }
}

inline void add_chair(std::vector<Box>& boxes, double x, double y, bool back_towards_plus_x) {
    const double seat = 0.45, half = 0.22, leg = 0.03;
    boxes.push_back({{x - half, y - half, seat - 0.04}, {x + half, y + half, seat}});
    const double back_x = back_towards_plus_x ? x + half - 0.03 : x - half;
    boxes.push_back({{back_x, y - half, seat}, {back_x + 0.03, y + half, 0.95}});
    for (double sx : {-1.0, 1.0})
        for (double sy : {-1.0, 1.0}) {
            const double cx = x + sx * (half - leg), cy = y + sy * (half - leg);
            boxes.push_back({{cx - leg / 2, cy - leg / 2, 0.0}, {cx + leg / 2, cy + leg / 2, seat - 0.04}});
        }
}

inline std::vector<Box> office_boxes() {
    std::vector<Box> boxes;
    const double wall = 0.1;
    boxes.push_back({{-4.0, -3.0, -0.05}, {4.0, 3.0, 0.0}});                // floor
    boxes.push_back({{-4.0, -3.0 - wall, 0.0}, {4.0, -3.0, 2.6}});          // walls
    boxes.push_back({{-4.0, 3.0, 0.0}, {4.0, 3.0 + wall, 2.6}});
    boxes.push_back({{-4.0 - wall, -3.0, 0.0}, {-4.0, 3.0, 2.6}});
    boxes.push_back({{4.0, -3.0, 0.0}, {4.0 + wall, 3.0, 2.6}});
    add_table(boxes, 2.2, 0.4, 1.6, 0.8);
    add_table(boxes, -1.8, -1.6, 1.2, 0.7);
    add_chair(boxes, 1.2, 0.3, false);
    add_chair(boxes, 2.9, 1.2, true);
    add_chair(boxes, -0.9, -1.5, true);
    add_chair(boxes, -2.6, 1.8, false);
    boxes.push_back({{-3.9, 2.3, 0.0}, {-2.9, 2.9, 1.8}});  // cabinet
    return boxes;
}

/// Distance along the unit ray to the nearest box, or infinity (slab test).
inline double nearest_hit(const std::vector<Box>& boxes, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) {
    double best = std::numeric_limits<double>::infinity();
    for (const Box& box : boxes) {
        double near = 0.0, far = best;
        for (int a = 0; a < 3; ++a) {
            const double inverse = 1.0 / dir[a];
            double t0 = (box.min[a] - origin[a]) * inverse, t1 = (box.max[a] - origin[a]) * inverse;
            if (t0 > t1) std::swap(t0, t1);
            near = std::max(near, t0);
            far = std::min(far, t1);
        }
        if (near <= far && near > 0.1) best = near;
    }
    return best;
}

}  // namespace detail

/// About 170,000 points (3 x N floats) of an 8 x 6 m office seen from (0, 0, 1.5).
inline Eigen::Matrix3Xf synthetic_office_scan(const SyntheticOfficeParams& params = {}) {
    const std::vector<detail::Box> boxes = detail::office_boxes();
    const Eigen::Vector3d sensor(0.0, 0.0, 1.5);
    std::mt19937 random(params.seed);
    std::normal_distribution<double> noise(0.0, params.range_noise_m);
    constexpr double degree = std::numbers::pi / 180.0;
    std::vector<Eigen::Vector3f> points;
    for (double tilt = -60.0; tilt <= 20.0 + 1e-9; tilt += params.tilt_step_deg) {
        for (double pan = -135.0; pan <= 135.0 + 1e-9; pan += params.horizontal_step_deg) {
            const Eigen::Vector3d dir(std::cos(tilt * degree) * std::cos(pan * degree),
                                      std::cos(tilt * degree) * std::sin(pan * degree), std::sin(tilt * degree));
            const double range = detail::nearest_hit(boxes, sensor, dir);
            if (!std::isfinite(range) || range > 30.0) continue;
            points.push_back((sensor + (range + noise(random)) * dir).cast<float>());
        }
    }
    Eigen::Matrix3Xf scan(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) scan.col(static_cast<Eigen::Index>(i)) = points[i];
    return scan;
}

}  // namespace vpod::bench
