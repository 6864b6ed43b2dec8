#pragma once
// The encoders behind write_cloud, one per file format; each returns the whole file.

#include "vpod/io/cloud_io.hpp"

#include <string>

namespace vpod::detail {

/// format is PcdAscii, PcdBinary or PcdCompressed.
std::string encode_pcd(const PointCloud& cloud, CloudFormat format);
/// format is PlyBinary or PlyAscii.
std::string encode_ply(const PointCloud& cloud, CloudFormat format);
std::string encode_xyz(const PointCloud& cloud);

}  // namespace vpod::detail
