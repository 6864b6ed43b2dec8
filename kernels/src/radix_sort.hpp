#pragma once
// Block-parallel stable LSD radix sort of (key, point index) items, shared by the voxel grid and
// the cell grid of the all-points k-NN. The work is cut into a fixed number of blocks,
// independent of the thread count, so that every per-block count and prefix (and hence every
// output position) is the same on any machine.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace vpod::detail {

inline constexpr std::size_t kSortBlockSize = 16384;

inline std::size_t sort_block_count(std::size_t n) { return (n + kSortBlockSize - 1) / kSortBlockSize; }

/// body(block, begin, end) for each fixed block of [0, n), in parallel.
template <class Body>
void for_each_sort_block(std::size_t n, const Body& body) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sort_block_count(n)),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t b = r.begin(); b != r.end(); ++b)
                              body(b, b * kSortBlockSize, std::min(n, (b + 1) * kSortBlockSize));
                      });
}

/// Exclusive prefix sum in place; returns the total.
inline std::size_t exclusive_scan(std::vector<std::size_t>& counts) {
    std::size_t total = 0;
    for (std::size_t& count : counts) total += std::exchange(count, total);
    return total;
}

/// A key below 2^32 and a point index in one word (key high), which halves the bytes the sort
/// moves and orders equal keys by index when compared as a whole.
struct PackedKeyIndex {
    std::uint64_t word;
    std::uint64_t key() const { return word >> 32; }
    std::uint32_t index() const { return static_cast<std::uint32_t>(word); }
    static PackedKeyIndex make(std::uint64_t key, std::uint32_t index) { return {key << 32 | index}; }
};

/// A 64-bit key and a point index.
struct WideKeyIndex {
    std::uint64_t word;
    std::uint32_t point;
    std::uint64_t key() const { return word; }
    std::uint32_t index() const { return point; }
    static WideKeyIndex make(std::uint64_t key, std::uint32_t index) { return {key, index}; }
};

/// Stable sort of items[0, n) on the low `key_bits` bits of their keys. Being stable, items of
/// one key keep their order. Digits are as narrow as the pass count allows, to keep the
/// scatter's write streams few.
template <class Item>
void radix_sort(std::unique_ptr<Item[]>& items, std::size_t n, int key_bits) {
    constexpr int kMaxDigitBits = 11;
    const int passes = (key_bits + kMaxDigitBits - 1) / kMaxDigitBits;
    if (passes == 0) return;
    const int digit_bits = (key_bits + passes - 1) / passes;
    const std::size_t buckets = std::size_t{1} << digit_bits, blocks = sort_block_count(n);
    std::unique_ptr<Item[]> buffer(new Item[n]);
    std::vector<std::size_t> offsets(blocks * buckets);
    for (int pass = 0; pass < passes; ++pass) {
        const int shift = pass * digit_bits;
        const auto digit = [&](const Item& item) { return static_cast<std::size_t>(item.key() >> shift) & (buckets - 1); };
        for_each_sort_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
            std::size_t* histogram = &offsets[b * buckets];
            std::fill(histogram, histogram + buckets, std::size_t{0});
            for (std::size_t i = begin; i < end; ++i) ++histogram[digit(items[i])];
        });
        std::size_t total = 0;
        for (std::size_t d = 0; d < buckets; ++d)
            for (std::size_t b = 0; b < blocks; ++b) total += std::exchange(offsets[b * buckets + d], total);
        for_each_sort_block(n, [&](std::size_t b, std::size_t begin, std::size_t end) {
            std::size_t* next = &offsets[b * buckets];
            for (std::size_t i = begin; i < end; ++i) buffer[next[digit(items[i])]++] = items[i];
        });
        items.swap(buffer);
    }
}

}  // namespace vpod::detail
