#include "vpod/kernels/clustering.hpp"

#include "duplicates.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

constexpr int kAxisBits = 21;
constexpr std::int64_t kAxisCells = std::int64_t{1} << kAxisBits;
constexpr std::uint64_t kAxisMask = (std::uint64_t{1} << kAxisBits) - 1;
constexpr std::uint64_t kEmptyKey = std::numeric_limits<std::uint64_t>::max();
constexpr std::uint32_t kNoCell = std::numeric_limits<std::uint32_t>::max();

std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
    return static_cast<std::uint64_t>(x) | static_cast<std::uint64_t>(y) << kAxisBits |
           static_cast<std::uint64_t>(z) << (2 * kAxisBits);
}

std::array<std::int64_t, 3> unpack(std::uint64_t key) {
    return {static_cast<std::int64_t>(key & kAxisMask), static_cast<std::int64_t>((key >> kAxisBits) & kAxisMask),
            static_cast<std::int64_t>(key >> (2 * kAxisBits))};
}

/// Open-addressing map from a cell key to its cell number; filled once, then read concurrently.
class CellTable {
public:
    explicit CellTable(std::size_t max_cells)
        : mask_(std::bit_ceil(std::max<std::size_t>(2 * max_cells, 16)) - 1), keys_(mask_ + 1, kEmptyKey),
          cells_(mask_ + 1, kNoCell) {}

    /// The cell of `key`, numbered `next` if it is new.
    std::uint32_t insert(std::uint64_t key, std::uint32_t next) {
        std::size_t slot = hash(key);
        while (keys_[slot] != key && keys_[slot] != kEmptyKey) slot = (slot + 1) & mask_;
        if (keys_[slot] == kEmptyKey) {
            keys_[slot] = key;
            cells_[slot] = next;
        }
        return cells_[slot];
    }

    std::uint32_t find(std::uint64_t key) const {
        for (std::size_t slot = hash(key);; slot = (slot + 1) & mask_) {
            if (keys_[slot] == key) return cells_[slot];
            if (keys_[slot] == kEmptyKey) return kNoCell;
        }
    }

private:
    std::size_t hash(std::uint64_t key) const {
        key ^= key >> 29;
        key *= 0xbf58476d1ce4e5b9ULL;
        key ^= key >> 32;
        return static_cast<std::size_t>(key) & mask_;
    }

    std::size_t mask_;
    std::vector<std::uint64_t> keys_;
    std::vector<std::uint32_t> cells_;
};

/// Lock-free union-find in which the smaller number always becomes the root, so the final
/// roots do not depend on the order in which threads join sets.
class DisjointSets {
public:
    explicit DisjointSets(std::size_t n) : parent_(n) {
        for (std::size_t i = 0; i < n; ++i) parent_[i].store(static_cast<std::uint32_t>(i), std::memory_order_relaxed);
    }

    std::uint32_t find(std::uint32_t x) {
        for (;;) {
            std::uint32_t parent = parent_[x].load(std::memory_order_acquire);
            if (parent == x) return x;
            const std::uint32_t grandparent = parent_[parent].load(std::memory_order_acquire);
            if (grandparent != parent) parent_[x].compare_exchange_weak(parent, grandparent, std::memory_order_acq_rel);
            x = grandparent;
        }
    }

    void unite(std::uint32_t a, std::uint32_t b) {
        for (;;) {
            a = find(a);
            b = find(b);
            if (a == b) return;
            if (a > b) std::swap(a, b);
            std::uint32_t expected = b;
            if (parent_[b].compare_exchange_strong(expected, a, std::memory_order_acq_rel)) return;
        }
    }

private:
    std::vector<std::atomic<std::uint32_t>> parent_;
};

/// PCL's (FLANN's) squared distance: float, accumulated in x, y, z order.
float squared_distance(const float* a, const float* b) {
    const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    float sum = dx * dx + dy * dy;
    sum += dz * dz;
    return sum;
}

float squared_distance_to_box(const float* p, const Eigen::AlignedBox3f& box) {
    float sum = 0.0f;
    for (int a = 0; a < 3; ++a) {
        const float gap = std::max({box.min()[a] - p[a], 0.0f, p[a] - box.max()[a]});
        sum += gap * gap;
    }
    return sum;
}

/// The 62 cell offsets within two cells that come after (0, 0, 0) in (z, y, x) order: each
/// unordered pair of cells is examined once. Nearer offsets first, where links are likeliest.
std::vector<std::array<std::int64_t, 3>> forward_offsets() {
    std::vector<std::array<std::int64_t, 3>> offsets;
    for (std::int64_t z = -2; z <= 2; ++z)
        for (std::int64_t y = -2; y <= 2; ++y)
            for (std::int64_t x = -2; x <= 2; ++x)
                if (z > 0 || (z == 0 && (y > 0 || (y == 0 && x > 0)))) offsets.push_back({x, y, z});
    std::stable_sort(offsets.begin(), offsets.end(), [](const auto& a, const auto& b) {
        return a[0] * a[0] + a[1] * a[1] + a[2] * a[2] < b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
    });
    return offsets;
}

