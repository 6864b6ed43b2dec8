#pragma once
// LZF decompression for PCD binary_compressed. liblzf's own decoder copies byte by byte and
// took three quarters of the time to load a compressed Kinect scan; this one copies in 16-byte
// chunks where the stream allows it. Compression stays with liblzf, whose decoder is the
// reference this one is tested against.

#include <cstddef>
#include <span>

namespace vpod::detail {

/// Decodes an LZF stream into `out`. Returns the number of bytes written, or 0 when the
/// stream is corrupt or would not fit (every read and write is bounds-checked).
std::size_t lzf_decode(std::span<const std::byte> in, std::span<std::byte> out);

}  // namespace vpod::detail
