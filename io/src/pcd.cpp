// PCD v0.7 as PCL 1.13 writes and reads it: header, then ascii, binary (point-major) or
// binary_compressed (uint32 compressed size, uint32 raw size, LZF over field-major data).

#include "channels.hpp"
#include "file_bytes.hpp"
#include "lzf_decode.hpp"
#include "formats.hpp"
#include "scalar_codec.hpp"
#include "text_scan.hpp"
#include "vpod/io/error.hpp"

#include <cstring>
#include <lzf.h>
#include <memory>
#include <string>
#include <vector>

namespace vpod::detail {
namespace {

constexpr std::size_t kMaxFields = 4096;
constexpr std::uint64_t kMaxPointBytes = std::uint64_t{1} << 20;
// One LZF back-reference (3 bytes) expands to at most 264 bytes, so no valid stream inflates
// more than 88-fold; a larger claimed size is corrupt and is refused before allocating.
constexpr std::uint64_t kMaxLzfExpansion = 88;

enum class PcdData { Ascii, Binary, Compressed };

struct PcdHeader {
    std::vector<FieldInfo> fields;
    std::uint64_t width = 0;
    std::uint64_t height = 1;
    std::uint64_t points = 0;
    Viewpoint viewpoint;
    PcdData data = PcdData::Ascii;
    std::size_t data_offset = 0;
};

class HeaderParser {
public:
    HeaderParser(std::string_view text, const std::filesystem::path& file) : lines_(text), file_(file) {}

    PcdHeader parse() {
        bool has_fields = false, has_size = false, has_type = false, has_width = false, has_height = false,
             has_points = false;
        std::string_view line;
        while (lines_.next(line)) {
            std::string_view rest = line;
            const std::string_view keyword = next_token(rest);
            if (keyword.empty() || keyword.front() == '#') continue;
            if (keyword == "VERSION") continue;
            if (keyword == "FIELDS" || keyword == "COLUMNS") {
                header_.fields.clear();
                for (std::string_view name = next_token(rest); !name.empty(); name = next_token(rest)) {
                    if (header_.fields.size() == kMaxFields)
                        fail("more than " + std::to_string(kMaxFields) + " fields");
                    header_.fields.push_back({std::string(name)});
                }
                if (header_.fields.empty()) fail("FIELDS names no field");
                has_fields = true;
            } else if (keyword == "SIZE") {
                for_each_field_value(keyword, rest, [&](FieldInfo& field, std::string_view token) {
                    unsigned size = 0;
                    if (!parse_number(token, size) || (size != 1 && size != 2 && size != 4 && size != 8))
                        fail("SIZE " + quote(token) + " of field '" + field.name + "' is not 1, 2, 4 or 8");
                    field.size = static_cast<std::uint8_t>(size);
                });
                has_size = true;
            } else if (keyword == "TYPE") {
                for_each_field_value(keyword, rest, [&](FieldInfo& field, std::string_view token) {
                    if (token != "F" && token != "I" && token != "U")
                        fail("TYPE " + quote(token) + " of field '" + field.name + "' is not F, I or U");
                    field.kind = static_cast<ScalarKind>(token.front());
                });
                has_type = true;
            } else if (keyword == "COUNT") {
                for_each_field_value(keyword, rest, [&](FieldInfo& field, std::string_view token) {
                    std::uint32_t count = 0;
                    if (!parse_number(token, count) || count == 0)
                        fail("COUNT " + quote(token) + " of field '" + field.name + "' is not a positive integer");
                    field.count = count;
                });
            } else if (keyword == "WIDTH") {
                header_.width = parse_dimension(keyword, rest);
                has_width = true;
            } else if (keyword == "HEIGHT") {
                header_.height = parse_dimension(keyword, rest);
                has_height = true;
            } else if (keyword == "POINTS") {
                header_.points = parse_dimension(keyword, rest);
                has_points = true;
            } else if (keyword == "VIEWPOINT") {
                if (const std::string problem = parse_viewpoint(rest, header_.viewpoint); !problem.empty())
                    fail("VIEWPOINT " + problem);
            } else if (keyword == "DATA") {
                const std::string_view mode = next_token(rest);
                if (mode == "ascii") header_.data = PcdData::Ascii;
                else if (mode == "binary") header_.data = PcdData::Binary;
                else if (mode == "binary_compressed") header_.data = PcdData::Compressed;
                else fail("DATA " + quote(mode) + " is not ascii, binary or binary_compressed");
                header_.data_offset = lines_.position();
                if (!has_fields) fail("header has no FIELDS line");
                if (has_type != has_size) fail(has_type ? "header has TYPE but no SIZE" : "header has SIZE but no TYPE");
                for (const FieldInfo& field : header_.fields)
                    if (!is_valid_scalar(field.kind, field.size))
                        fail("field '" + field.name + "' has TYPE F with SIZE " + std::to_string(field.size));
                finish_shape(has_width, has_height, has_points);
                return header_;
            } else {
                fail("unknown header line " + quote(line));
            }
            if (!next_token(rest).empty()) fail("unexpected text after " + std::string(keyword) + ": " + quote(line));
        }
        fail("header has no DATA line (truncated or not a PCD file)");
    }

private:
    [[noreturn]] void fail(const std::string& problem) const {
        throw IoError(file_, "PCD header line " + std::to_string(lines_.line_number()) + ": " + problem);
    }

