#pragma once
// Opening an input file: the one way every vpod reader gets at a file's bytes.

#include <cstddef>
#include <filesystem>
#include <span>
#include <string_view>

namespace vpod {

/// A regular file opened for reading and mapped into memory whole (no copy). Opening never
/// blocks and never reads from anything but a regular file: a FIFO, a device such as /dev/zero
/// or a socket is refused before a byte is read ("not a regular file"), a directory with "is a
/// directory". An empty file maps to an empty span. Throws IoError naming the file.
class InputFile {
public:
    explicit InputFile(const std::filesystem::path& path);
    ~InputFile();
    InputFile(const InputFile&) = delete;
    InputFile& operator=(const InputFile&) = delete;

    std::span<const std::byte> bytes() const noexcept { return {data_, size_}; }
    std::string_view text() const noexcept { return {reinterpret_cast<const char*>(data_), size_}; }

private:
    const std::byte* data_ = nullptr;
    std::size_t size_ = 0;
};

}  // namespace vpod
