#include "vpod/io/cloud_io.hpp"

#include "file_bytes.hpp"
#include "formats.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/input_file.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <new>
#include <optional>
#include <stdexcept>
#include <utility>

namespace vpod {
namespace {

enum class Family { Pcd, Ply, Xyz };

constexpr std::array<std::pair<std::string_view, CloudFormat>, 6> kFormatNames = {{
    {"pcd-ascii", CloudFormat::PcdAscii},
    {"pcd-binary", CloudFormat::PcdBinary},
    {"pcd-compressed", CloudFormat::PcdCompressed},
    {"ply", CloudFormat::PlyBinary},
    {"ply-ascii", CloudFormat::PlyAscii},
    {"xyz", CloudFormat::Xyz},
}};

std::string_view family_name(Family family) {
    switch (family) {
        case Family::Pcd: return "PCD";
        case Family::Ply: return "PLY";
        case Family::Xyz: return "XYZ text";
    }
    return "";
}

std::optional<Family> family_from_extension(const std::filesystem::path& path) {
    const std::string extension = detail::lowercase_extension(path);
    if (extension == ".pcd") return Family::Pcd;
    if (extension == ".ply") return Family::Ply;
    if (extension == ".xyz" || extension == ".txt" || extension == ".csv" || extension == ".pts") return Family::Xyz;
    return std::nullopt;
}

/// Recognises a format by its first bytes; nullopt when they look like none of them.
std::optional<Family> family_from_content(std::string_view text) {
    if (text.starts_with("ply\n") || text.starts_with("ply\r\n")) return Family::Ply;
    std::size_t start = 0;
    while (start < text.size()) {  // PCD headers may open with comment lines
        const std::size_t end = std::min(text.find('\n', start), text.size());
        const std::string_view line = text.substr(start, end - start);
        if (line.starts_with("# .PCD")) return Family::Pcd;
        if (!line.empty() && line.front() != '#') {
            for (std::string_view keyword : {"VERSION", "FIELDS", "COLUMNS"})
                if (line.starts_with(keyword)) return Family::Pcd;
            const char c = line.front();
            if (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.' || c == ' ' ||
                c == '\t' || std::isalpha(static_cast<unsigned char>(c)))
                return std::all_of(line.begin(), line.end(),
                                   [](unsigned char ch) { return std::isprint(ch) || ch == '\t' || ch == '\r'; })
                           ? std::optional(Family::Xyz)
                           : std::nullopt;
            return std::nullopt;
        }
        start = end + 1;
    }
    return std::nullopt;
}

}  // namespace

std::string_view format_name(CloudFormat format) {
    for (const auto& [name, value] : kFormatNames)
        if (value == format) return name;
    return "";
}

CloudFormat parse_format_name(std::string_view name) {
    for (const auto& [known, value] : kFormatNames)
        if (known == name) return value;
    throw std::invalid_argument("unknown cloud format '" + std::string(name) +
                                "' (pcd-ascii, pcd-binary, pcd-compressed, ply, ply-ascii, xyz)");
}

std::optional<CloudFormat> format_for_extension(const std::filesystem::path& path) {
    const std::optional<Family> family = family_from_extension(path);
    if (!family) return std::nullopt;
    switch (*family) {
        case Family::Pcd: return CloudFormat::PcdCompressed;
        case Family::Ply: return CloudFormat::PlyBinary;
        case Family::Xyz: return CloudFormat::Xyz;
    }
    return std::nullopt;
}

CloudFile read_cloud_file(const std::filesystem::path& path, const ReadOptions& options) {
    const InputFile file(path);
    const std::span<const std::byte> bytes = file.bytes();
    if (bytes.empty()) throw IoError(path, "file is empty");
    const std::optional<Family> by_extension = family_from_extension(path);
    const std::optional<Family> by_content = family_from_content(detail::as_text(bytes.first(std::min<std::size_t>(bytes.size(), 4096))));
    if (by_extension && by_content && *by_extension != *by_content)
        throw IoError(path, "the extension says " + std::string(family_name(*by_extension)) + " but the content is " +
                                std::string(family_name(*by_content)));
    const std::optional<Family> family = by_content ? by_content : by_extension;
    if (!family) throw IoError(path, "not a point cloud format vpod reads (PCD, PLY, XYZ text)");
    try {
        switch (*family) {
            case Family::Pcd: return parse_pcd(bytes, path, options);
            case Family::Ply: return parse_ply(bytes, path, options);
            case Family::Xyz: return parse_xyz(bytes, path, options);
        }
    } catch (const std::bad_alloc&) {
        throw IoError(path, "not enough memory to read its " + std::to_string(bytes.size()) + " bytes");
    }
    throw IoError(path, "unreachable format");
}

PointCloud read_cloud(const std::filesystem::path& path, const ReadOptions& options) {
    return read_cloud_file(path, options).cloud;
}

std::string encode_cloud(const PointCloud& cloud, CloudFormat format) {
    switch (format) {
        case CloudFormat::PcdAscii:
        case CloudFormat::PcdBinary:
        case CloudFormat::PcdCompressed: return detail::encode_pcd(cloud, format);
        case CloudFormat::PlyBinary:
        case CloudFormat::PlyAscii: return detail::encode_ply(cloud, format);
        case CloudFormat::Xyz: return detail::encode_xyz(cloud);
    }
    throw std::invalid_argument("unknown cloud format");
}

void write_cloud(const std::filesystem::path& path, const PointCloud& cloud, CloudFormat format) {
    if (const std::string problem = cloud.inconsistency(); !problem.empty())
        throw IoError(path, "cannot write an inconsistent cloud: " + problem);
    std::string contents;
    try {
        contents = encode_cloud(cloud, format);
    } catch (const std::exception& error) {
        throw IoError(path, error.what());
    }
    write_file_atomically(path, contents);
}

}  // namespace vpod