/// The valid points binned into cells: the points of cell c are members[begin[c], begin[c + 1]),
/// ascending; cells are numbered in order of their smallest point. Exact duplicates link
/// exactly what their first copy links, so only that copy is a member (the link tests between
/// two cells stay linear in their distinct points); sizes[c] counts every copy.
struct CellGrid {
    std::vector<std::uint64_t> keys;
    std::vector<std::uint32_t> begin;
    std::vector<std::uint32_t> members;
    std::vector<std::size_t> sizes;
    std::vector<Eigen::AlignedBox3f> boxes;
    std::vector<std::uint32_t> cell_of_point;  // kNoCell for invalid points
};

CellGrid bin_points(const Points& points, double cell_size, CellTable& table) {
    const std::size_t n = static_cast<std::size_t>(points.cols());
    Eigen::Array3d lowest = Eigen::Array3d::Constant(std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < n; ++i)
        if (points.col(static_cast<Eigen::Index>(i)).allFinite())
            lowest = lowest.min(points.col(static_cast<Eigen::Index>(i)).cast<double>().array());

    CellGrid grid;
    std::vector<std::uint64_t> point_keys(n, kEmptyKey);
    std::atomic<bool> too_wide = false;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const auto p = points.col(static_cast<Eigen::Index>(i));
            if (!p.allFinite()) continue;
            std::array<std::int64_t, 3> cell{};
            for (int a = 0; a < 3; ++a) {
                const double offset = std::floor((static_cast<double>(p[a]) - lowest[a]) / cell_size);
                if (!(offset < static_cast<double>(kAxisCells))) {
                    too_wide = true;
                    break;
                }
                cell[a] = static_cast<std::int64_t>(offset);
            }
            point_keys[i] = pack(cell[0], cell[1], cell[2]);
        }
    });
    if (too_wide)
        throw std::invalid_argument("euclidean_clusters: the cloud spans more than 2^21 cells of tolerance/sqrt(3) "
                                    "along an axis; split it or use a larger tolerance");

    grid.cell_of_point.assign(n, kNoCell);
    std::vector<std::uint32_t> counts;
    for (std::size_t i = 0; i < n; ++i) {
        if (point_keys[i] == kEmptyKey) continue;
        const std::uint32_t cell = table.insert(point_keys[i], static_cast<std::uint32_t>(grid.keys.size()));
        if (cell == grid.keys.size()) {
            grid.keys.push_back(point_keys[i]);
            counts.push_back(0);
        }
        grid.cell_of_point[i] = cell;
        ++counts[cell];
    }
    grid.sizes.assign(counts.begin(), counts.end());
    // Only a crowded cell can make the link tests quadratic, and only exact copies crowd a cell
    // of tolerance / sqrt(3) that much, so the search for them runs only then. A copy left out
    // has a smaller-index first copy in its cell, so the cells' numbering stays as it is.
    if (!counts.empty() && *std::max_element(counts.begin(), counts.end()) > detail::kCrowdedCell) {
        // Copies share a cell, so only the crowded cells' points need looking at.
        std::vector<std::uint32_t> crowded;
        for (std::size_t i = 0; i < n; ++i)
            if (point_keys[i] != kEmptyKey && counts[grid.cell_of_point[i]] > detail::kCrowdedCell)
                crowded.push_back(static_cast<std::uint32_t>(i));
        for (const auto& [position, leader] : detail::cap_duplicates(points, crowded, 1).left_out) {
            point_keys[crowded[position]] = kEmptyKey;
            --counts[grid.cell_of_point[crowded[position]]];
        }
    }
    grid.begin.resize(counts.size() + 1);
    grid.begin[0] = 0;
    for (std::size_t c = 0; c < counts.size(); ++c) grid.begin[c + 1] = grid.begin[c] + counts[c];
    grid.members.resize(grid.begin.back());
    std::vector<std::uint32_t> next(grid.begin.begin(), grid.begin.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
        if (point_keys[i] != kEmptyKey) grid.members[next[grid.cell_of_point[i]]++] = static_cast<std::uint32_t>(i);

    grid.boxes.resize(grid.keys.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, grid.keys.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t c = r.begin(); c != r.end(); ++c) {
            Eigen::AlignedBox3f box;
            for (std::uint32_t m = grid.begin[c]; m < grid.begin[c + 1]; ++m) box.extend(points.col(grid.members[m]));
            grid.boxes[c] = box;
        }
    });
    return grid;
}

/// Whether some point of cell a and some point of cell b are linked.
bool cells_linked(const Points& points, const CellGrid& grid, std::uint32_t a, std::uint32_t b, float limit) {
    const Eigen::AlignedBox3f& box_b = grid.boxes[b];
    for (std::uint32_t i = grid.begin[a]; i < grid.begin[a + 1]; ++i) {
        const float* p = points.col(grid.members[i]).data();
        if (squared_distance_to_box(p, box_b) >= limit) continue;
        for (std::uint32_t j = grid.begin[b]; j < grid.begin[b + 1]; ++j)
            if (squared_distance(p, points.col(grid.members[j]).data()) < limit) return true;
    }
    return false;
}

}  // namespace

