// libFuzzer target: any byte string given to the PLY parser either parses or throws IoError.
#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        const vpod::CloudFile file = vpod::parse_ply({reinterpret_cast<const std::byte*>(data), size}, "fuzz.ply");
        if (!file.cloud.inconsistency().empty()) __builtin_trap();
    } catch (const vpod::IoError&) {
    }
    return 0;
}
