#pragma once
// The hand-made box the tests build models, meshes and scans from.

#include "vpod/io/mesh.hpp"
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

/// An axis-aligned closed box mesh, outward winding: corner i = x + 2y + 4z of `low`/`high`.
inline TriangleMesh box_mesh(const Eigen::Vector3f& low, const Eigen::Vector3f& high) {
    TriangleMesh mesh;
    mesh.vertices.resize(3, 8);
    for (int i = 0; i < 8; ++i)
        mesh.vertices.col(i) << (i & 1 ? high.x() : low.x()), (i & 2 ? high.y() : low.y()), (i & 4 ? high.z() : low.z());
    mesh.triangles.resize(3, 12);
    mesh.triangles << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
        2, 3, 5, 7, 1, 5, 6, 7, 4, 6, 3, 7,                //
        3, 1, 7, 6, 5, 4, 7, 3, 6, 2, 7, 5;
    return mesh;
}

}  // namespace vpod::test
