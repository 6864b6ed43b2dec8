#pragma once
// Replacing a file so that readers never see a partial one.
//
// What an output path names decides how it is written:
//   - a regular file, or nothing yet: a temporary file in the target's folder, flushed and
//     renamed over it, so readers see the old file or the complete new one. A symbolic link is
//     followed: its target is replaced and the link stays.
//   - "-" (standard output) or a descriptor path (/dev/stdout, /dev/stderr, /dev/fd/N,
//     /proc/self/fd/N): written through that descriptor of this process, so a redirected
//     standard output gets the bytes in order with what the program prints.
//   - a character device (/dev/null, a terminal) or a FIFO: opened and streamed to; the device
//     or pipe stays what it was.
//   - anything else (a folder, a block device, a socket): refused.

#include <filesystem>
#include <span>
#include <string_view>

namespace vpod {

/// Writes `contents` to `path` as described above. Throws IoError naming `path`; a file that
/// was there survives a failure unchanged.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

/// Whether write_file_atomically streams to `path` ("-", a descriptor path, a character device, a
/// FIFO) rather than replacing a file there.
bool streams_to(const std::filesystem::path& path);

/// One output of write_files_atomically.
struct FileContents {
    std::filesystem::path path;
    std::string_view contents;
};

/// Writes several outputs of one command so that a failure leaves them all as they were: every
/// file is written in full to its temporary first, then the streams are written, and only then
/// is each temporary renamed into place (a rename does not fail for want of space). Throws
/// IoError naming the output that failed.
void write_files_atomically(std::span<const FileContents> files);

}  // namespace vpod
