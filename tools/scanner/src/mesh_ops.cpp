#include "vpod/scanner/mesh_ops.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace vpod::scanner {
namespace {

// The proper rotation taking the file's up axis onto +z; a reflection would flip the winding.
Eigen::Matrix3f up_to_z(UpAxis up) {
    constexpr float kQuarter = std::numbers::pi_v<float> / 2;
    switch (up) {
        case UpAxis::x: return Eigen::AngleAxisf(-kQuarter, Eigen::Vector3f::UnitY()).toRotationMatrix();
        case UpAxis::y: return Eigen::AngleAxisf(kQuarter, Eigen::Vector3f::UnitX()).toRotationMatrix();
        case UpAxis::z: return Eigen::Matrix3f::Identity();
        case UpAxis::neg_x: return Eigen::AngleAxisf(kQuarter, Eigen::Vector3f::UnitY()).toRotationMatrix();
        case UpAxis::neg_y: return Eigen::AngleAxisf(-kQuarter, Eigen::Vector3f::UnitX()).toRotationMatrix();
        case UpAxis::neg_z: return Eigen::AngleAxisf(2 * kQuarter, Eigen::Vector3f::UnitX()).toRotationMatrix();
    }
    throw std::invalid_argument("place_mesh: invalid up axis");
}

void require_factor(const char* name, double value) {
    if (!std::isfinite(value) || value <= 0) {
        throw std::invalid_argument(std::string("place_mesh: ") + name + " must be a positive number, got " +
                                    std::to_string(value));
    }
}

Eigen::Vector3f surface_centroid(const TriangleMesh& mesh) {
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    double area = 0;
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) {
        const Eigen::Vector3d a = mesh.vertices.col(mesh.triangles(0, t)).cast<double>();
        const Eigen::Vector3d b = mesh.vertices.col(mesh.triangles(1, t)).cast<double>();
        const Eigen::Vector3d c = mesh.vertices.col(mesh.triangles(2, t)).cast<double>();
        const double triangle_area = 0.5 * (b - a).cross(c - a).norm();
        weighted += triangle_area * (a + b + c) / 3.0;
        area += triangle_area;
    }
    if (area > 0) return (weighted / area).cast<float>();
    return mesh.vertices.cast<double>().rowwise().mean().cast<float>();
}

}  // namespace

std::optional<UpAxis> parse_up_axis(std::string_view text) {
    if (text == "x") return UpAxis::x;
    if (text == "y") return UpAxis::y;
    if (text == "z") return UpAxis::z;
    if (text == "-x") return UpAxis::neg_x;
    if (text == "-y") return UpAxis::neg_y;
    if (text == "-z") return UpAxis::neg_z;
    return std::nullopt;
}

std::optional<MeshOrigin> parse_mesh_origin(std::string_view text) {
    if (text == "base_center") return MeshOrigin::base_center;
    if (text == "centroid") return MeshOrigin::centroid;
    if (text == "keep") return MeshOrigin::keep;
    return std::nullopt;
}

TriangleMesh place_mesh(TriangleMesh mesh, const MeshPlacement& placement) {
    if (mesh.vertices.cols() == 0) throw std::invalid_argument("place_mesh: the mesh has no vertices");
    if (!mesh.vertices.allFinite()) throw std::invalid_argument("place_mesh: the mesh has non-finite vertices");
    if (placement.scale && placement.height_m) {
        throw std::invalid_argument("place_mesh: scale and height_m exclude each other");
    }
    mesh.vertices = up_to_z(placement.up) * mesh.vertices;

    double factor = 1;
    if (placement.scale) {
        require_factor("scale", *placement.scale);
        factor = *placement.scale;
    } else if (placement.height_m) {
        require_factor("height_m", *placement.height_m);
        const double height = double(mesh.vertices.row(2).maxCoeff()) - double(mesh.vertices.row(2).minCoeff());
        if (height <= 0) throw std::invalid_argument("place_mesh: height_m given for a mesh of zero height");
        factor = *placement.height_m / height;
    }
    if (factor != 1) mesh.vertices *= static_cast<float>(factor);

    Eigen::Vector3f shift = Eigen::Vector3f::Zero();
    if (placement.origin == MeshOrigin::base_center) {
        const Eigen::AlignedBox3f box = mesh_bounds(mesh);
        shift = -Eigen::Vector3f(box.center().x(), box.center().y(), box.min().z());
    } else if (placement.origin == MeshOrigin::centroid) {
        shift = -surface_centroid(mesh);
    }
    mesh.vertices.colwise() += shift;
    return mesh;
}

Eigen::Isometry3f object_pose(const Eigen::Vector3f& position, float yaw_deg) {
    const float yaw = yaw_deg * std::numbers::pi_v<float> / 180.0f;
    Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
    pose.translate(position);
    pose.rotate(Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()));
    return pose;
}

TriangleMesh transformed(const TriangleMesh& mesh, const Eigen::Isometry3f& pose) {
    TriangleMesh out;
    out.vertices = (pose.linear() * mesh.vertices).colwise() + pose.translation();
    out.triangles = mesh.triangles;
    return out;
}

TriangleMesh merged(std::span<const TriangleMesh> meshes) {
    Eigen::Index vertex_count = 0, triangle_count = 0;
    for (const TriangleMesh& mesh : meshes) {
        vertex_count += mesh.vertices.cols();
        triangle_count += mesh.triangles.cols();
    }
    TriangleMesh out;
    out.vertices.resize(3, vertex_count);
    out.triangles.resize(3, triangle_count);
    Eigen::Index vertex_offset = 0, triangle_offset = 0;
    for (const TriangleMesh& mesh : meshes) {
        out.vertices.middleCols(vertex_offset, mesh.vertices.cols()) = mesh.vertices;
        out.triangles.middleCols(triangle_offset, mesh.triangles.cols()) =
            mesh.triangles.array() + static_cast<std::uint32_t>(vertex_offset);
        vertex_offset += mesh.vertices.cols();
        triangle_offset += mesh.triangles.cols();
    }
    return out;
}

Eigen::AlignedBox3f mesh_bounds(const TriangleMesh& mesh) {
    Eigen::AlignedBox3f box;
    if (mesh.vertices.cols() > 0) {
        box = Eigen::AlignedBox3f(mesh.vertices.rowwise().minCoeff(), mesh.vertices.rowwise().maxCoeff());
    }
    return box;
}

}  // namespace vpod::scanner
