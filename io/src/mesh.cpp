// Triangle meshes: OBJ through tinyobjloader, PLY through vpod's own PLY container code.

#include "vpod/io/mesh.hpp"

#include "file_bytes.hpp"
#include "ply_format.hpp"
#include "scalar_codec.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/input_file.hpp"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <new>
#include <string>
#include <vector>

namespace vpod {
namespace {

bool has_ply_extension(const std::filesystem::path& path) {
    return detail::lowercase_extension(path) == ".ply";
}

bool has_ply_magic(std::string_view text) { return text.starts_with("ply\n") || text.starts_with("ply\r\n"); }

/// tinyobjloader's messages are newline-separated sentences; an error message wants one line.
std::string one_line(std::string_view text) {
    std::string out;
    std::string_view rest = text;
    for (std::string_view line = detail::next_token(rest, "\n\r"); !line.empty();
         line = detail::next_token(rest, "\n\r"))
        out += (out.empty() ? "" : "; ") + std::string(line);
    return out;
}

/// Appends the fan (0, k, k + 1) of one polygon, refusing indices outside the vertex list.
/// `index_of(k)` gives the polygon's k-th vertex index.
template <class IndexOf>
void append_fan(std::vector<std::uint32_t>& triangles, std::size_t corners, IndexOf index_of,
                std::size_t vertex_count, const std::string& polygon, const std::filesystem::path& file) {
    if (corners < 3)
        throw IoError(file,
                      polygon + " has " + std::to_string(corners) + " vertices; a face needs at least 3");
    for (std::size_t k = 0; k < corners; ++k) {
        const std::int64_t index = index_of(k);
        if (index < 0 || static_cast<std::uint64_t>(index) >= vertex_count)
            throw IoError(file, polygon + " refers to vertex " + std::to_string(index) +
                                    " but there are only " + std::to_string(vertex_count) +
                                    " vertices (indices count from 0)");
    }
    auto corner = [&](std::size_t k) { return static_cast<std::uint32_t>(index_of(k)); };
    for (std::size_t k = 1; k + 1 < corners; ++k)
        triangles.insert(triangles.end(), {corner(0), corner(k), corner(k + 1)});
}

TriangleMesh assemble(std::vector<float> vertices, const std::vector<std::uint32_t>& triangles,
                      const std::filesystem::path& file) {
    for (std::size_t i = 0; i < vertices.size(); ++i)
        if (!std::isfinite(vertices[i]))
            throw IoError(file, "vertex " + std::to_string(i / 3) + " has a non-finite coordinate");
    if (triangles.empty()) throw IoError(file, "mesh has no triangles");
    TriangleMesh mesh;
    mesh.vertices = Eigen::Map<const Eigen::Matrix3Xf>(vertices.data(), 3,
                                                       static_cast<Eigen::Index>(vertices.size() / 3));
    mesh.triangles = Eigen::Map<const Eigen::Matrix<std::uint32_t, 3, Eigen::Dynamic>>(
        triangles.data(), 3, static_cast<Eigen::Index>(triangles.size() / 3));
    return mesh;
}

TriangleMesh read_ply_mesh(std::span<const std::byte> bytes, const std::filesystem::path& file) {
    using namespace detail;
    const PlyHeader header = parse_ply_header(bytes, file);
    const std::optional<std::size_t> vertex_element = header.find("vertex");
    const std::optional<std::size_t> face_element = header.find("face");
    if (!vertex_element) throw IoError(file, "PLY mesh has no vertex element");
    if (!face_element) throw IoError(file, "PLY mesh has no face element (mesh has no triangles)");
    const PlyElement& vertex = header.elements[*vertex_element];
    const PlyElement& face = header.elements[*face_element];
    std::optional<std::size_t> axes[3];
    for (int axis = 0; axis < 3; ++axis) {
        const std::string name(1, static_cast<char>('x' + axis));
        axes[axis] = vertex.find(name);
        if (!axes[axis] || vertex.properties[*axes[axis]].is_list)
            throw IoError(file, "PLY vertex element has no scalar property '" + name + "'");
    }
    std::optional<std::size_t> indices = face.find("vertex_indices");
    if (!indices) indices = face.find("vertex_index");
    if (!indices || !face.properties[*indices].is_list)
        throw IoError(file, "PLY face element has no list property 'vertex_indices' or 'vertex_index'");

    PlyBodyReader body(bytes, header, file);
    PlyRows vertex_rows, face_rows;
    for (std::size_t e = 0; e <= std::max(*vertex_element, *face_element); ++e) {
        if (e == *vertex_element)
            vertex_rows = body.read_next(true);
        else if (e == *face_element)
            face_rows = body.read_next(false, indices);
        else
            body.read_next(false);
    }

    const auto vertex_count = static_cast<std::size_t>(vertex.count);
    std::vector<float> vertices(3 * vertex_count);
    for (int axis = 0; axis < 3; ++axis) {
        const PlyProperty& property = vertex.properties[*axes[axis]];
        for (std::size_t i = 0; i < vertex_count; ++i)
            vertices[3 * i + axis] = static_cast<float>(
                load_scalar(vertex_rows.first + i * vertex_rows.stride + vertex_rows.offsets[*axes[axis]],
                            property.kind, property.size, vertex_rows.swap_bytes));
    }
    std::vector<std::uint32_t> triangles;
    for (std::size_t f = 0; f + 1 < face_rows.list_begins.size(); ++f) {
        const std::size_t begin = face_rows.list_begins[f];
        append_fan(
            triangles, face_rows.list_begins[f + 1] - begin,
            [&](std::size_t k) { return face_rows.list_items[begin + k]; }, vertex_count,
            "PLY face " + std::to_string(f), file);
    }
    return assemble(std::move(vertices), triangles, file);
}

/// tinyobjloader reads a coordinate it cannot parse ("nan", "inf", "1,5") as 0, so the vertex
/// lines are checked first: every "v" line needs three finite numbers.
void check_obj_vertices(std::string_view text, const std::filesystem::path& file) {
    detail::LineScanner lines(text);
    std::string_view line;
    while (lines.next(line)) {
        std::string_view rest = line;
        if (detail::next_token(rest) != "v") continue;
        for (const char* axis : {"x", "y", "z"}) {
            const std::string_view token = detail::next_token(rest);
            double value = 0;
            if (!detail::parse_number(token, value) || !std::isfinite(value))
                throw IoError(file, "OBJ line " + std::to_string(lines.line_number()) + ": vertex " + axis + " " +
                                        (token.empty() ? std::string("is missing") : detail::quote(token) + " is not a finite number"));
        }
    }
}

TriangleMesh read_obj_mesh(std::span<const std::byte> bytes, const std::filesystem::path& file) {
    check_obj_vertices(detail::as_text(bytes), file);
    // tinyobjloader's own triangulation reads vertex positions through unchecked indices for
    // polygons of more than four corners, so polygons arrive whole and are fanned here, after
    // their indices are checked.
    tinyobj::ObjReaderConfig config;
    config.triangulate = false;
    config.vertex_color = false;
    tinyobj::ObjReader reader;
    // Materials play no part in the geometry, so no .mtl file is looked for.
    if (!reader.ParseFromString(std::string(detail::as_text(bytes)), std::string(), config))
        throw IoError(file, "OBJ: " + one_line(reader.Error().empty() ? reader.Warning() : reader.Error()));
    const tinyobj::attrib_t& attrib = reader.GetAttrib();
    std::vector<float> vertices(attrib.vertices.begin(), attrib.vertices.end());
    const std::size_t vertex_count = vertices.size() / 3;
    std::vector<std::uint32_t> triangles;
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        std::size_t first_corner = 0;
        for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
            const std::size_t corners = shape.mesh.num_face_vertices[f];
            if (first_corner + corners > shape.mesh.indices.size())
                throw IoError(file, "OBJ: tinyobjloader returned inconsistent face data");
            append_fan(
                triangles, corners,
                [&](std::size_t k) {
                    return std::int64_t{shape.mesh.indices[first_corner + k].vertex_index};
                },
                vertex_count, "OBJ face " + std::to_string(f) + " of shape '" + shape.name + "'", file);
            first_corner += corners;
        }
    }
    return assemble(std::move(vertices), triangles, file);
}

}  // namespace

