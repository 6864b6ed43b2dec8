#pragma once
// The .vpod file: a ModelDatabase on disk, little-endian.
//
//   header (64 bytes): magic "VPODDB\r\n", u32 format version, u32 section count, u64 file
//     size, u64 FNV-1a 64 of the section table, u64 FNV-1a 64 of the header's first 32 bytes
//   section table: per section u32 id, u32 0, u64 offset, u64 size, u64 section_checksum of
//     its bytes
//   sections, each starting on a 64-byte boundary: meta (cut parameters, the feature recipe,
//     classes, names, the acquisition sensor's text), full models
//     (class, viewpoint, point range, object pose if known),
//     points, entries, point masks (per entry a bit per point of its full model), vfh (rows x
//     histogram_stride(308) floats, padding zero), vfh group sums (HistogramMatrixView::
//     group_sums' layout), esf (rows x histogram_stride(640)) and esf group sums. Every byte is
//     covered by a checksum or must be zero.
//
// Because the VFH rows sit 64-byte aligned at their stride, a file read or memory-mapped at a
// 64-byte aligned address can be searched in place (vfh_in_place + top_k). The parser never
// trusts a count or an offset before checking it against the bytes it has: any truncated,
// corrupted or wrong-version file is refused with IoError("<file>: <problem>").

#include "vpod/engine/model_database.hpp"
#include "vpod/kernels/histogram_search.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

namespace vpod {

/// 5: every entry's ESF (two more sections) and the ESF recipe in the meta section after the
/// VFH switches; 4: the meta section ends with the acquisition sensor's text, and sections are checked with
/// section_checksum (byte-wise FNV-1a held loading a library database to 1 GB/s); 3 recorded
/// the whole feature recipe; 2 added each full model's object pose. Older files are refused
/// (rebuild them).
inline constexpr std::uint32_t kDatabaseFormatVersion = 5;

/// The file's bytes. Throws std::invalid_argument for a database whose parts disagree (a row
/// count that is not the entry count, an index past its full model's points).
std::string encode_database(const ModelDatabase& database);

/// encode_database, written with write_file_atomically. Throws IoError or as encode_database.
void save_database(const ModelDatabase& database, const std::filesystem::path& path);

/// FNV-1a 64 of `bytes`: the checksum of the header and the section table.
std::uint64_t fnv1a_64(std::span<const std::byte> bytes);

/// The checksum of a section: FNV-1a's step applied to whole 8-byte words in four interleaved
/// lanes (word i in lane i mod 4), then the lanes and the last bytes folded together by
/// fnv1a_64 with the length. Any change of one word changes its lane (the step is a bijection);
/// it reads several GB/s where byte-wise FNV-1a reads one.
std::uint64_t section_checksum(std::span<const std::byte> bytes);

/// Parses a file image; `name` only labels errors. Checks every checksum, bound and index, and
/// every VFH and ESF bin (finite, >= 0). With `content_id`, also returns what identifies the content:
/// the section table's checksum, which covers every section's. Throws IoError.
ModelDatabase decode_database(std::span<const std::byte> image, const std::filesystem::path& name,
                              std::uint64_t* content_id = nullptr);

/// Reads and decodes a file (content_id as decode_database). Throws IoError.
ModelDatabase load_database(const std::filesystem::path& path, std::uint64_t* content_id = nullptr);

/// The VFH matrix inside an image, without copying: the view points into `image`, which must
/// outlive it and start on a 64-byte boundary. Checks the header, the table and the vfh and
/// group-sum sections (checksums, sizes, bins) but not the other sections. Throws IoError, or
/// std::invalid_argument when `image` is not 64-byte aligned.
HistogramMatrixView vfh_in_place(std::span<const std::byte> image, const std::filesystem::path& name);

}  // namespace vpod
