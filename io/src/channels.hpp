#pragma once
// Filling a PointCloud's channels from decoded file fields: the part every cloud reader shares.

#include "vpod/io/point_cloud.hpp"

#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

namespace vpod::detail {

enum class Channel { X, Y, Z, NormalX, NormalY, NormalZ, Curvature, Rgba, Intensity, Label, Extra, Skip };

/// Where one file field goes. Extra fields are numbered in file order.
struct FieldTarget {
    Channel channel = Channel::Skip;
    std::size_t extra_index = 0;
};

/// Sizes `cloud` for `point_count` points and creates the channels `targets` name.
void allocate_channels(PointCloud& cloud, std::span<const FieldInfo> fields,
                       std::span<const FieldTarget> targets, std::size_t point_count);

/// Decodes one field of every point from rows `stride` bytes apart, the first at `first`.
void decode_field(PointCloud& cloud, const FieldInfo& field, FieldTarget target, const std::byte* first,
                  std::size_t stride, bool swap_bytes);

/// Where one field's values lie: the first point's at `first`, each next one `stride` bytes on.
struct FieldSource {
    const std::byte* first = nullptr;
    std::size_t stride = 0;
};

/// Decodes every field of `cloud` (sized by allocate_channels) from its source. An axis of
/// double coordinates that float would round by more than 0.5 mm is recentred instead: the whole
/// metres subtracted go to cloud.origin_offset (and come off the viewpoint the caller sets
/// afterwards). Throws IoError naming `file` when they span too far for even that.
void decode_fields(PointCloud& cloud, std::span<const FieldInfo> fields, std::span<const FieldTarget> targets,
                   std::span<const FieldSource> sources, bool swap_bytes, const std::filesystem::path& file);

/// The targets of cloud.fields(), in that order.
std::vector<FieldTarget> canonical_targets(const PointCloud& cloud);

/// Encodes one canonical field (as cloud.fields() declares it) of every point into rows `stride`
/// bytes apart, the first at `first`: the inverse of decode_field.
void encode_field(const PointCloud& cloud, const FieldInfo& field, FieldTarget target, std::byte* first,
                  std::size_t stride);

/// Throws IoError naming `file` if a point has an infinite coordinate.
void check_coordinates(const PointCloud& cloud, const std::filesystem::path& file);

}  // namespace vpod::detail
