// XYZ / CSV / TXT point text: one point a line, columns split by spaces, tabs, commas or
// semicolons, optionally under a line of column names.

#include "channels.hpp"
#include "file_bytes.hpp"
#include "formats.hpp"
#include "scalar_codec.hpp"
#include "text_scan.hpp"
#include "vpod/io/error.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace vpod::detail {
namespace {

constexpr std::string_view kSeparators = " \t\r,;";
// Every column is stored as one 4-byte value while parsing: float, or uint32 for labels. x y z
// are parsed as double besides, so that coordinates too large for float can be recentred.
constexpr std::size_t kValueSize = 4;
// As many as a PCD may declare; a longer line is refused before its tokens are all stored.
constexpr std::size_t kMaxColumns = 4096;

struct Column {
    FieldInfo info;
    FieldTarget target;
    std::optional<unsigned> colour_shift;  ///< where a colour byte sits in 0xAARRGGBB
};

bool is_comment_or_blank(std::string_view line) {
    const std::size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string_view::npos) return true;
    const std::string_view text = line.substr(start);
    return text.starts_with('#') || text.starts_with("//");
}

std::string lowercase(std::string_view text) {
    std::string out(text);
    std::transform(out.begin(), out.end(), out.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return out;
}

bool is_number(std::string_view token) {
    float value = 0;
    return parse_number(token, value);
}

Column float_column(std::string_view name, Channel channel, std::size_t extra_index = 0) {
    return {{std::string(name), ScalarKind::Float, kValueSize, 1}, {channel, extra_index}, std::nullopt};
}

std::vector<Column> headerless_columns(std::size_t count) {
    std::vector<Column> columns = {float_column("x", Channel::X), float_column("y", Channel::Y),
                                   float_column("z", Channel::Z)};
    for (std::size_t c = 3; c < count; ++c)
        columns.push_back(float_column("column_" + std::to_string(c), Channel::Extra, c - 3));
    return columns;
}

std::vector<Column> named_columns(const std::vector<std::string_view>& names, std::size_t line_number,
                                  const std::filesystem::path& file) {
    std::vector<std::string> lowered;
    for (std::string_view name : names) {
        lowered.push_back(lowercase(name));
        if (std::count(lowered.begin(), lowered.end(), lowered.back()) > 1)
            throw IoError(file, "XYZ line " + std::to_string(line_number) + ": column name " + quote(name) +
                                    " appears twice");
    }
    // The first spelling wins over the second: "intensity" over "i" when a file has both.
    auto index_of = [&](std::string_view name, std::string_view alias = {}) -> std::optional<std::size_t> {
        for (std::string_view spelling : {name, alias})
            for (std::size_t c = 0; c < lowered.size() && !spelling.empty(); ++c)
                if (lowered[c] == spelling) return c;
        return std::nullopt;
    };
    struct Role {
        std::string_view name;
        std::string_view alias;
        Channel channel;
        unsigned colour_shift;
    };
    constexpr Role roles[] = {
        {"x", "", Channel::X, 0},
        {"y", "", Channel::Y, 0},
        {"z", "", Channel::Z, 0},
        {"nx", "normal_x", Channel::NormalX, 0},
        {"ny", "normal_y", Channel::NormalY, 0},
        {"nz", "normal_z", Channel::NormalZ, 0},
        {"r", "red", Channel::Rgba, 16},
        {"g", "green", Channel::Rgba, 8},
        {"b", "blue", Channel::Rgba, 0},
        {"intensity", "i", Channel::Intensity, 0},
        {"label", "", Channel::Label, 0},
    };
    std::vector<std::optional<std::size_t>> role(lowered.size());  // index into roles
    for (std::size_t r = 0; r < std::size(roles); ++r)
        if (const std::optional<std::size_t> c = index_of(roles[r].name, roles[r].alias)) role[*c] = r;
    for (std::string_view axis : {"x", "y", "z"})
        if (!index_of(axis))
            throw IoError(file, "XYZ line " + std::to_string(line_number) + ": the column names have no '" +
                                    std::string(axis) + "'");
    // A normal or a colour is only a channel when all three of its columns are there.
    auto count_roles = [&](Channel first, Channel last) {
        std::size_t found = 0;
        for (const std::optional<std::size_t>& r : role)
            found += r && roles[*r].channel >= first && roles[*r].channel <= last ? 1 : 0;
        return found;
    };
    const bool has_normals = count_roles(Channel::NormalX, Channel::NormalZ) == 3;
    const bool has_colour = count_roles(Channel::Rgba, Channel::Rgba) == 3;

    std::vector<Column> columns;
    std::size_t extras = 0;
    for (std::size_t c = 0; c < names.size(); ++c) {
        const Role* assigned = role[c] ? &roles[*role[c]] : nullptr;
        const bool is_normal =
            assigned && assigned->channel >= Channel::NormalX && assigned->channel <= Channel::NormalZ;
        const bool is_colour = assigned && assigned->channel == Channel::Rgba;
        if (!assigned || (is_normal && !has_normals) || (is_colour && !has_colour)) {
            columns.push_back(float_column(names[c], Channel::Extra, extras++));
        } else if (is_colour) {
            columns.push_back({{std::string(names[c]), ScalarKind::Float, kValueSize, 1},
                               {Channel::Skip},
                               assigned->colour_shift});
        } else if (assigned->channel == Channel::Label) {
            columns.push_back({{std::string(names[c]), ScalarKind::Unsigned, kValueSize, 1},
                               {Channel::Label},
                               std::nullopt});
        } else {
            columns.push_back(float_column(names[c], assigned->channel));
        }
    }
    return columns;
}

}  // namespace

