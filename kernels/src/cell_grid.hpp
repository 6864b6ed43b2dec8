#pragma once
// A uniform grid of cubic cells over a cloud, its points sorted by cell into SoA arrays, for
// the neighbourhood scans that a k-d tree answers one walk per query: all points of one cell
// share the runs of the cells around it (a row of cells along x is one contiguous run).

#include "vpod/kernels/types.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace vpod::detail {

/// key = x + dims[0] * (y + dims[1] * z) in cell coordinates.
struct CellGrid {
    float edge = 0;
    Eigen::Array3f origin;
    std::array<std::uint64_t, 3> dims{};
    std::vector<float> x, y, z;  ///< the points, cell by cell
    std::vector<std::uint32_t> ids;  ///< their columns in the cloud
    std::vector<std::uint64_t> cell_keys;  ///< the non-empty cells, ascending
    std::vector<std::size_t> cell_starts;  ///< one more than cell_keys: the end of the last cell

    std::array<std::uint64_t, 3> coordinates(std::uint64_t key) const {
        return {key % dims[0], key / dims[0] % dims[1], key / dims[0] / dims[1]};
    }
    std::uint64_t key(std::uint64_t cx, std::uint64_t cy, std::uint64_t cz) const {
        return cx + dims[0] * (cy + dims[1] * cz);
    }

    /// run(begin, end) over positions of x/y/z for the points of the cells within `radius`
    /// cells of `cell` (a (2 radius + 1)^3 block clipped to the grid), one call per row.
    template <class Run>
    void for_each_run(const std::array<std::uint64_t, 3>& cell, std::uint64_t radius, const Run& run) const;
};

/// The grid of `ids` (finite columns of `points`) with cells of `edge`, or nothing when the
/// edge is not positive or the cloud spans too many cells per axis.
std::optional<CellGrid> build_cell_grid(const Points& points, const std::vector<std::uint32_t>& ids, float edge);

template <class Run>
void CellGrid::for_each_run(const std::array<std::uint64_t, 3>& cell, std::uint64_t radius, const Run& run) const {
    std::array<std::uint64_t, 3> low{}, high{};
    for (int a = 0; a < 3; ++a) {
        low[a] = cell[a] >= radius ? cell[a] - radius : 0;
        high[a] = std::min(cell[a] + radius, dims[a] - 1);
    }
    for (std::uint64_t cz = low[2]; cz <= high[2]; ++cz)
        for (std::uint64_t cy = low[1]; cy <= high[1]; ++cy) {
            const auto first = std::lower_bound(cell_keys.begin(), cell_keys.end(), key(low[0], cy, cz));
            const auto last = std::upper_bound(first, cell_keys.end(), key(high[0], cy, cz));
            const std::size_t begin = cell_starts[static_cast<std::size_t>(first - cell_keys.begin())];
            const std::size_t end = cell_starts[static_cast<std::size_t>(last - cell_keys.begin())];
            if (begin != end) run(begin, end);
        }
}

}  // namespace vpod::detail
