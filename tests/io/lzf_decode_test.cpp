// The fast LZF decoder must agree with liblzf's reference decoder on every stream, valid or not.
#include "lzf_decode.hpp"

#include <gtest/gtest.h>
#include <lzf.h>

#include <random>
#include <vector>

namespace vpod::detail {
namespace {

std::vector<std::byte> compressible_bytes(std::mt19937& random, std::size_t size) {
    // Runs, repeats at short and long distances, and noise: every token kind LZF emits.
    std::vector<std::byte> data(size);
    for (std::size_t i = 0; i < size;) {
        const std::size_t run = 1 + random() % 300;
        const unsigned kind = random() % 4;
        for (std::size_t j = 0; j < run && i < size; ++j, ++i) {
            if (kind == 0) data[i] = std::byte{0};
            else if (kind == 1 && i >= 3) data[i] = data[i - 3];
            else if (kind == 2 && i >= 1000) data[i] = data[i - 1000];
            else data[i] = static_cast<std::byte>(random());
        }
    }
    return data;
}

TEST(LzfDecode, AgreesWithLiblzfOnValidStreams) {
    std::mt19937 random(11);
    for (int trial = 0; trial < 200; ++trial) {
        const std::vector<std::byte> original = compressible_bytes(random, 1 + random() % 70000);
        std::vector<std::byte> packed(original.size() * 2 + 64);
        const unsigned packed_size = lzf_compress(original.data(), static_cast<unsigned>(original.size()),
                                                  packed.data(), static_cast<unsigned>(packed.size()));
        ASSERT_GT(packed_size, 0u);
        std::vector<std::byte> decoded(original.size());
        ASSERT_EQ(lzf_decode({packed.data(), packed_size}, decoded), original.size());
        EXPECT_EQ(decoded, original) << "trial " << trial;
    }
}

TEST(LzfDecode, RefusesWhatLiblzfRefusesOnCorruptStreams) {
    std::mt19937 random(5);
    int refused = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        const std::vector<std::byte> original = compressible_bytes(random, 1 + random() % 4000);
        std::vector<std::byte> packed(original.size() * 2 + 64);
        unsigned packed_size = lzf_compress(original.data(), static_cast<unsigned>(original.size()),
                                            packed.data(), static_cast<unsigned>(packed.size()));
        for (int flips = 0; flips < 3; ++flips) packed[random() % packed_size] = static_cast<std::byte>(random());
        packed_size -= static_cast<unsigned>(random() % 3);
        std::vector<std::byte> ours(original.size()), reference(original.size());
        const std::size_t our_size = lzf_decode({packed.data(), packed_size}, ours);
        const unsigned reference_size = lzf_decompress(packed.data(), packed_size, reference.data(),
                                                       static_cast<unsigned>(reference.size()));
        ASSERT_EQ(our_size, reference_size) << "trial " << trial;
        if (our_size == 0) ++refused;
        else EXPECT_TRUE(std::equal(ours.begin(), ours.begin() + static_cast<long>(our_size), reference.begin()));
    }
    EXPECT_GT(refused, 100) << "the corruption should break a good share of the streams";
}

}  // namespace
}  // namespace vpod::detail