    template <class Assign>
    void for_each_field_value(std::string_view keyword, std::string_view& rest, Assign assign) {
        if (header_.fields.empty()) fail(std::string(keyword) + " before FIELDS");
        for (FieldInfo& field : header_.fields) {
            const std::string_view token = next_token(rest);
            if (token.empty())
                fail(std::string(keyword) + " has fewer values than the " + std::to_string(header_.fields.size()) +
                     " fields");
            assign(field, token);
        }
    }

    std::uint64_t parse_dimension(std::string_view keyword, std::string_view& rest) const {
        const std::string_view token = next_token(rest);
        std::uint64_t value = 0;
        if (!parse_number(token, value) || value > 0xffffffffu)
            fail(std::string(keyword) + " " + quote(token) + " is not an integer from 0 to 4294967295");
        return value;
    }

    void finish_shape(bool has_width, bool has_height, bool has_points) {
        if (has_height && !has_width) fail("HEIGHT without WIDTH");
        if (!has_width && !has_points) fail("header has neither WIDTH nor POINTS");
        if (!has_width) header_.width = header_.points;
        if (!has_height) header_.height = 1;
        if (!has_points) header_.points = header_.width * header_.height;
        if (header_.width * header_.height != header_.points)
            fail("POINTS " + std::to_string(header_.points) + " disagrees with WIDTH x HEIGHT = " +
                 std::to_string(header_.width) + " x " + std::to_string(header_.height));
    }

    LineScanner lines_;
    const std::filesystem::path& file_;
    PcdHeader header_;
};

/// Decides which cloud channel each PCD field fills, by PCL's field names.
std::vector<FieldTarget> pcd_targets(const std::vector<FieldInfo>& fields, const std::filesystem::path& file) {
    std::vector<FieldTarget> targets(fields.size());
    std::vector<std::string_view> seen;
    auto find = [&](std::string_view name) -> const FieldInfo* {
        for (const FieldInfo& field : fields)
            if (field.name == name) return &field;
        return nullptr;
    };
    auto single = [](const FieldInfo* field) { return field != nullptr && field->count == 1; };
    const bool has_normals = single(find("normal_x")) && single(find("normal_y")) && single(find("normal_z"));
    bool has_rgba = false;
    std::size_t extras = 0;
    for (std::size_t f = 0; f < fields.size(); ++f) {
        const FieldInfo& field = fields[f];
        if (field.name == "_") continue;
        for (std::string_view name : seen)
            if (name == field.name) throw IoError(file, "PCD field '" + field.name + "' is declared twice");
        seen.push_back(field.name);
        const bool one = field.count == 1;
        const bool integer = field.kind != ScalarKind::Float;
        Channel channel = Channel::Extra;
        if (field.name == "x" || field.name == "y" || field.name == "z") {
            if (!one) throw IoError(file, "PCD field '" + field.name + "' must have COUNT 1");
            channel = field.name == "x" ? Channel::X : field.name == "y" ? Channel::Y : Channel::Z;
        } else if (has_normals && field.name == "normal_x") channel = Channel::NormalX;
        else if (has_normals && field.name == "normal_y") channel = Channel::NormalY;
        else if (has_normals && field.name == "normal_z") channel = Channel::NormalZ;
        else if (one && field.name == "curvature") channel = Channel::Curvature;
        else if (one && field.name == "intensity") channel = Channel::Intensity;
        else if (one && integer && field.name == "label") channel = Channel::Label;
        else if (one && field.size == 4 && !has_rgba && (field.name == "rgb" || field.name == "rgba")) {
            channel = Channel::Rgba;
            has_rgba = true;
        }
        targets[f] = {channel, channel == Channel::Extra ? extras++ : 0};
    }
    if (!find("x") || !find("y") || !find("z")) throw IoError(file, "PCD file has no x, y and z fields");
    return targets;
}

void read_ascii_rows(std::string_view body, const PcdHeader& header, std::size_t point_step,
                     std::vector<std::byte>& rows, const std::filesystem::path& file) {
    rows.assign(header.points * point_step, std::byte{0});
    LineScanner lines(body);
    std::string_view line;
    std::size_t point = 0;
    while (lines.next(line)) {
        std::string_view rest = line;
        std::string_view token = next_token(rest);
        if (token.empty()) continue;
        if (point == header.points)
            throw IoError(file, "PCD data has more than the " + std::to_string(header.points) + " points of POINTS");
        std::byte* out = rows.data() + point * point_step;
        for (const FieldInfo& field : header.fields) {
            for (std::uint32_t e = 0; e < field.count; ++e, out += field.size) {
                if (token.empty())
                    throw IoError(file, "PCD data line " + std::to_string(lines.line_number()) + " (point " +
                                            std::to_string(point) + ") has too few values");
                if (!parse_element(token, field.kind, field.size, out))
                    throw IoError(file, "PCD data line " + std::to_string(lines.line_number()) + ": " + quote(token) +
                                            " is not a valid value for field '" + field.name + "'");
                token = next_token(rest);
            }
        }
        if (!token.empty())
            throw IoError(file, "PCD data line " + std::to_string(lines.line_number()) + " (point " +
                                    std::to_string(point) + ") has too many values");
        ++point;
    }
    if (point != header.points)
        throw IoError(file, "PCD data ends after " + std::to_string(point) + " of " + std::to_string(header.points) +
                                " points (truncated)");
}

}  // namespace

}  // namespace vpod::detail

