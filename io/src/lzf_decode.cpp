#include "lzf_decode.hpp"

#include <cstdint>
#include <cstring>

namespace vpod::detail {
namespace {

constexpr std::size_t kChunk = 16;

inline void copy_chunk(std::uint8_t* to, const std::uint8_t* from) {
    std::uint8_t chunk[kChunk];
    std::memcpy(chunk, from, kChunk);
    std::memcpy(to, chunk, kChunk);
}

}  // namespace

std::size_t lzf_decode(std::span<const std::byte> in, std::span<std::byte> out) {
    const auto* ip = reinterpret_cast<const std::uint8_t*>(in.data());
    const std::uint8_t* const in_end = ip + in.size();
    auto* op = reinterpret_cast<std::uint8_t*>(out.data());
    std::uint8_t* const out_begin = op;
    std::uint8_t* const out_end = op + out.size();

    auto input_left = [&] { return static_cast<std::size_t>(in_end - ip); };
    auto output_left = [&] { return static_cast<std::size_t>(out_end - op); };

    while (ip < in_end) {
        const unsigned control = *ip++;
        if (control < 32) {  // a run of control + 1 literal bytes
            const std::size_t length = control + 1;
            if (length > input_left() || length > output_left()) return 0;
            if (input_left() >= 2 * kChunk && output_left() >= 2 * kChunk) {
                copy_chunk(op, ip);
                copy_chunk(op + kChunk, ip + kChunk);
            } else {
                std::memcpy(op, ip, length);
            }
            ip += length;
            op += length;
            continue;
        }
        // A back-reference: length - 2 in the top three bits (7 = more in the next byte),
        // distance - 1 in the low five bits and the next byte.
        std::size_t length = control >> 5;
        if (length == 7) {
            if (ip == in_end) return 0;
            length += *ip++;
        }
        length += 2;
        if (ip == in_end) return 0;
        const std::size_t distance = ((std::size_t{control} & 31) << 8) + *ip++ + 1;
        if (distance > static_cast<std::size_t>(op - out_begin) || length > output_left()) return 0;
        const std::uint8_t* ref = op - distance;
        const std::size_t rounded = (length + kChunk - 1) / kChunk * kChunk;
        if (distance >= kChunk && rounded <= output_left()) {
            // Chunks never read bytes they themselves write, because distance >= chunk size;
            // the last chunk may write past length, which the next token overwrites.
            for (std::size_t done = 0; done < length; done += kChunk) copy_chunk(op + done, ref + done);
        } else if (distance == 1) {
            std::memset(op, *ref, length);
        } else {
            for (std::size_t i = 0; i < length; ++i) op[i] = ref[i];
        }
        op += length;
    }
    return static_cast<std::size_t>(op - out_begin);
}

}  // namespace vpod::detail
