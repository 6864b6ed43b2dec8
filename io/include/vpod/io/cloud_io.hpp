#pragma once
// Reading and writing point clouds: PCD (ascii, binary, binary_compressed), PLY, XYZ/CSV text.

#include "vpod/io/point_cloud.hpp"

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vpod {

enum class CloudFormat {
    PcdAscii,
    PcdBinary,
    PcdCompressed,  ///< PCD binary_compressed: LZF over field-major data
    PlyBinary,      ///< binary_little_endian
    PlyAscii,
    Xyz,            ///< whitespace or comma separated text, one point a line
};

/// The name the command line uses: pcd-ascii, pcd-binary, pcd-compressed, ply, ply-ascii, xyz.
std::string_view format_name(CloudFormat format);
/// Inverse of format_name; throws std::invalid_argument for an unknown name.
CloudFormat parse_format_name(std::string_view name);

/// The format a file of this name gets when none is chosen: .pcd is binary_compressed, .ply
/// binary, .xyz/.txt/.csv/.pts text; nullopt for any other extension.
std::optional<CloudFormat> format_for_extension(const std::filesystem::path& path);

/// The most points a cloud file may hold unless the caller allows more. Reading costs about 30
/// bytes a point and detecting several times that, so a file claiming more (a forged header, an
/// LZF bomb) is refused before anything is allocated for it.
inline constexpr std::size_t kDefaultMaxPoints = 20'000'000;

/// Limits a reader enforces on a file.
struct ReadOptions {
    std::size_t max_points = kDefaultMaxPoints;
};

/// A cloud together with what its file said about itself.
struct CloudFile {
    CloudFormat format = CloudFormat::PcdBinary;
    std::vector<FieldInfo> fields;  ///< as declared in the file, padding included
    PointCloud cloud;
};

/// Reads a cloud, choosing the reader from the file's content; a known extension (.pcd, .ply,
/// .xyz, .txt, .csv) that disagrees with the content is an error. Only a regular file is
/// opened (see InputFile). Throws IoError naming the file, also when memory runs out.
CloudFile read_cloud_file(const std::filesystem::path& path, const ReadOptions& options = {});
PointCloud read_cloud(const std::filesystem::path& path, const ReadOptions& options = {});

/// Parses file contents already in memory; `name` only labels errors. Throws IoError.
CloudFile parse_pcd(std::span<const std::byte> bytes, const std::filesystem::path& name,
                    const ReadOptions& options = {});
CloudFile parse_ply(std::span<const std::byte> bytes, const std::filesystem::path& name,
                    const ReadOptions& options = {});
CloudFile parse_xyz(std::span<const std::byte> bytes, const std::filesystem::path& name,
                    const ReadOptions& options = {});

/// Writes a cloud; the file appears complete or not at all (temp file, then rename).
/// Fields the format cannot carry are left out: PLY keeps only single-element extra fields,
/// XYZ keeps x y z. Throws IoError.
void write_cloud(const std::filesystem::path& path, const PointCloud& cloud, CloudFormat format);

/// The bytes write_cloud would write.
std::string encode_cloud(const PointCloud& cloud, CloudFormat format);

}  // namespace vpod
