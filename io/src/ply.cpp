// PLY 1.0 (ascii, binary_little_endian, binary_big_endian) as PCL, CloudCompare and MeshLab
// write and read it. The cloud is the vertex element; vpod keeps its viewpoint and organized
// shape in "comment vpod ..." lines, which other programs ignore.

#include "channels.hpp"
#include "formats.hpp"
#include "file_bytes.hpp"
#include "ply_format.hpp"
#include "scalar_codec.hpp"
#include "text_scan.hpp"
#include "vpod/io/error.hpp"

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vpod::detail {
namespace {

struct PlyTypeName {
    std::string_view name;
    ScalarKind kind;
    std::uint8_t size;
};

// The first name of each type is the one vpod writes: the original 1.0 names, which every
// reader knows; the sized aliases came later.
constexpr std::array<PlyTypeName, 16> kPlyTypes = {{
    {"char", ScalarKind::Signed, 1},
    {"uchar", ScalarKind::Unsigned, 1},
    {"short", ScalarKind::Signed, 2},
    {"ushort", ScalarKind::Unsigned, 2},
    {"int", ScalarKind::Signed, 4},
    {"uint", ScalarKind::Unsigned, 4},
    {"float", ScalarKind::Float, 4},
    {"double", ScalarKind::Float, 8},
    {"int8", ScalarKind::Signed, 1},
    {"uint8", ScalarKind::Unsigned, 1},
    {"int16", ScalarKind::Signed, 2},
    {"uint16", ScalarKind::Unsigned, 2},
    {"int32", ScalarKind::Signed, 4},
    {"uint32", ScalarKind::Unsigned, 4},
    {"float32", ScalarKind::Float, 4},
    {"float64", ScalarKind::Float, 8},
}};

const PlyTypeName* find_ply_type(std::string_view name) {
    for (const PlyTypeName& type : kPlyTypes)
        if (type.name == name) return &type;
    return nullptr;
}

/// The name vpod writes for a scalar type; empty for the 8-byte integers PLY cannot hold.
std::string_view ply_type_name(ScalarKind kind, unsigned size) {
    for (const PlyTypeName& type : kPlyTypes)
        if (type.kind == kind && type.size == size) return type.name;
    return {};
}

/// Reads an integer element; callers have made sure the type is not floating point.
std::int64_t load_integer(const std::byte* source, ScalarKind kind, unsigned size, bool swap_bytes) {
    return visit_scalar_type(kind, size, [&](auto tag) {
        return static_cast<std::int64_t>(load_raw<decltype(tag)>(source, swap_bytes));
    });
}

class PlyHeaderParser {
public:
    PlyHeaderParser(std::string_view text, const std::filesystem::path& file) : lines_(text), file_(file) {}

    PlyHeader parse() {
        std::string_view line;
        if (!lines_.next(line) || line != "ply")
            throw IoError(file_, "not a PLY file (the first line is not 'ply')");
        bool has_format = false;
        while (lines_.next(line)) {
            std::string_view rest = line;
            const std::string_view keyword = next_token(rest);
            if (keyword.empty() || keyword == "obj_info") continue;
            if (keyword == "comment") {
                const std::size_t start = rest.find_first_not_of(" \t");
                header_.comments.emplace_back(start == std::string_view::npos ? std::string_view{}
                                                                              : rest.substr(start));
                continue;
            }
            if (keyword == "format") {
                if (has_format) fail("second format line");
                parse_format(rest);
                has_format = true;
            } else if (keyword == "element") {
                if (!has_format) fail("element before the format line");
                parse_element_line(rest);
            } else if (keyword == "property") {
                if (header_.elements.empty()) fail("property before any element");
                parse_property(rest);
            } else if (keyword == "end_header") {
                if (!has_format) fail("header has no format line");
                for (const PlyElement& element : header_.elements)
                    if (element.count > 0 && element.properties.empty())
                        fail("element '" + element.name + "' has " + std::to_string(element.count) +
                             " entries but no properties");
                header_.body_offset = lines_.position();
                header_.header_lines = lines_.line_number();
                return std::move(header_);
            } else {
                fail("unknown header line " + quote(line));
            }
            if (!next_token(rest).empty())
                fail("unexpected text after " + std::string(keyword) + ": " + quote(line));
        }
        fail("header has no end_header line (truncated or not a PLY file)");
    }

private:
    [[noreturn]] void fail(const std::string& problem) const {
        throw IoError(file_, "PLY header line " + std::to_string(lines_.line_number()) + ": " + problem);
    }

    void parse_format(std::string_view& rest) {
        const std::string_view encoding = next_token(rest);
        if (encoding == "ascii")
            header_.encoding = PlyEncoding::Ascii;
        else if (encoding == "binary_little_endian")
            header_.encoding = PlyEncoding::BinaryLittleEndian;
        else if (encoding == "binary_big_endian")
            header_.encoding = PlyEncoding::BinaryBigEndian;
        else
            fail("format " + quote(encoding) + " is not ascii, binary_little_endian or binary_big_endian");
        const std::string_view version = next_token(rest);
        if (version != "1.0") fail("format version " + quote(version) + " is not 1.0");
    }

    void parse_element_line(std::string_view& rest) {
        PlyElement element;
        element.name = next_token(rest);
        if (element.name.empty()) fail("element without a name");
        if (header_.find(element.name)) fail("element '" + element.name + "' is declared twice");
        const std::string_view count = next_token(rest);
        if (!parse_number(count, element.count))
            fail("element '" + element.name + "' count " + quote(count) + " is not a non-negative integer");
        header_.elements.push_back(std::move(element));
    }

    const PlyTypeName& parse_type(std::string_view token) const {
        const PlyTypeName* type = find_ply_type(token);
        if (type == nullptr) fail("unknown property type " + quote(token));
        return *type;
    }

    void parse_property(std::string_view& rest) {
        PlyElement& element = header_.elements.back();
        PlyProperty property;
        std::string_view type = next_token(rest);
        if (type == "list") {
            property.is_list = true;
            const PlyTypeName& length = parse_type(next_token(rest));
            if (length.kind == ScalarKind::Float)
                fail("list length type '" + std::string(length.name) + "' is not an integer");
            property.length_kind = length.kind;
            property.length_size = length.size;
            type = next_token(rest);
        }
        const PlyTypeName& value = parse_type(type);
        property.kind = value.kind;
        property.size = value.size;
        property.name = next_token(rest);
        if (property.name.empty()) fail("property without a name");
        if (element.find(property.name))
            fail("property '" + property.name + "' of element '" + element.name + "' is declared twice");
        element.properties.push_back(std::move(property));
    }

    LineScanner lines_;
    const std::filesystem::path& file_;
    PlyHeader header_;
};

}  // namespace

std::optional<std::size_t> PlyElement::find(std::string_view property_name) const {
    for (std::size_t p = 0; p < properties.size(); ++p)
        if (properties[p].name == property_name) return p;
    return std::nullopt;
}

std::optional<std::size_t> PlyHeader::find(std::string_view element_name) const {
    for (std::size_t e = 0; e < elements.size(); ++e)
        if (elements[e].name == element_name) return e;
    return std::nullopt;
}

PlyHeader parse_ply_header(std::span<const std::byte> bytes, const std::filesystem::path& file) {
    return PlyHeaderParser(as_text(bytes), file).parse();
}

PlyBodyReader::PlyBodyReader(std::span<const std::byte> bytes, const PlyHeader& header,
                             const std::filesystem::path& file)
    : bytes_(bytes),
      header_(header),
      file_(file),
      position_(header.body_offset),
      lines_(as_text(bytes), header.body_offset) {}

void PlyBodyReader::fail(const std::string& problem) const { throw IoError(file_, "PLY data: " + problem); }

PlyRows PlyBodyReader::read_next(bool keep_scalars, std::optional<std::size_t> collected_list) {
    if (next_element_ == header_.elements.size()) throw std::logic_error("PlyBodyReader: no element left");
    const PlyElement& element = header_.elements[next_element_++];
    if (collected_list && element.properties[*collected_list].kind == ScalarKind::Float)
        fail("list '" + element.properties[*collected_list].name + "' of element '" + element.name +
             "' holds floating-point values, not indices");
    PlyRows rows;
    rows.offsets.assign(element.properties.size(), 0);
    for (std::size_t p = 0; p < element.properties.size(); ++p) {
        if (element.properties[p].is_list) continue;
        rows.offsets[p] = rows.stride;
        rows.stride += element.properties[p].size;
    }
    if (collected_list) rows.list_begins.push_back(0);
    if (header_.encoding == PlyEncoding::Ascii)
        read_ascii(element, keep_scalars, collected_list, rows);
    else
        read_binary(element, keep_scalars, collected_list, rows);
    return rows;
}

void PlyBodyReader::read_binary(const PlyElement& element, bool keep_scalars,
                                std::optional<std::size_t> collected_list, PlyRows& rows) {
    rows.swap_bytes =
        (header_.encoding == PlyEncoding::BinaryBigEndian) != (std::endian::native == std::endian::big);
    std::size_t minimum_row = 0;
    bool has_lists = false;
    for (const PlyProperty& property : element.properties) {
        minimum_row += property.is_list ? property.length_size : property.size;
        has_lists = has_lists || property.is_list;
    }
    const std::size_t left = bytes_.size() - position_;
    if (minimum_row > 0 && element.count > left / minimum_row)
        fail("element '" + element.name + "' claims " + std::to_string(element.count) +
             " entries of at least " + std::to_string(minimum_row) + " bytes but " + std::to_string(left) +
             " bytes are left (truncated)");
    const auto count = static_cast<std::size_t>(element.count);
    if (!has_lists) {
        rows.first = bytes_.data() + position_;
        position_ += count * rows.stride;
        return;
    }
    if (keep_scalars) rows.storage.resize(count * rows.stride);
    auto truncated = [&](std::size_t row) {
        fail("element '" + element.name + "' entry " + std::to_string(row) +
             " runs past the end of the file (truncated)");
    };
    for (std::size_t row = 0; row < count; ++row) {
        std::byte* out = keep_scalars ? rows.storage.data() + row * rows.stride : nullptr;
        for (std::size_t p = 0; p < element.properties.size(); ++p) {
            const PlyProperty& property = element.properties[p];
            if (!property.is_list) {
                if (bytes_.size() - position_ < property.size) truncated(row);
                if (out != nullptr)
                    std::memcpy(out + rows.offsets[p], bytes_.data() + position_, property.size);
                position_ += property.size;
                continue;
            }
            if (bytes_.size() - position_ < property.length_size) truncated(row);
            const std::int64_t length = load_integer(bytes_.data() + position_, property.length_kind,
                                                     property.length_size, rows.swap_bytes);
            position_ += property.length_size;
            if (length < 0)
                fail("element '" + element.name + "' entry " + std::to_string(row) +
                     " has a list of negative length " + std::to_string(length));
            if (static_cast<std::uint64_t>(length) > (bytes_.size() - position_) / property.size)
                fail("element '" + element.name + "' entry " + std::to_string(row) + " has a list of " +
                     std::to_string(length) + " items that runs past the end of the file (truncated)");
            const auto items = static_cast<std::size_t>(length);
            if (collected_list == p)
                for (std::size_t i = 0; i < items; ++i)
                    rows.list_items.push_back(load_integer(bytes_.data() + position_ + i * property.size,
                                                           property.kind, property.size, rows.swap_bytes));
            position_ += items * property.size;
        }
        if (collected_list) rows.list_begins.push_back(rows.list_items.size());
    }
    if (keep_scalars) rows.first = rows.storage.data();
}

void PlyBodyReader::read_ascii(const PlyElement& element, bool keep_scalars,
                               std::optional<std::size_t> collected_list, PlyRows& rows) {
    const std::size_t left = bytes_.size() - lines_.position();
    // Each value takes at least a character and a separator (the file's last value, no separator).
    if (element.count > 0 && element.count > (left + 1) / (2 * element.properties.size()))
        fail("element '" + element.name + "' claims " + std::to_string(element.count) + " entries of " +
             std::to_string(element.properties.size()) + " values but only " + std::to_string(left) +
             " bytes are left (truncated)");
    const auto count = static_cast<std::size_t>(element.count);
    if (keep_scalars) rows.storage.resize(count * rows.stride);
    std::byte scratch[8];
    std::string_view line, rest, token;
    auto fail_line = [&](std::size_t row, const std::string& problem) {
        fail("line " + std::to_string(header_.header_lines + lines_.line_number()) + " (element '" +
             element.name + "' entry " + std::to_string(row) + "): " + problem);
    };
    for (std::size_t row = 0; row < count; ++row) {
        do {
            if (!lines_.next(line))
                fail("element '" + element.name + "' ends after " + std::to_string(row) + " of " +
                     std::to_string(count) + " entries (truncated)");
            rest = line;
            token = next_token(rest);
        } while (token.empty());
        std::byte* out = keep_scalars ? rows.storage.data() + row * rows.stride : nullptr;
        auto parse_value = [&](ScalarKind kind, unsigned size, std::byte* destination,
                               std::string_view what) {
            if (token.empty()) fail_line(row, "too few values");
            if (!parse_element(token, kind, size, destination))
                fail_line(row, quote(token) + " is not a valid value for " + std::string(what));
            token = next_token(rest);
        };
        for (std::size_t p = 0; p < element.properties.size(); ++p) {
            const PlyProperty& property = element.properties[p];
            if (!property.is_list) {
                parse_value(property.kind, property.size, out != nullptr ? out + rows.offsets[p] : scratch,
                            "property '" + property.name + "'");
                continue;
            }
            parse_value(property.length_kind, property.length_size, scratch,
                        "the length of list '" + property.name + "'");
            const std::int64_t length =
                load_integer(scratch, property.length_kind, property.length_size, false);
            if (length < 0) fail_line(row, "list '" + property.name + "' has a negative length");
            // Stops at the first missing value, so a huge length costs no more than the line.
            for (std::int64_t i = 0; i < length; ++i) {
                parse_value(property.kind, property.size, scratch, "an item of list '" + property.name + "'");
                if (collected_list == p)
                    rows.list_items.push_back(load_integer(scratch, property.kind, property.size, false));
            }
        }
        if (!token.empty()) fail_line(row, "too many values");
        if (collected_list) rows.list_begins.push_back(rows.list_items.size());
    }
    if (keep_scalars) rows.first = rows.storage.data();
}

namespace {

/// Where each scalar vertex property goes in the cloud.
struct VertexLayout {
    std::vector<FieldInfo> fields;               ///< the scalar vertex properties, in file order
    std::vector<std::size_t> property_of_field;  ///< index into the element's properties
    std::vector<FieldTarget> targets;
    /// Fields of the red, green, blue and alpha bytes, packed by hand into rgba.
    std::optional<std::size_t> red, green, blue, alpha;
};

VertexLayout vertex_layout(const PlyElement& vertex, const std::filesystem::path& file) {
    VertexLayout layout;
    auto scalar = [&](std::string_view name) {
        const std::optional<std::size_t> p = vertex.find(name);
        return p && !vertex.properties[*p].is_list;
    };
    auto is_uchar = [&](std::string_view name) {
        const std::optional<std::size_t> p = vertex.find(name);
        return p && !vertex.properties[*p].is_list && vertex.properties[*p].kind == ScalarKind::Unsigned &&
               vertex.properties[*p].size == 1;
    };
    for (std::string_view axis : {"x", "y", "z"})
        if (!scalar(axis))
            throw IoError(file, "PLY vertex element has no scalar property '" + std::string(axis) + "'");

    using NormalNames = std::array<std::string_view, 3>;
    NormalNames normal_names{};
    for (const NormalNames& candidate :
         {NormalNames{"nx", "ny", "nz"}, NormalNames{"normal_x", "normal_y", "normal_z"}})
        if (normal_names[0].empty() && scalar(candidate[0]) && scalar(candidate[1]) && scalar(candidate[2]))
            normal_names = candidate;
    const bool has_colour = is_uchar("red") && is_uchar("green") && is_uchar("blue");
    const bool has_alpha = has_colour && is_uchar("alpha");
    std::string_view intensity_name;
    for (std::string_view candidate : {"intensity", "scalar_intensity", "scalar_Intensity"})
        if (intensity_name.empty() && scalar(candidate)) intensity_name = candidate;

    std::size_t extras = 0;
    for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
        const PlyProperty& property = vertex.properties[p];
        if (property.is_list) continue;
        const std::string_view name = property.name;
        const std::size_t field = layout.fields.size();
        Channel channel = Channel::Extra;
        if (name == "x")
            channel = Channel::X;
        else if (name == "y")
            channel = Channel::Y;
        else if (name == "z")
            channel = Channel::Z;
        else if (!normal_names[0].empty() && name == normal_names[0])
            channel = Channel::NormalX;
        else if (!normal_names[0].empty() && name == normal_names[1])
            channel = Channel::NormalY;
        else if (!normal_names[0].empty() && name == normal_names[2])
            channel = Channel::NormalZ;
        else if (name == "curvature")
            channel = Channel::Curvature;
        else if (!intensity_name.empty() && name == intensity_name)
            channel = Channel::Intensity;
        else if (name == "label" && property.kind != ScalarKind::Float)
            channel = Channel::Label;
        else if (has_colour &&
                 (name == "red" || name == "green" || name == "blue" || (has_alpha && name == "alpha"))) {
            channel = Channel::Skip;
            (name == "red"     ? layout.red
             : name == "green" ? layout.green
             : name == "blue"  ? layout.blue
                               : layout.alpha) = field;
        }
        layout.fields.push_back({property.name, property.kind, property.size, 1});
        layout.property_of_field.push_back(p);
        layout.targets.push_back({channel, channel == Channel::Extra ? extras++ : 0});
    }
    return layout;
}

/// Applies the "comment vpod viewpoint ..." and "comment vpod organized ..." lines.
void apply_vpod_comments(const PlyHeader& header, PointCloud& cloud, const std::filesystem::path& file) {
    for (const std::string& comment : header.comments) {
        std::string_view rest = comment;
        if (next_token(rest) != "vpod") continue;
        const std::string_view topic = next_token(rest);
        if (topic == "viewpoint") {
            if (const std::string problem = parse_viewpoint(rest, cloud.viewpoint); !problem.empty())
                throw IoError(file, "PLY comment 'vpod viewpoint': " + problem);
            cloud.viewpoint.origin -= cloud.origin_offset;
        } else if (topic == "organized") {
            std::uint32_t width = 0, height = 0;
            if (!parse_number(next_token(rest), width) || !parse_number(next_token(rest), height))
                throw IoError(file,
                              "PLY comment 'vpod organized' needs a width and a height: " + quote(comment));
            if (std::uint64_t{width} * height != cloud.size())
                throw IoError(file, "PLY comment 'vpod organized " + std::to_string(width) + " " +
                                        std::to_string(height) + "' disagrees with the " +
                                        std::to_string(cloud.size()) + " vertices");
            cloud.width = width;
            cloud.height = height;
        }
    }
}

struct OutputProperty {
    std::string_view name;
    ScalarKind kind;
    std::uint8_t size;
    FieldTarget target;
    unsigned colour_shift = 0;  ///< for Channel::Rgba: where the byte sits in 0xAARRGGBB
};

std::vector<OutputProperty> output_properties(const PointCloud& cloud) {
    // A recentred cloud's coordinates are written as double, its offset added back.
    const std::uint8_t coordinate_size = cloud.origin_offset.isZero() ? 4 : 8;
    std::vector<OutputProperty> out = {{"x", ScalarKind::Float, coordinate_size, {Channel::X}},
                                       {"y", ScalarKind::Float, coordinate_size, {Channel::Y}},
                                       {"z", ScalarKind::Float, coordinate_size, {Channel::Z}}};
    if (cloud.has_normals())
        out.insert(out.end(), {{"nx", ScalarKind::Float, 4, {Channel::NormalX}},
                               {"ny", ScalarKind::Float, 4, {Channel::NormalY}},
                               {"nz", ScalarKind::Float, 4, {Channel::NormalZ}}});
    if (cloud.has_rgba()) {
        out.insert(out.end(), {{"red", ScalarKind::Unsigned, 1, {Channel::Rgba}, 16},
                               {"green", ScalarKind::Unsigned, 1, {Channel::Rgba}, 8},
                               {"blue", ScalarKind::Unsigned, 1, {Channel::Rgba}, 0}});
        if (cloud.rgba_has_alpha) out.push_back({"alpha", ScalarKind::Unsigned, 1, {Channel::Rgba}, 24});
    }
    if (cloud.has_intensity()) out.push_back({"intensity", ScalarKind::Float, 4, {Channel::Intensity}});
    if (cloud.has_curvature()) out.push_back({"curvature", ScalarKind::Float, 4, {Channel::Curvature}});
    if (cloud.has_label()) out.push_back({"label", ScalarKind::Unsigned, 4, {Channel::Label}});
    for (std::size_t e = 0; e < cloud.extra_fields.size(); ++e) {
        const FieldInfo& info = cloud.extra_fields[e].info;
        bool taken = false;
        for (const OutputProperty& property : out) taken = taken || property.name == info.name;
        // Extras PLY cannot type, or whose name a standard property already uses (a file with
        // two properties of one name is unreadable), are left out.
        if (info.count != 1 || ply_type_name(info.kind, info.size).empty() || taken) continue;
        out.push_back({info.name, info.kind, info.size, {Channel::Extra, e}});
    }
    return out;
}

}  // namespace

