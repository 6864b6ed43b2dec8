#pragma once
// The PLY container shared by the cloud reader (ply.cpp) and the mesh reader (mesh.cpp): the
// header, and a walk over the body that yields each element's rows.

#include "text_scan.hpp"
#include "vpod/io/point_cloud.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vpod::detail {

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyProperty {
    std::string name;
    ScalarKind kind = ScalarKind::Float;  ///< of the value, or of each list item
    std::uint8_t size = 4;
    bool is_list = false;
    ScalarKind length_kind = ScalarKind::Unsigned;  ///< of a list's length prefix
    std::uint8_t length_size = 1;
};

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> properties;

    /// Index of the property called `property_name`, if there is one.
    std::optional<std::size_t> find(std::string_view property_name) const;
};

struct PlyHeader {
    PlyEncoding encoding = PlyEncoding::Ascii;
    std::vector<PlyElement> elements;
    std::vector<std::string> comments;  ///< the text after "comment ", in file order
    std::size_t body_offset = 0;        ///< first byte after the end_header line
    std::size_t header_lines = 0;       ///< lines up to and including end_header

    /// Index of the element called `element_name`, if there is one.
    std::optional<std::size_t> find(std::string_view element_name) const;
};

/// Parses and validates the header: magic, format, element and property declarations.
/// Throws IoError naming `file`.
PlyHeader parse_ply_header(std::span<const std::byte> bytes, const std::filesystem::path& file);

/// The rows of one element. Scalar properties are packed in declaration order into rows
/// `stride` bytes apart, at `offsets[property]` within a row; list properties take no room
/// there. Rows point into the file (binary elements without lists) or into `storage`.
struct PlyRows {
    const std::byte* first = nullptr;
    std::size_t stride = 0;
    bool swap_bytes = false;
    std::vector<std::size_t> offsets;
    std::vector<std::byte> storage;
    /// Items of the collected list property: row r's are [list_begins[r], list_begins[r + 1]).
    std::vector<std::int64_t> list_items;
    std::vector<std::size_t> list_begins;
};

/// Walks the body element by element, in header order, checking every count against the
/// bytes left before trusting it.
class PlyBodyReader {
public:
    PlyBodyReader(std::span<const std::byte> bytes, const PlyHeader& header,
                  const std::filesystem::path& file);

    /// Reads the next element. With `keep_scalars` false its scalars are checked but not kept;
    /// `collected_list` names an integer list property whose items are kept.
    PlyRows read_next(bool keep_scalars, std::optional<std::size_t> collected_list = std::nullopt);

private:
    void read_binary(const PlyElement& element, bool keep_scalars, std::optional<std::size_t> collected_list,
                     PlyRows& rows);
    void read_ascii(const PlyElement& element, bool keep_scalars, std::optional<std::size_t> collected_list,
                    PlyRows& rows);
    [[noreturn]] void fail(const std::string& problem) const;

    std::span<const std::byte> bytes_;
    const PlyHeader& header_;
    const std::filesystem::path& file_;
    std::size_t next_element_ = 0;
    std::size_t position_;  ///< binary: offset of the next unread byte
    LineScanner lines_;     ///< ascii: the body's lines, numbered from its first
};

}  // namespace vpod::detail