TriangleMesh read_mesh(const std::filesystem::path& path) {
    const InputFile file(path);
    const std::string_view text = file.text();
    try {
        if (has_ply_magic(text)) return read_ply_mesh(file.bytes(), path);
        if (has_ply_extension(path)) throw IoError(path, "not a PLY file (the first line is not 'ply')");
        return read_obj_mesh(file.bytes(), path);
    } catch (const std::bad_alloc&) {
        throw IoError(path, "not enough memory to read its " + std::to_string(text.size()) + " bytes");
    }
}

void write_ply_mesh(const std::filesystem::path& path, const TriangleMesh& mesh) {
    static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian host");
    const std::size_t vertex_count = mesh.vertex_count();
    const std::size_t triangle_count = mesh.triangle_count();
    // The face list's items are PLY "int": indices from 2^31 on have no representation.
    if (vertex_count > 0x7fffffffu)
        throw IoError(path,
                      "a PLY mesh holds at most 2147483647 vertices, not " + std::to_string(vertex_count));
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t)
        for (Eigen::Index k = 0; k < 3; ++k)
            if (mesh.triangles(k, t) >= vertex_count)
                throw IoError(path, "cannot write triangle " + std::to_string(t) + ": it refers to vertex " +
                                        std::to_string(mesh.triangles(k, t)) + " of " +
                                        std::to_string(vertex_count));

    std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by vpod\nelement vertex " +
                      std::to_string(vertex_count) +
                      "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                      std::to_string(triangle_count) +
                      "\nproperty list uchar int vertex_indices\nend_header\n";
    const std::size_t header_size = out.size();
    constexpr std::size_t kFaceBytes = 1 + 3 * sizeof(std::int32_t);
    out.resize(header_size + vertex_count * 3 * sizeof(float) + triangle_count * kFaceBytes);
    char* cursor = out.data() + header_size;
    if (vertex_count > 0) std::memcpy(cursor, mesh.vertices.data(), vertex_count * 3 * sizeof(float));
    cursor += vertex_count * 3 * sizeof(float);
    for (std::size_t t = 0; t < triangle_count; ++t) {
        *cursor++ = 3;
        for (Eigen::Index k = 0; k < 3; ++k) {
            const auto index = static_cast<std::int32_t>(mesh.triangles(k, static_cast<Eigen::Index>(t)));
            std::memcpy(cursor, &index, sizeof index);
            cursor += sizeof index;
        }
    }
    write_file_atomically(path, out);
}

}  // namespace vpod