namespace vpod {

CloudFile parse_pcd(std::span<const std::byte> bytes, const std::filesystem::path& file,
                    const ReadOptions& options) {
    using namespace detail;
    const PcdHeader header = HeaderParser(as_text(bytes), file).parse();
    if (header.points > options.max_points)
        throw IoError(file, "PCD claims " + std::to_string(header.points) + " points, more than the limit of " +
                                std::to_string(options.max_points));
    std::uint64_t point_step = 0;
    for (const FieldInfo& field : header.fields) point_step += std::uint64_t{field.size} * field.count;
    if (point_step > kMaxPointBytes)
        throw IoError(file, "PCD points of " + std::to_string(point_step) + " bytes exceed the limit of " +
                                std::to_string(kMaxPointBytes));
    const std::vector<FieldTarget> targets = pcd_targets(header.fields, file);
    const std::span<const std::byte> body = bytes.subspan(header.data_offset);

    // Every path below proves the file holds the claimed points before allocating for them.
    const std::uint64_t data_bytes = header.points * point_step;
    std::vector<std::byte> buffer;
    std::unique_ptr<std::byte[]> decompressed;
    const std::byte* rows = nullptr;
    bool field_major = false;
    switch (header.data) {
        case PcdData::Ascii: {
            std::uint64_t elements = 0;
            for (const FieldInfo& field : header.fields) elements += field.count;
            // Each value takes at least a character and a separator.
            if (header.points > body.size() / (2 * elements) + 1)
                throw IoError(file, "PCD claims " + std::to_string(header.points) + " points but its ascii data has only " +
                                        std::to_string(body.size()) + " bytes (truncated)");
            read_ascii_rows(as_text(body), header, point_step, buffer, file);
            rows = buffer.data();
            break;
        }
        case PcdData::Binary:
            if (body.size() < data_bytes)
                throw IoError(file, "PCD binary data needs " + std::to_string(data_bytes) + " bytes for " +
                                        std::to_string(header.points) + " points, the file has " +
                                        std::to_string(body.size()) + " (truncated)");
            rows = body.data();
            break;
        case PcdData::Compressed: {
            if (body.size() < 8) throw IoError(file, "PCD binary_compressed data lacks its two size words (truncated)");
            std::uint32_t sizes[2];
            std::memcpy(sizes, body.data(), sizeof sizes);
            const std::uint32_t compressed = sizes[0], raw = sizes[1];
            if (compressed > body.size() - 8)
                throw IoError(file, "PCD compressed size " + std::to_string(compressed) + " overruns the file (" +
                                        std::to_string(body.size() - 8) + " bytes follow the size words)");
            if (raw != data_bytes)
                throw IoError(file, "PCD uncompressed size " + std::to_string(raw) + " disagrees with " +
                                        std::to_string(header.points) + " points of " + std::to_string(point_step) +
                                        " bytes");
            if (raw > kMaxLzfExpansion * compressed)
                throw IoError(file, "PCD uncompressed size " + std::to_string(raw) + " is impossible for " +
                                        std::to_string(compressed) + " compressed bytes (corrupt)");
            decompressed.reset(new std::byte[raw]);  // uninitialised: the decoder writes every byte
            if (raw > 0 && lzf_decode(body.subspan(8, compressed), {decompressed.get(), raw}) != raw)
                throw IoError(file, "PCD LZF payload is corrupt");
            rows = decompressed.get();
            field_major = true;
            break;
        }
    }

    CloudFile result;
    result.format = header.data == PcdData::Ascii    ? CloudFormat::PcdAscii
                    : header.data == PcdData::Binary ? CloudFormat::PcdBinary
                                                     : CloudFormat::PcdCompressed;
    result.fields = header.fields;
    PointCloud& cloud = result.cloud;
    const auto n = static_cast<std::size_t>(header.points);
    allocate_channels(cloud, header.fields, targets, n);
    // No points, no rows: `rows` may be null, and offsetting null is undefined.
    if (n > 0) {
        std::vector<FieldSource> sources;
        std::size_t offset = 0;
        for (const FieldInfo& field : header.fields) {
            const std::size_t field_bytes = std::size_t{field.size} * field.count;
            sources.push_back(field_major ? FieldSource{rows + n * offset, field_bytes} : FieldSource{rows + offset, point_step});
            offset += field_bytes;
        }
        decode_fields(cloud, header.fields, targets, sources, false, file);
    }
    check_coordinates(cloud, file);
    cloud.width = static_cast<std::uint32_t>(header.width);
    cloud.height = static_cast<std::uint32_t>(header.height);
    cloud.viewpoint = header.viewpoint;
    cloud.viewpoint.origin -= cloud.origin_offset;
    return result;
}

}  // namespace vpod

