#pragma once
// Mesh placement for the synthetic scanner: real meshes come in any up axis, unit and origin,
// while scenes want z up, metres and the footprint centred on the origin at z = 0.

#include "vpod/io/mesh.hpp"

#include <Eigen/Geometry>

#include <optional>
#include <span>
#include <string_view>

namespace vpod::scanner {

/// The axis of a mesh file that points up in the world (many exporters write y up).
enum class UpAxis { x, y, z, neg_x, neg_y, neg_z };

/// Parses "x", "y", "z", "-x", "-y", "-z"; nullopt for anything else.
std::optional<UpAxis> parse_up_axis(std::string_view text);

/// Where the placed mesh's origin ends up. base_center: bounding-box centre in x/y, lowest
/// point at z = 0 (the object frame of builtin furniture); centroid: the area-weighted surface
/// centroid (vertex mean for a mesh without area), so unevenly tessellated parts do not pull
/// it; keep: the file's origin, only rotated and scaled.
enum class MeshOrigin { base_center, centroid, keep };

/// Parses "base_center", "centroid", "keep"; nullopt for anything else.
std::optional<MeshOrigin> parse_mesh_origin(std::string_view text);

/// How to bring a loaded mesh into an object frame. scale and height_m are exclusive: scale
/// converts units (0.01 for centimetres), height_m scales uniformly to a known real height.
struct MeshPlacement {
    UpAxis up = UpAxis::z;
    std::optional<double> scale{};
    std::optional<double> height_m{};
    MeshOrigin origin = MeshOrigin::base_center;
};

/// Rotates `up` onto +z (a proper rotation, so winding and handedness are kept), scales, then
/// moves the origin. Throws std::invalid_argument for an empty mesh, both scale and height_m
/// set, a non-positive or non-finite factor, or height_m on a mesh of zero height.
TriangleMesh place_mesh(TriangleMesh mesh, const MeshPlacement& placement);

/// Pose of a placed object: translation(position) * rotation about z by yaw_deg.
Eigen::Isometry3f object_pose(const Eigen::Vector3f& position, float yaw_deg);

/// The mesh with every vertex mapped by `pose`; triangles unchanged.
TriangleMesh transformed(const TriangleMesh& mesh, const Eigen::Isometry3f& pose);

/// All meshes in one, triangle indices offset; order kept so triangle ids are predictable.
TriangleMesh merged(std::span<const TriangleMesh> meshes);

/// Axis-aligned bounds of the vertices; an empty box for a mesh without vertices.
Eigen::AlignedBox3f mesh_bounds(const TriangleMesh& mesh);

}  // namespace vpod::scanner
