#pragma once
// Exact duplicate points, left out of neighbourhood searches. Scanners and drivers emit many
// copies of one coordinate ("no return" as (0, 0, 0), sentinels); a search among m copies costs
// m per query and m^2 over all of them. A query's answer depends on its coordinates alone, and
// a k-nearest query never needs more than k copies of one point: so each coordinate keeps `cap`
// copies (k; or 1, the kept copy then counting for all of them, as a radius count or a weighted
// covariance can), the others take the answer of their coordinate's first copy, and the
// results are those of the full search.

#include "vpod/kernels/types.hpp"

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace vpod::detail {

/// Points in one search cell (about the search radius across) beyond which a neighbourhood
/// search collapses the exact copies among them first: a surface at any density a laser reaches
/// leaves far fewer there, so only duplicates make a cell this crowded.
inline constexpr std::size_t kCrowdedCell = 1024;

/// All empty when no coordinate has more than `cap` copies (the usual case): then every entry
/// is searched as it is.
struct DuplicateCopies {
    /// Positions in `ids` of the kept entries, ascending: of each coordinate the `cap` copies
    /// with the smallest columns (ties by position).
    std::vector<std::uint32_t> kept;
    /// (position in `ids` of a left-out entry, position of its leader: the kept copy of its
    /// coordinate with the smallest column), ascending by the first.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> left_out;
    /// For each kept entry, how many entries of `ids` it stands for: 1 + the left-out entries
    /// it leads.
    std::vector<std::uint32_t> copies;
};

/// Groups the entries of `ids` (finite columns of `points`) by exact coordinates (compared as
/// floats: -0 equals 0) and keeps at most `cap` (>= 1) of each group. Linear in ids.size()
/// (a radix sort of coordinate hashes), whatever the number of copies.
DuplicateCopies cap_duplicates(const Points& points, const std::vector<std::uint32_t>& ids, std::size_t cap);

}  // namespace vpod::detail