namespace vpod::detail {

std::string encode_pcd(const PointCloud& cloud, CloudFormat format) {
    const std::vector<FieldInfo> fields = cloud.fields();
    const std::vector<FieldTarget> targets = canonical_targets(cloud);
    const std::size_t n = cloud.size();

    std::string out = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n";
    auto header_line = [&](std::string_view keyword, auto&& value_of) {
        out += keyword;
        for (const FieldInfo& field : fields) {
            out += ' ';
            out += value_of(field);
        }
        out += '\n';
    };
    header_line("FIELDS", [](const FieldInfo& field) { return field.name; });
    header_line("SIZE", [](const FieldInfo& field) { return std::to_string(field.size); });
    header_line("TYPE", [](const FieldInfo& field) { return std::string(1, static_cast<char>(field.kind)); });
    header_line("COUNT", [](const FieldInfo& field) { return std::to_string(field.count); });
    out += "WIDTH ";
    out += std::to_string(cloud.width);
    out += "\nHEIGHT ";
    out += std::to_string(cloud.height);
    out += "\nVIEWPOINT";
    append_viewpoint(out, cloud.viewpoint, cloud.origin_offset);
    out += "\nPOINTS ";
    out += std::to_string(n);
    out += "\nDATA ";
    out += format == CloudFormat::PcdAscii ? "ascii\n" : format == CloudFormat::PcdBinary ? "binary\n" : "binary_compressed\n";

    std::size_t point_step = 0;
    for (const FieldInfo& field : fields) point_step += std::size_t{field.size} * field.count;
    std::vector<std::byte> raw(n * point_step);
    const bool field_major = format == CloudFormat::PcdCompressed;
    std::size_t offset = 0;
    // No points, no bytes: raw.data() may be null, and offsetting null is undefined.
    if (n > 0) {
        for (std::size_t f = 0; f < fields.size(); ++f) {
            const std::size_t field_bytes = std::size_t{fields[f].size} * fields[f].count;
            if (field_major) encode_field(cloud, fields[f], targets[f], raw.data() + n * offset, field_bytes);
            else encode_field(cloud, fields[f], targets[f], raw.data() + offset, point_step);
            offset += field_bytes;
        }
    }

    if (format == CloudFormat::PcdBinary) {
        out.append(reinterpret_cast<const char*>(raw.data()), raw.size());
    } else if (format == CloudFormat::PcdCompressed) {
        if (raw.size() > 0xffffffffu)
            throw std::length_error("binary_compressed PCD holds at most 4 GiB of point data");
        // LZF never grows its input by more than one byte in 32, plus a little.
        std::vector<std::byte> packed(raw.size() + raw.size() / 16 + 64);
        const unsigned packed_size =
            raw.empty() ? 0 : lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), packed.data(),
                                           static_cast<unsigned>(packed.size()));
        if (!raw.empty() && packed_size == 0) throw std::runtime_error("LZF compression failed");
        const std::uint32_t sizes[2] = {packed_size, static_cast<std::uint32_t>(raw.size())};
        out.append(reinterpret_cast<const char*>(sizes), sizeof sizes);
        out.append(reinterpret_cast<const char*>(packed.data()), packed_size);
    } else {
        append_ascii_rows(out, raw.data(), n, fields);
    }
    return out;
}

}  // namespace vpod::detail
