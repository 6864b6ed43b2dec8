#include "channels.hpp"

#include "scalar_codec.hpp"
#include "vpod/io/error.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <cstring>
#include <string>

namespace vpod::detail {
namespace {

template <class Destination>
void decode_scalars(const FieldInfo& field, const std::byte* first, std::size_t stride, std::size_t n,
                    bool swap_bytes, Destination* out, std::size_t out_stride) {
    visit_scalar_type(field.kind, field.size, [&](auto tag) {
        using Source = decltype(tag);
        for (std::size_t i = 0; i < n; ++i)
            out[i * out_stride] = static_cast<Destination>(load_raw<Source>(first + i * stride, swap_bytes));
    });
}

// Float must keep a double coordinate to this, or its axis is recentred: from 2^14 m on,
// neighbouring floats lie more than 1 mm apart.
constexpr double kCoordinateTolerance = 0.0005;

double float_rounding_error(double value) { return std::abs(value - static_cast<double>(static_cast<float>(value))); }

/// Whether float keeps `value`: to within the tolerance, or exactly, as the shortest text of a
/// float (how vpod, PCL and most tools write floats as text) that reads back as this double.
bool float_keeps(double value) {
    if (float_rounding_error(value) <= kCoordinateTolerance) return true;
    char text[32];
    const char* end = std::to_chars(text, text + sizeof text, static_cast<float>(value)).ptr;
    double reread = 0;
    std::from_chars(text, end, reread);
    return reread == value;
}

std::string number_text(double value) {
    std::string text;
    append_number(text, value);
    return text;
}

/// The whole metres to subtract from a double coordinate field so that float keeps every value
/// to kCoordinateTolerance: zero when float already keeps them (see float_keeps). Throws
/// IoError for values beyond float's range, or spread too far for any offset to help.
double coordinate_offset(const FieldInfo& field, FieldSource source, std::size_t n, bool swap_bytes,
                         const std::filesystem::path& file) {
    if (field.kind != ScalarKind::Float || field.size != 8) return 0;
    auto value_at = [&](std::size_t i) { return load_raw<double>(source.first + i * source.stride, swap_bytes); };
    double low = std::numeric_limits<double>::infinity(), high = -low;
    bool loses = false;
    for (std::size_t i = 0; i < n; ++i) {
        const double value = value_at(i);
        if (!std::isfinite(value)) continue;  // NaN is a missing point; infinity is refused later
        if (std::abs(value) > std::numeric_limits<float>::max())
            throw IoError(file, "point " + std::to_string(i) + ": double field '" + field.name + "' holds " +
                                    number_text(value) + ", beyond float's range");
        low = std::min(low, value);
        high = std::max(high, value);
        loses = loses || !float_keeps(value);
    }
    if (!loses) return 0;
    const double offset = std::round(low / 2 + high / 2);
    for (std::size_t i = 0; i < n; ++i)
        if (const double value = value_at(i); std::isfinite(value) && float_rounding_error(value - offset) > kCoordinateTolerance)
            throw IoError(file, "double field '" + field.name + "' spans " + number_text(low) + " to " + number_text(high) +
                                    ": vpod holds coordinates as float, which loses millimetres over such a range even "
                                    "recentred");
    return offset;
}

}  // namespace

void decode_fields(PointCloud& cloud, std::span<const FieldInfo> fields, std::span<const FieldTarget> targets,
                   std::span<const FieldSource> sources, bool swap_bytes, const std::filesystem::path& file) {
    const std::size_t n = cloud.size();
    cloud.origin_offset.setZero();
    for (std::size_t f = 0; f < fields.size(); ++f) {
        const Channel channel = targets[f].channel;
        if (channel != Channel::X && channel != Channel::Y && channel != Channel::Z) {
            decode_field(cloud, fields[f], targets[f], sources[f].first, sources[f].stride, swap_bytes);
            continue;
        }
        const auto axis = static_cast<Eigen::Index>(channel) - static_cast<Eigen::Index>(Channel::X);
        const double offset = coordinate_offset(fields[f], sources[f], n, swap_bytes, file);
        if (offset == 0) {
            decode_field(cloud, fields[f], targets[f], sources[f].first, sources[f].stride, swap_bytes);
            continue;
        }
        cloud.origin_offset[axis] = offset;
        float* out = cloud.points.data() + axis;
        for (std::size_t i = 0; i < n; ++i)
            out[3 * i] = static_cast<float>(load_raw<double>(sources[f].first + i * sources[f].stride, swap_bytes) - offset);
    }
}

void allocate_channels(PointCloud& cloud, std::span<const FieldInfo> fields,
                       std::span<const FieldTarget> targets, std::size_t point_count) {
    const auto n = static_cast<Eigen::Index>(point_count);
    cloud.points.resize(3, n);
    for (std::size_t f = 0; f < fields.size(); ++f) {
        switch (targets[f].channel) {
            case Channel::NormalX: cloud.normals.resize(3, n); break;
            case Channel::Curvature: cloud.curvature.resize(point_count); break;
            case Channel::Rgba:
                cloud.rgba.resize(point_count);
                cloud.rgba_has_alpha = fields[f].name == "rgba" || fields[f].name == "alpha";
                break;
            case Channel::Intensity: cloud.intensity.resize(point_count); break;
            case Channel::Label: cloud.label.resize(point_count); break;
            case Channel::Extra: {
                if (cloud.extra_fields.size() <= targets[f].extra_index)
                    cloud.extra_fields.resize(targets[f].extra_index + 1);
                ExtraField& extra = cloud.extra_fields[targets[f].extra_index];
                extra.info = fields[f];
                extra.values.resize(point_count * fields[f].size * fields[f].count);
                break;
            }
            default: break;
        }
    }
}

void decode_field(PointCloud& cloud, const FieldInfo& field, FieldTarget target, const std::byte* first,
                  std::size_t stride, bool swap_bytes) {
    const std::size_t n = cloud.size();
    switch (target.channel) {
        case Channel::X:
        case Channel::Y:
        case Channel::Z: {
            const auto axis = static_cast<std::size_t>(target.channel) - static_cast<std::size_t>(Channel::X);
            decode_scalars(field, first, stride, n, swap_bytes, cloud.points.data() + axis, 3);
            break;
        }
        case Channel::NormalX:
        case Channel::NormalY:
        case Channel::NormalZ: {
            const auto axis =
                static_cast<std::size_t>(target.channel) - static_cast<std::size_t>(Channel::NormalX);
            decode_scalars(field, first, stride, n, swap_bytes, cloud.normals.data() + axis, 3);
            break;
        }
        case Channel::Curvature: decode_scalars(field, first, stride, n, swap_bytes, cloud.curvature.data(), 1); break;
        case Channel::Intensity: decode_scalars(field, first, stride, n, swap_bytes, cloud.intensity.data(), 1); break;
        case Channel::Label: decode_scalars(field, first, stride, n, swap_bytes, cloud.label.data(), 1); break;
        case Channel::Rgba:
            for (std::size_t i = 0; i < n; ++i) cloud.rgba[i] = load_bits32(first + i * stride, swap_bytes);
            break;
        case Channel::Extra: {
            ExtraField& extra = cloud.extra_fields[target.extra_index];
            const std::size_t point_bytes = std::size_t{field.size} * field.count;
            std::byte* out = extra.values.data();
            for (std::size_t i = 0; i < n; ++i) {
                const std::byte* in = first + i * stride;
                if (!swap_bytes) {
                    std::memcpy(out + i * point_bytes, in, point_bytes);
                    continue;
                }
                for (std::size_t e = 0; e < point_bytes; e += field.size)
                    for (std::size_t b = 0; b < field.size; ++b)
                        out[i * point_bytes + e + b] = in[e + field.size - 1 - b];
            }
            break;
        }
        case Channel::Skip: break;
    }
}

std::vector<FieldTarget> canonical_targets(const PointCloud& cloud) {
    std::vector<FieldTarget> targets = {{Channel::X}, {Channel::Y}, {Channel::Z}};
    if (cloud.has_normals()) targets.insert(targets.end(), {{Channel::NormalX}, {Channel::NormalY}, {Channel::NormalZ}});
    if (cloud.has_curvature()) targets.push_back({Channel::Curvature});
    if (cloud.has_rgba()) targets.push_back({Channel::Rgba});
    if (cloud.has_intensity()) targets.push_back({Channel::Intensity});
    if (cloud.has_label()) targets.push_back({Channel::Label});
    for (std::size_t e = 0; e < cloud.extra_fields.size(); ++e) targets.push_back({Channel::Extra, e});
    return targets;
}

void encode_field(const PointCloud& cloud, const FieldInfo& field, FieldTarget target, std::byte* first,
                  std::size_t stride) {
    const std::size_t n = cloud.size();
    auto store = [&](const auto* values, std::size_t value_stride) {
        for (std::size_t i = 0; i < n; ++i)
            std::memcpy(first + i * stride, values + i * value_stride, sizeof(*values));
    };
    switch (target.channel) {
        case Channel::X:
        case Channel::Y:
        case Channel::Z: {
            const auto axis = static_cast<Eigen::Index>(target.channel) - static_cast<Eigen::Index>(Channel::X);
            if (field.size != 8) {
                store(cloud.points.data() + axis, 3);
                break;
            }
            // A recentred cloud (fields() declares its coordinates double) gets its offset back.
            for (std::size_t i = 0; i < n; ++i) {
                const double value = double{cloud.points(axis, static_cast<Eigen::Index>(i))} + cloud.origin_offset[axis];
                std::memcpy(first + i * stride, &value, sizeof value);
            }
            break;
        }
        case Channel::NormalX:
        case Channel::NormalY:
        case Channel::NormalZ:
            store(cloud.normals.data() +
                      (static_cast<std::size_t>(target.channel) - static_cast<std::size_t>(Channel::NormalX)),
                  3);
            break;
        case Channel::Curvature: store(cloud.curvature.data(), 1); break;
        case Channel::Intensity: store(cloud.intensity.data(), 1); break;
        case Channel::Label: store(cloud.label.data(), 1); break;
        case Channel::Rgba: store(cloud.rgba.data(), 1); break;
        case Channel::Extra: {
            const std::size_t point_bytes = std::size_t{field.size} * field.count;
            const std::byte* values = cloud.extra_fields[target.extra_index].values.data();
            for (std::size_t i = 0; i < n; ++i) std::memcpy(first + i * stride, values + i * point_bytes, point_bytes);
            break;
        }
        case Channel::Skip: break;
    }
}

void check_coordinates(const PointCloud& cloud, const std::filesystem::path& file) {
    // A branch-free scan of the bit patterns vectorises; the slow search runs only on failure.
    const float* xyz = cloud.points.data();
    const std::size_t count = 3 * cloud.size();
    auto is_infinite = [](float value) { return (std::bit_cast<std::uint32_t>(value) & 0x7fffffffu) == 0x7f800000u; };
    std::uint32_t infinite = 0;  // an integer reduction, which GCC vectorises (a bool one it does not)
    for (std::size_t i = 0; i < count; ++i) infinite |= static_cast<std::uint32_t>(is_infinite(xyz[i]));
    if (infinite == 0) return;
    for (std::size_t i = 0; i < count; ++i)
        if (is_infinite(xyz[i]))
            throw IoError(file, "point " + std::to_string(i / 3) + " has an infinite coordinate");
}

}  // namespace vpod::detail
