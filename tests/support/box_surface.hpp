#pragma once
// The hand-made object the engine tests build models and scans from.

#include "vpod/kernels/types.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace vpod::test {

/// The six faces of an axis-aligned box on a 1 cm grid (edges included), corner `low`.
inline Points box_surface(const Eigen::Vector3f& low, const Eigen::Vector3f& size) {
    std::vector<Eigen::Vector3f> points;
    const Eigen::Vector3i steps = (size * 100.0f).array().round().cast<int>();
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            for (int i = 0; i <= steps[u]; ++i)
                for (int j = 0; j <= steps[v]; ++j) {
                    Eigen::Vector3f p;
                    p[axis] = side ? size[axis] : 0.0f;
                    p[u] = size[u] * static_cast<float>(i) / static_cast<float>(steps[u]);
                    p[v] = size[v] * static_cast<float>(j) / static_cast<float>(steps[v]);
                    points.push_back(low + p);
                }
        }
    Points out(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = points[i];
    return out;
}

}  // namespace vpod::test
