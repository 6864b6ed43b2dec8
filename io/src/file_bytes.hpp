#pragma once
// Whole-file access shared by every reader and writer of the io module.

#include "vpod/io/atomic_file.hpp"

#include <cstddef>
#include <filesystem>
#include <span>
#include <string_view>

namespace vpod::detail {

/// The extension in lower case, dot included (".pcd"); empty when there is none.
std::string lowercase_extension(const std::filesystem::path& path);

inline std::string_view as_text(std::span<const std::byte> bytes) {
    return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

}  // namespace vpod::detail
