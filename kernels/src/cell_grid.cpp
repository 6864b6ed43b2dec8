#include "cell_grid.hpp"

#include "radix_sort.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <limits>
#include <memory>

namespace vpod::detail {
namespace {

constexpr std::uint64_t kMaxCellsPerAxis = std::uint64_t{1} << 20;

}  // namespace

std::optional<CellGrid> build_cell_grid(const Points& points, const std::vector<std::uint32_t>& ids, float edge) {
    const std::size_t n = ids.size();
    if (!(edge > 0.0f) || n == 0) return std::nullopt;
    CellGrid grid;
    grid.edge = edge;
    Eigen::Array3f min = Eigen::Array3f::Constant(std::numeric_limits<float>::infinity()), max = -min;
    for (const std::uint32_t i : ids) {
        min = min.min(points.col(i).array());
        max = max.max(points.col(i).array());
    }
    const float inverse_edge = 1.0f / edge;
    std::uint64_t cells = 1;
    for (int a = 0; a < 3; ++a) {
        const float span = (max[a] - min[a]) * inverse_edge;
        if (!(span < static_cast<float>(kMaxCellsPerAxis))) return std::nullopt;
        grid.dims[a] = static_cast<std::uint64_t>(span) + 1;
        cells *= grid.dims[a];
    }
    grid.origin = min;

    std::unique_ptr<WideKeyIndex[]> items(new WideKeyIndex[n]);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t position = r.begin(); position != r.end(); ++position) {
            const Eigen::Array3f cell = (points.col(ids[position]).array() - min) * inverse_edge;
            std::array<std::uint64_t, 3> c{};
            for (int a = 0; a < 3; ++a) c[a] = std::min(static_cast<std::uint64_t>(cell[a]), grid.dims[a] - 1);
            items[position] = WideKeyIndex::make(grid.key(c[0], c[1], c[2]), static_cast<std::uint32_t>(position));
        }
    });
    radix_sort(items, n, static_cast<int>(std::bit_width(cells - 1)));

    grid.x.resize(n);
    grid.y.resize(n);
    grid.z.resize(n);
    grid.ids.resize(n);
    for (std::size_t s = 0; s < n; ++s) {
        const std::uint32_t id = ids[items[s].index()];
        grid.x[s] = points(0, id);
        grid.y[s] = points(1, id);
        grid.z[s] = points(2, id);
        grid.ids[s] = id;
        if (s == 0 || items[s].key() != items[s - 1].key()) {
            grid.cell_keys.push_back(items[s].key());
            grid.cell_starts.push_back(s);
        }
    }
    grid.cell_starts.push_back(n);
    return grid;
}

}  // namespace vpod::detail
