#pragma once
// One verification candidate as the paper times it (IV-D, IV-E): a world of about 32,000 points
// and a full model of 19,000. The world is the synthetic office (synthetic_office.hpp) at a
// coarser step; the model is 19,000 points sampled on every face of the table at (2.2, 0.4)
// (hidden faces too), in 2 cm cell order, whose cluster is excluded; a chair stands between it
// and the sensor. Shared by the occlusion and scoring benchmarks and their PCL peers.

#include "vpod/kernels/types.hpp"

#include "synthetic_office.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <tuple>
#include <utility>
#include <vector>

namespace vpod::bench {

inline const Eigen::Vector3f kOfficeSensor(0, 0, 1.5f);

struct OcclusionCase {
    Points world, model;
    std::vector<Indices> clusters;  // the table, then the four chairs' boxes
};

/// The points in the box not yet in another cluster (the chair beside the table overlaps it).
inline Indices inside_box(const Points& points, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, std::vector<bool>& taken) {
    Indices found;
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (!taken[static_cast<std::size_t>(i)] && (points.col(i).array() >= lo.array()).all() &&
            (points.col(i).array() <= hi.array()).all()) {
            found.push_back(static_cast<std::uint32_t>(i));
            taken[static_cast<std::size_t>(i)] = true;
        }
    return found;
}

inline const OcclusionCase& occlusion_case() {
    static const OcclusionCase c = [] {
        OcclusionCase made;
        // 0.5 x 1.25 degree steps: about 32,000 returns of the 170,000 at full resolution.
        made.world = synthetic_office_scan({.horizontal_step_deg = 0.5, .tilt_step_deg = 1.25});
        std::vector<bool> taken(static_cast<std::size_t>(made.world.cols()), false);
        const Eigen::Vector3f margin = Eigen::Vector3f::Constant(0.03f);
        made.clusters.push_back(inside_box(made.world, Eigen::Vector3f(1.4f, 0.0f, 0.01f) - margin, Eigen::Vector3f(3.0f, 0.8f, 0.74f) + margin, taken));
        for (const auto& [x, y] : {std::pair{1.2f, 0.3f}, {2.9f, 1.2f}, {-0.9f, -1.5f}, {-2.6f, 1.8f}})
            made.clusters.push_back(inside_box(made.world, Eigen::Vector3f(x - 0.22f, y - 0.22f, 0.01f) - margin,
                                           Eigen::Vector3f(x + 0.22f, y + 0.22f, 0.95f) + margin, taken));
        // The table's boxes (top and four legs), sampled by area.
        std::vector<detail::Box> table;
        detail::add_table(table, 2.2, 0.4, 1.6, 0.8);
        std::vector<double> area;
        for (const auto& box : table) {
            const Eigen::Vector3d e = box.max - box.min;
            area.push_back(2 * (e.x() * e.y() + e.y() * e.z() + e.x() * e.z()));
        }
        std::mt19937 random(5);
        std::discrete_distribution<int> pick_box(area.begin(), area.end());
        std::uniform_real_distribution<double> unit(0, 1);
        std::vector<std::tuple<std::int64_t, std::int64_t, std::int64_t, Eigen::Vector3f>> samples;
        for (int n = 0; n < 19000; ++n) {
            const auto& box = table[static_cast<std::size_t>(pick_box(random))];
            Eigen::Vector3d p = box.min + (box.max - box.min).cwiseProduct(Eigen::Vector3d(unit(random), unit(random), unit(random)));
            const int axis = static_cast<int>(unit(random) * 3) % 3;
            p[axis] = unit(random) < 0.5 ? box.min[axis] : box.max[axis];
            const auto cell = [&](int a) { return static_cast<std::int64_t>(std::floor(p[a] / 0.02)); };
            samples.emplace_back(cell(0), cell(1), cell(2), p.cast<float>());
        }
        std::sort(samples.begin(), samples.end(), [](const auto& a, const auto& b) {
            return std::tie(std::get<0>(a), std::get<1>(a), std::get<2>(a)) < std::tie(std::get<0>(b), std::get<1>(b), std::get<2>(b));
        });
        made.model.resize(3, static_cast<Eigen::Index>(samples.size()));
        for (std::size_t i = 0; i < samples.size(); ++i) made.model.col(static_cast<Eigen::Index>(i)) = std::get<3>(samples[i]);
        return made;
    }();
    return c;
}

}  // namespace vpod::bench