std::string encode_ply(const PointCloud& cloud, CloudFormat format) {
    // The binary rows are built in memory order and written as binary_little_endian.
    static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian host");
    const std::vector<OutputProperty> properties = output_properties(cloud);
    const std::size_t n = cloud.size();

    std::string out = "ply\nformat ";
    out += format == CloudFormat::PlyAscii ? "ascii 1.0\n" : "binary_little_endian 1.0\n";
    out += "comment written by vpod\ncomment vpod viewpoint";
    append_viewpoint(out, cloud.viewpoint, cloud.origin_offset);
    out += '\n';
    if (cloud.height > 1)
        out += "comment vpod organized " + std::to_string(cloud.width) + " " + std::to_string(cloud.height) +
               "\n";
    out += "element vertex " + std::to_string(n) + "\n";
    for (const OutputProperty& property : properties)
        ((out += "property ") += ply_type_name(property.kind, property.size)) +=
            " " + std::string(property.name) + "\n";
    out += "end_header\n";

    std::size_t row_size = 0;
    for (const OutputProperty& property : properties) row_size += property.size;
    std::vector<std::byte> rows(n * row_size);
    std::size_t offset = 0;
    // No points, no bytes: rows.data() may be null, and offsetting null is undefined.
    if (n > 0) {
        for (const OutputProperty& property : properties) {
            if (property.target.channel == Channel::Rgba) {
                for (std::size_t i = 0; i < n; ++i)
                    rows[i * row_size + offset] = static_cast<std::byte>(cloud.rgba[i] >> property.colour_shift);
            } else {
                const FieldInfo field{std::string(property.name), property.kind, property.size, 1};
                encode_field(cloud, field, property.target, rows.data() + offset, row_size);
            }
            offset += property.size;
        }
    }

    if (format != CloudFormat::PlyAscii) {
        out.append(reinterpret_cast<const char*>(rows.data()), rows.size());
        return out;
    }
    std::vector<FieldInfo> row_fields;
    for (const OutputProperty& property : properties)
        row_fields.push_back({std::string(property.name), property.kind, property.size, 1});
    append_ascii_rows(out, rows.data(), n, row_fields);
    return out;
}

}  // namespace vpod::detail