std::vector<Indices> euclidean_clusters(const Points& points, const ClusteringParams& params) {
    if (!(params.tolerance > 0.0f) || !std::isfinite(params.tolerance))
        throw std::invalid_argument("euclidean_clusters: tolerance must be positive and finite, got " +
                                    std::to_string(params.tolerance));
    const double tolerance = params.tolerance;
    // PCL's radius search: the radius squared in double, then compared as float.
    const float limit = static_cast<float>(tolerance * tolerance);
    // Just under tolerance / √3, so that any two points of one cell are linked even after float
    // rounding of their squared distance, while linked points are at most two cells apart.
    const double cell_size = tolerance / std::sqrt(3.0) * (1.0 - 1e-4);

    const std::size_t n = static_cast<std::size_t>(points.cols());
    CellTable table(n);
    const CellGrid grid = bin_points(points, cell_size, table);
    const std::size_t cells = grid.keys.size();
    if (cells == 0) return {};

    static const std::vector<std::array<std::int64_t, 3>> offsets = forward_offsets();
    DisjointSets sets(cells);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells, 64), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t c = r.begin(); c != r.end(); ++c) {
            const auto cell = unpack(grid.keys[c]);
            for (const auto& offset : offsets) {
                const std::int64_t x = cell[0] + offset[0], y = cell[1] + offset[1], z = cell[2] + offset[2];
                if (x < 0 || y < 0 || z < 0 || x >= kAxisCells || y >= kAxisCells || z >= kAxisCells) continue;
                const std::uint32_t other = table.find(pack(x, y, z));
                if (other == kNoCell) continue;
                const auto a = static_cast<std::uint32_t>(c);
                if (grid.boxes[a].squaredExteriorDistance(grid.boxes[other]) >= limit * 1.0001f) continue;
                if (sets.find(a) == sets.find(other)) continue;
                if (cells_linked(points, grid, a, other, limit)) sets.unite(a, other);
            }
        }
    });

    // Roots are the smallest cell numbers of their sets, and cells are numbered by smallest
    // point, so a root's first point is its cluster's smallest index.
    std::vector<std::uint32_t> root(cells);
    std::vector<std::size_t> size(cells, 0);
    for (std::size_t c = 0; c < cells; ++c) {
        root[c] = sets.find(static_cast<std::uint32_t>(c));
        size[root[c]] += grid.sizes[c];
    }
    std::vector<std::uint32_t> cluster_of_root(cells, kNoCell);
    std::vector<std::uint32_t> kept_roots;
    for (std::size_t c = 0; c < cells; ++c)
        if (root[c] == c && size[c] >= params.min_points && size[c] <= params.max_points)
            kept_roots.push_back(static_cast<std::uint32_t>(c));
    std::stable_sort(kept_roots.begin(), kept_roots.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return size[a] > size[b]; });
    std::vector<Indices> clusters(kept_roots.size());
    for (std::size_t k = 0; k < kept_roots.size(); ++k) {
        cluster_of_root[kept_roots[k]] = static_cast<std::uint32_t>(k);
        clusters[k].reserve(size[kept_roots[k]]);
    }
    for (std::size_t i = 0; i < n; ++i) {
        if (grid.cell_of_point[i] == kNoCell) continue;
        const std::uint32_t cluster = cluster_of_root[root[grid.cell_of_point[i]]];
        if (cluster != kNoCell) clusters[cluster].push_back(static_cast<std::uint32_t>(i));
    }
    return clusters;
}

std::string_view prefilter_reason(PrefilterVerdict verdict) {
    switch (verdict) {
        case PrefilterVerdict::Kept: return "kept";
        case PrefilterVerdict::TooLarge: return "too_large";
        case PrefilterVerdict::TooSmall: return "too_small";
        case PrefilterVerdict::NotNearGround: return "not_near_ground";
    }
    return "unknown";
}

PrefilterVerdict prefilter_box(const Eigen::AlignedBox3f& box, const BoxPrefilterParams& params) {
    if (box.isEmpty()) return PrefilterVerdict::TooSmall;
    const Eigen::Vector3f extent = box.sizes();
    if (extent.maxCoeff() > params.max_extent) return PrefilterVerdict::TooLarge;
    if (extent.maxCoeff() < params.min_extent) return PrefilterVerdict::TooSmall;
    if (box.min().z() - params.floor_z > params.max_bottom_above_floor) return PrefilterVerdict::NotNearGround;
    return PrefilterVerdict::Kept;
}

PrefilterVerdict prefilter_cluster(const Points& points, const Indices& cluster, const BoxPrefilterParams& params) {
    Eigen::AlignedBox3f box;
    for (const std::uint32_t i : cluster)
        if (points.col(i).allFinite()) box.extend(points.col(i));
    return prefilter_box(box, params);
}

}  // namespace vpod
