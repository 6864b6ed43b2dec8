// libFuzzer target: any byte string given to the .vpod decoder either decodes or throws
// IoError. Section checksums stop most mutations early; the checks behind them are covered by
// the unit tests' deliberate damages.
#include "vpod/engine/database_file.hpp"
#include "vpod/io/error.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        const vpod::ModelDatabase database = vpod::decode_database({reinterpret_cast<const std::byte*>(data), size}, "fuzz.vpod");
        if (database.vfh.rows() != database.entries.size() || database.esf.rows() != database.entries.size())
            __builtin_trap();
    } catch (const vpod::IoError&) {
    }
    return 0;
}