namespace vpod {

CloudFile parse_ply(std::span<const std::byte> bytes, const std::filesystem::path& file,
                    const ReadOptions& options) {
    using namespace detail;
    const PlyHeader header = parse_ply_header(bytes, file);
    const std::optional<std::size_t> vertex_index = header.find("vertex");
    if (!vertex_index) throw IoError(file, "PLY file has no vertex element");
    const PlyElement& vertex = header.elements[*vertex_index];
    if (vertex.count > options.max_points)
        throw IoError(file, "PLY claims " + std::to_string(vertex.count) + " vertices, more than the limit of " +
                                std::to_string(options.max_points) + " points");
    const VertexLayout layout = vertex_layout(vertex, file);

    // Elements after the vertices are not read: the cloud needs nothing from them.
    PlyBodyReader body(bytes, header, file);
    for (std::size_t e = 0; e < *vertex_index; ++e) body.read_next(false);
    const PlyRows rows = body.read_next(true);

    CloudFile result;
    result.format = header.encoding == PlyEncoding::Ascii ? CloudFormat::PlyAscii : CloudFormat::PlyBinary;
    result.fields = layout.fields;
    PointCloud& cloud = result.cloud;
    const auto n = static_cast<std::size_t>(vertex.count);
    if (n > 0xffffffffu) throw IoError(file, "PLY vertex count " + std::to_string(n) + " exceeds 4294967295");
    allocate_channels(cloud, layout.fields, layout.targets, n);
    if (n > 0) {
        auto field_start = [&](std::size_t field) {
            return rows.first + rows.offsets[layout.property_of_field[field]];
        };
        std::vector<FieldSource> sources;
        for (std::size_t f = 0; f < layout.fields.size(); ++f) sources.push_back({field_start(f), rows.stride});
        decode_fields(cloud, layout.fields, layout.targets, sources, rows.swap_bytes, file);
        if (layout.red) {
            cloud.rgba.resize(n);
            cloud.rgba_has_alpha = layout.alpha.has_value();
            const std::byte* red = field_start(*layout.red);
            const std::byte* green = field_start(*layout.green);
            const std::byte* blue = field_start(*layout.blue);
            const std::byte* alpha = layout.alpha ? field_start(*layout.alpha) : nullptr;
            for (std::size_t i = 0; i < n; ++i) {
                const std::size_t at = i * rows.stride;
                const std::uint32_t a = alpha != nullptr ? std::to_integer<std::uint32_t>(alpha[at]) : 0xffu;
                cloud.rgba[i] = a << 24 | std::to_integer<std::uint32_t>(red[at]) << 16 |
                                std::to_integer<std::uint32_t>(green[at]) << 8 |
                                std::to_integer<std::uint32_t>(blue[at]);
            }
        }
    }
    check_coordinates(cloud, file);
    cloud.width = static_cast<std::uint32_t>(n);
    cloud.height = 1;
    apply_vpod_comments(header, cloud, file);
    return result;
}

}  // namespace vpod
