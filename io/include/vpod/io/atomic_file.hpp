#pragma once
// Replacing a file so that readers never see a partial one.

#include <filesystem>
#include <string_view>

namespace vpod {

/// Writes `contents` to a temporary file beside `path`, flushes it and renames it over `path`:
/// readers see the old file or the complete new one. Throws IoError; the old file survives.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace vpod
