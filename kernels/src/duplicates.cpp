#include "duplicates.hpp"

#include "radix_sort.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <memory>

namespace vpod::detail {
namespace {

/// The coordinates as integers that are equal iff the floats are (adding 0 turns -0 into 0).
std::array<std::uint32_t, 3> coordinate_bits(const Points& points, std::uint32_t column) {
    return {std::bit_cast<std::uint32_t>(points(0, column) + 0.0f), std::bit_cast<std::uint32_t>(points(1, column) + 0.0f),
            std::bit_cast<std::uint32_t>(points(2, column) + 0.0f)};
}

std::uint32_t coordinate_hash(const std::array<std::uint32_t, 3>& bits) {
    std::uint64_t h = bits[0];
    h = (h ^ (std::uint64_t{bits[1]} << 32)) * 0x9e3779b97f4a7c15ULL;
    h = (h ^ (h >> 29) ^ bits[2]) * 0xbf58476d1ce4e5b9ULL;
    return static_cast<std::uint32_t>(h >> 32);
}

}  // namespace

DuplicateCopies cap_duplicates(const Points& points, const std::vector<std::uint32_t>& ids, std::size_t cap) {
    const std::size_t n = ids.size();
    DuplicateCopies result;
    if (n <= cap) return result;
    std::vector<std::uint32_t> leader(n);
    for (std::size_t i = 0; i < n; ++i) leader[i] = static_cast<std::uint32_t>(i);
    bool any_left_out = false;
    {  // the search's buffers go before the result is built
        std::unique_ptr<PackedKeyIndex[]> items(new PackedKeyIndex[n]);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i != r.end(); ++i)
                items[i] = PackedKeyIndex::make(coordinate_hash(coordinate_bits(points, ids[i])), static_cast<std::uint32_t>(i));
        });
        radix_sort(items, n, 32);
        // Only a run of equal hashes longer than cap can hold a coordinate with too many copies.
        std::vector<std::uint32_t> group;
        for (std::size_t begin = 0, end = 0; begin < n; begin = end) {
            end = begin + 1;
            while (end < n && items[end].key() == items[begin].key()) ++end;
            if (end - begin <= cap) continue;
            group.clear();
            for (std::size_t s = begin; s < end; ++s) group.push_back(items[s].index());
            const auto order = [&](std::uint32_t a, std::uint32_t b) {
                const auto bits_a = coordinate_bits(points, ids[a]), bits_b = coordinate_bits(points, ids[b]);
                if (bits_a != bits_b) return bits_a < bits_b;
                return ids[a] != ids[b] ? ids[a] < ids[b] : a < b;
            };
            std::sort(group.begin(), group.end(), order);
            for (std::size_t first = 0, last = 0; first < group.size(); first = last) {
                const auto bits = coordinate_bits(points, ids[group[first]]);
                last = first + 1;
                while (last < group.size() && coordinate_bits(points, ids[group[last]]) == bits) ++last;
                for (std::size_t copy = first + cap; copy < last; ++copy) {
                    leader[group[copy]] = group[first];
                    any_left_out = true;
                }
            }
        }
    }
    // Most clouds have no coordinate beyond `cap` copies: their callers search every entry.
    if (!any_left_out) return result;
    result.kept.reserve(n);
    std::vector<std::uint32_t> kept_slot(n);
    for (std::size_t i = 0; i < n; ++i) {
        if (leader[i] != i) {
            result.left_out.emplace_back(static_cast<std::uint32_t>(i), leader[i]);
            continue;
        }
        kept_slot[i] = static_cast<std::uint32_t>(result.kept.size());
        result.kept.push_back(static_cast<std::uint32_t>(i));
    }
    result.copies.assign(result.kept.size(), 1);
    for (const auto& [position, lead] : result.left_out) ++result.copies[kept_slot[lead]];
    return result;
}

}  // namespace vpod::detail
