#pragma once
// Conversion between file elements (kind x size, either byte order) and numbers.

#include "text_scan.hpp"
#include "vpod/io/point_cloud.hpp"

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>

namespace vpod::detail {

inline bool is_valid_scalar(ScalarKind kind, unsigned size) {
    switch (kind) {
        case ScalarKind::Float: return size == 4 || size == 8;
        case ScalarKind::Signed:
        case ScalarKind::Unsigned: return size == 1 || size == 2 || size == 4 || size == 8;
    }
    return false;
}

template <class T>
T load_raw(const std::byte* source, bool swap_bytes) {
    if (!swap_bytes) {
        T value;
        std::memcpy(&value, source, sizeof value);
        return value;
    }
    unsigned char reversed[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i)
        reversed[i] = static_cast<unsigned char>(source[sizeof(T) - 1 - i]);
    T value;
    std::memcpy(&value, reversed, sizeof value);
    return value;
}

/// Calls `visit(T{})` with the C++ type of a valid (kind, size) pair.
template <class Visitor>
decltype(auto) visit_scalar_type(ScalarKind kind, unsigned size, Visitor&& visit) {
    if (kind == ScalarKind::Float) {
        if (size == 8) return visit(double{});
        return visit(float{});
    }
    if (kind == ScalarKind::Signed) {
        switch (size) {
            case 1: return visit(std::int8_t{});
            case 2: return visit(std::int16_t{});
            case 4: return visit(std::int32_t{});
            default: return visit(std::int64_t{});
        }
    }
    switch (size) {
        case 1: return visit(std::uint8_t{});
        case 2: return visit(std::uint16_t{});
        case 4: return visit(std::uint32_t{});
        default: return visit(std::uint64_t{});
    }
}

/// Reads one element of a valid (kind, size) as double.
inline double load_scalar(const std::byte* source, ScalarKind kind, unsigned size, bool swap_bytes = false) {
    return visit_scalar_type(kind, size, [&](auto tag) {
        return static_cast<double>(load_raw<decltype(tag)>(source, swap_bytes));
    });
}

/// Reads 4 bytes as a bit pattern, whatever their declared kind (packed colours).
inline std::uint32_t load_bits32(const std::byte* source, bool swap_bytes = false) {
    return load_raw<std::uint32_t>(source, swap_bytes);
}

/// Parses a text token as one element of a valid (kind, size) and stores it in native byte order.
/// Integers must be whole and in range; floats accept nan and inf.
inline bool parse_element(std::string_view token, ScalarKind kind, unsigned size, std::byte* out) {
    return visit_scalar_type(kind, size, [&](auto tag) {
        decltype(tag) value{};
        if (!parse_number(token, value)) return false;
        std::memcpy(out, &value, sizeof value);
        return true;
    });
}

/// Appends one native-order element of a valid (kind, size) as shortest round-trip text.
inline void append_element(std::string& out, const std::byte* element, ScalarKind kind, unsigned size) {
    visit_scalar_type(kind, size, [&](auto tag) { append_number(out, load_raw<decltype(tag)>(element, false)); });
}

/// Appends `count` native-order rows of `fields` as text: one row a line, every element
/// separated by a space (PCD ascii and PLY ascii bodies).
inline void append_ascii_rows(std::string& out, const std::byte* rows, std::size_t count,
                              std::span<const FieldInfo> fields) {
    std::size_t row_size = 0, elements = 0;
    for (const FieldInfo& field : fields) {
        row_size += std::size_t{field.size} * field.count;
        elements += field.count;
    }
    out.reserve(out.size() + count * elements * 10);
    for (std::size_t i = 0; i < count; ++i) {
        const std::byte* element = rows + i * row_size;
        bool first = true;
        for (const FieldInfo& field : fields)
            for (std::uint32_t e = 0; e < field.count; ++e, element += field.size) {
                if (!first) out += ' ';
                first = false;
                append_element(out, element, field.kind, field.size);
            }
        out += '\n';
    }
}

/// Appends " tx ty tz qw qx qy qz", shortest round-trip text (PCD VIEWPOINT, PLY comment), for
/// the file's frame: `origin_offset` (PointCloud's) is added back to the origin.
inline void append_viewpoint(std::string& out, const Viewpoint& viewpoint, const Eigen::Vector3d& origin_offset) {
    const Eigen::Vector3d t = viewpoint.origin + origin_offset;
    const Eigen::Quaterniond& q = viewpoint.orientation;
    for (double value : {t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z()}) {
        out += ' ';
        append_number(out, value);
    }
}

/// Reads "tx ty tz qw qx qy qz" from the front of `rest`. Empty on success; otherwise what is
/// wrong, naming the value: fewer than seven numbers, one that is not finite, a zero quaternion.
inline std::string parse_viewpoint(std::string_view& rest, Viewpoint& viewpoint) {
    constexpr const char* kNames[7] = {"origin x", "origin y", "origin z", "orientation w",
                                       "orientation x", "orientation y", "orientation z"};
    double v[7];
    for (int i = 0; i < 7; ++i) {
        const std::string_view token = next_token(rest);
        if (!parse_number(token, v[i]))
            return "needs 7 numbers (tx ty tz qw qx qy qz); its " + std::string(kNames[i]) + " is " + quote(token);
        if (!std::isfinite(v[i])) return std::string(kNames[i]) + " is not finite: " + quote(token);
    }
    const Eigen::Quaterniond orientation(v[3], v[4], v[5], v[6]);
    if (orientation.squaredNorm() == 0) return "orientation is the zero quaternion, which is no rotation";
    viewpoint.origin = {v[0], v[1], v[2]};
    viewpoint.orientation = orientation;
    return {};
}

}  // namespace vpod::detail
