#pragma once
// Whole-file access shared by every reader and writer of the io module.

#include "vpod/io/atomic_file.hpp"

#include <cstddef>
#include <filesystem>
#include <span>
#include <string_view>

namespace vpod::detail {

/// A read-only memory map of a whole file (no copy); an empty file maps to an empty span.
class MappedFile {
public:
    explicit MappedFile(const std::filesystem::path& path);  ///< throws IoError
    ~MappedFile();
    MappedFile(const MappedFile&) = delete;
    MappedFile& operator=(const MappedFile&) = delete;

    std::span<const std::byte> bytes() const noexcept { return {data_, size_}; }

private:
    const std::byte* data_ = nullptr;
    std::size_t size_ = 0;
};

/// The extension in lower case, dot included (".pcd"); empty when there is none.
std::string lowercase_extension(const std::filesystem::path& path);

inline std::string_view as_text(std::span<const std::byte> bytes) {
    return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

}  // namespace vpod::detail