std::string encode_xyz(const PointCloud& cloud) {
    std::string out;
    out.reserve(cloud.size() * 30);
    for (Eigen::Index i = 0; i < cloud.points.cols(); ++i) {
        if (cloud.points.col(i).hasNaN()) continue;
        for (Eigen::Index axis = 0; axis < 3; ++axis) {
            if (axis > 0) out += ' ';
            // A recentred cloud gets its offset back, in double.
            if (cloud.origin_offset.isZero()) append_number(out, cloud.points(axis, i));
            else append_number(out, double{cloud.points(axis, i)} + cloud.origin_offset[axis]);
        }
        out += '\n';
    }
    return out;
}

}  // namespace vpod::detail

namespace vpod {

CloudFile parse_xyz(std::span<const std::byte> bytes, const std::filesystem::path& file,
                    const ReadOptions& options) {
    using namespace detail;
    LineScanner lines(as_text(bytes));
    std::vector<Column> columns;
    std::vector<std::string_view> tokens;
    std::vector<std::byte> rows;
    std::vector<double> coordinates;  // x y z of each point
    std::size_t point_count = 0;
    std::string_view line;
    while (lines.next(line)) {
        if (is_comment_or_blank(line)) continue;
        tokens.clear();
        std::string_view rest = line;
        for (std::string_view token = next_token(rest, kSeparators); !token.empty();
             token = next_token(rest, kSeparators)) {
            if (tokens.size() == kMaxColumns)
                throw IoError(file, "XYZ line " + std::to_string(lines.line_number()) + " has more than " +
                                        std::to_string(kMaxColumns) + " columns");
            tokens.push_back(token);
        }
        const std::string where = "XYZ line " + std::to_string(lines.line_number());
        if (columns.empty()) {
            if (!std::all_of(tokens.begin(), tokens.end(), is_number)) {
                columns = named_columns(tokens, lines.line_number(), file);
                continue;
            }
            if (tokens.size() < 3)
                throw IoError(file, where + " has " + std::to_string(tokens.size()) +
                                        " columns; at least x, y and z are needed");
            columns = headerless_columns(tokens.size());
        }
        if (tokens.size() != columns.size())
            throw IoError(file, where + " has " + std::to_string(tokens.size()) + " columns, not " +
                                    std::to_string(columns.size()));
        if (point_count == options.max_points)
            throw IoError(file, where + ": more than the limit of " + std::to_string(options.max_points) + " points");
        const std::size_t row_start = rows.size();
        rows.resize(row_start + columns.size() * kValueSize);
        const std::size_t coordinate_start = coordinates.size();
        coordinates.resize(coordinate_start + 3);
        for (std::size_t c = 0; c < columns.size(); ++c) {
            const FieldInfo& info = columns[c].info;
            std::byte* out = rows.data() + row_start + c * kValueSize;
            const Channel channel = columns[c].target.channel;
            const bool parsed =
                channel == Channel::X || channel == Channel::Y || channel == Channel::Z
                    ? parse_number(tokens[c], coordinates[coordinate_start + static_cast<std::size_t>(channel) -
                                                          static_cast<std::size_t>(Channel::X)])
                    : parse_element(tokens[c], info.kind, info.size, out);
            if (!parsed)
                throw IoError(file, where + ": " + quote(tokens[c]) + " is not a valid value for column '" +
                                        info.name + "'");
            if (columns[c].colour_shift) {
                const float value = load_raw<float>(out, false);
                if (!(value >= 0 && value <= 255 && std::floor(value) == value))
                    throw IoError(file, where + ": colour " + quote(tokens[c]) + " of column '" + info.name +
                                            "' is not a whole number from 0 to 255");
            }
        }
        ++point_count;
    }
    if (point_count > 0xffffffffu)
        throw IoError(file, "XYZ file has " + std::to_string(point_count) + " points, more than 4294967295");

    CloudFile result;
    result.format = CloudFormat::Xyz;
    std::vector<FieldTarget> targets;
    for (const Column& column : columns) {
        result.fields.push_back(column.info);
        targets.push_back(column.target);
    }
    PointCloud& cloud = result.cloud;
    allocate_channels(cloud, result.fields, targets, point_count);
    const std::size_t stride = columns.size() * kValueSize;
    // No points, no rows: rows.data() may be null, and offsetting null is undefined.
    if (point_count > 0) {
        std::vector<FieldInfo> decoded = result.fields;
        std::vector<FieldSource> sources;
        for (std::size_t c = 0; c < columns.size(); ++c) {
            const Channel channel = columns[c].target.channel;
            if (channel != Channel::X && channel != Channel::Y && channel != Channel::Z) {
                sources.push_back({rows.data() + c * kValueSize, stride});
                continue;
            }
            decoded[c].size = 8;
            const auto axis = static_cast<std::size_t>(channel) - static_cast<std::size_t>(Channel::X);
            sources.push_back({reinterpret_cast<const std::byte*>(coordinates.data() + axis), 3 * sizeof(double)});
        }
        decode_fields(cloud, decoded, targets, sources, false, file);
        bool has_colour = false;
        for (std::size_t c = 0; c < columns.size(); ++c) {
            const std::byte* first = rows.data() + c * kValueSize;
            if (!columns[c].colour_shift) continue;
            if (!has_colour) cloud.rgba.assign(point_count, 0xff000000u);
            has_colour = true;
            for (std::size_t i = 0; i < point_count; ++i)
                cloud.rgba[i] |= static_cast<std::uint32_t>(load_raw<float>(first + i * stride, false))
                                 << *columns[c].colour_shift;
        }
    }
    check_coordinates(cloud, file);
    cloud.width = static_cast<std::uint32_t>(point_count);
    cloud.height = 1;
    return result;
}

}  // namespace vpod
