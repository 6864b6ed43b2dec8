#pragma once
// Triangle meshes: OBJ (tinyobjloader) and PLY, read and written.

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <span>

namespace vpod {

/// Vertices (3 x V, metres) and triangles (3 x T vertex indices). Polygons are fan-triangulated.
struct TriangleMesh {
    Eigen::Matrix3Xf vertices;
    Eigen::Matrix<std::uint32_t, 3, Eigen::Dynamic> triangles;

    std::size_t vertex_count() const noexcept { return static_cast<std::size_t>(vertices.cols()); }
    std::size_t triangle_count() const noexcept { return static_cast<std::size_t>(triangles.cols()); }
};

/// Reads an OBJ or PLY mesh, chosen by content (PLY magic) and extension. Throws IoError,
/// including for a face index outside the vertex list.
TriangleMesh read_mesh(const std::filesystem::path& path);

/// Writes a binary little-endian PLY mesh atomically. Throws IoError.
void write_ply_mesh(const std::filesystem::path& path, const TriangleMesh& mesh);

}  // namespace vpod
