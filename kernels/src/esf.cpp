#include "vpod/kernels/esf.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod {
namespace {

constexpr int kGrid = 64;
constexpr int kHalfGrid = kGrid / 2;
constexpr int kBinsPerBlock = 64;

/// The 64³ occupancy grid, one bit per cell (word x * 64 + y, bit z): 32 KB, so line tracing
/// stays in the L1 cache, and marking a point's 3 x 3 x 3 cells is a dilation by shifts and ORs.
class OccupancyGrid {
public:
    OccupancyGrid() : words_(kGrid * kGrid, 0) {}
    void mark(const std::array<int, 3>& cell) { words_[word(cell[0], cell[1])] |= std::uint64_t{1} << cell[2]; }
    bool occupied(int x, int y, int z) const { return (words_[word(x, y)] >> z) & 1u; }

    /// Every cell next to a marked one (26-neighbourhood) marked too; nothing wraps around.
    void dilate() {
        for (std::uint64_t& w : words_) w |= (w << 1) | (w >> 1);
        std::vector<std::uint64_t> along_y(words_.size());
        for (int x = 0; x < kGrid; ++x)
            for (int y = 0; y < kGrid; ++y)
                along_y[word(x, y)] = words_[word(x, y)] | (y > 0 ? words_[word(x, y - 1)] : 0) |
                                      (y + 1 < kGrid ? words_[word(x, y + 1)] : 0);
        for (int x = 0; x < kGrid; ++x)
            for (int y = 0; y < kGrid; ++y)
                words_[word(x, y)] = along_y[word(x, y)] | (x > 0 ? along_y[word(x - 1, y)] : 0) |
                                     (x + 1 < kGrid ? along_y[word(x + 1, y)] : 0);
    }

private:
    static std::size_t word(int x, int y) { return static_cast<std::size_t>(x * kGrid + y); }
    std::vector<std::uint64_t> words_;
};

using Cell = std::array<int, 3>;

/// PCL's cell of a scaled coordinate (cells 31 and 32 meet at 0), clamped to the grid.
int cell_of(float coordinate) {
    const float cell = coordinate < 0.0f ? std::floor(coordinate) + kHalfGrid : std::ceil(coordinate) + kHalfGrid - 1;
    return std::clamp(static_cast<int>(cell), 0, kGrid - 1);
}


Cell cell_of(const Eigen::Vector3f& point) { return {cell_of(point.x()), cell_of(point.y()), cell_of(point.z())}; }

enum class LineKind { in, out, mixed };

struct TracedLine {
    LineKind kind;
    float occupied_fraction;  ///< of the cells, when mixed
    int occupied;             ///< occupied cells on the line
    int cells;                ///< cells on the line
};

/// PCL's lci: a 3-D Bresenham walk from `from` to `to`, counting the occupied cells. The walk
/// visits `from` and every intermediate cell, then the one it stops on (not always `to`).
TracedLine trace(const OccupancyGrid& grid, const Cell& from, const Cell& to) {
    Cell at = from;
    std::array<int, 3> step{}, length{};
    for (int axis = 0; axis < 3; ++axis) {
        const int delta = to[axis] - from[axis];
        step[axis] = delta < 0 ? -1 : 1;
        length[axis] = std::abs(delta);
    }
    // The major axis advances every cell; the other two follow their error terms, in PCL's order.
    int major = 2, first = 1, second = 0;
    if (length[0] >= length[1] && length[0] >= length[2]) major = 0, first = 1, second = 2;
    else if (length[1] >= length[0] && length[1] >= length[2]) major = 1, first = 0, second = 2;
    const int major_twice = 2 * length[major];
    int error_first = 2 * length[first] - length[major];
    int error_second = 2 * length[second] - length[major];
    int cells = 0, occupied = 0;
    for (int i = 1; i < length[major]; ++i) {
        ++cells;
        occupied += grid.occupied(at[0], at[1], at[2]);
        if (error_first > 0) {
            at[first] += step[first];
            error_first -= major_twice;
        }
        if (error_second > 0) {
            at[second] += step[second];
            error_second -= major_twice;
        }
        error_first += 2 * length[first];
        error_second += 2 * length[second];
        at[major] += step[major];
    }
    ++cells;
    occupied += grid.occupied(at[0], at[1], at[2]);
    if (occupied >= cells - 1) return {LineKind::in, 0.0f, occupied, cells};
    if (occupied <= 7) return {LineKind::out, 0.0f, occupied, cells};
    return {LineKind::mixed, static_cast<float>(occupied) / static_cast<float>(cells), occupied, cells};
}

/// round(value / max * 63) as PCL rounds (half away from zero), for values in [0, max].
int bin_of(float fraction) {
    return static_cast<int>(std::floor(fraction * (kBinsPerBlock - 1) + 0.5f));
}

/// A uniform index below n from one 64-bit draw (n < 2^32): the same on every standard library,
/// which std::uniform_int_distribution is not.
std::uint32_t draw_index(std::mt19937_64& random, std::uint32_t n) {
    return static_cast<std::uint32_t>(((random() >> 32) * n) >> 32);
}

/// The histogram blocks, in output order.
enum Block { a3_in, a3_out, a3_mixed, d3_in, d3_out, d3_mixed, d2_in, d2_out, d2_mixed, d2_ratio, kBlocks };
constexpr std::array<float, kBlocks> kBlockWeight = {0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 1.0f, 0.5f, 2.0f, 2.0f, 1.0f};

std::optional<EsfHistogram> esf_of_finite(std::vector<Eigen::Vector3f> points, const EsfParams& params) {
    if (params.samples == 0) throw std::invalid_argument("compute_esf: samples must be at least 1");
    if (params.attempts_per_sample == 0) throw std::invalid_argument("compute_esf: attempts_per_sample must be at least 1");
    if (points.size() < 3 || points.size() > std::numeric_limits<std::uint32_t>::max()) return std::nullopt;

    // Centre on the mean and scale the farthest point to 32 cells out (PCL's scale_points_unit_sphere).
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3f& p : points) sum += p.cast<double>();
    const Eigen::Vector3f mean = (sum / static_cast<double>(points.size())).cast<float>();
    float farthest = 0.0f;
    for (Eigen::Vector3f& p : points) {
        p -= mean;
        farthest = std::max(farthest, p.norm());
    }
    if (!(farthest > 0.0f)) return std::nullopt;
    const float scale = 1.0f / farthest * static_cast<float>(kHalfGrid);
    std::vector<Cell> cells(points.size());
    OccupancyGrid grid;
    for (std::size_t i = 0; i < points.size(); ++i) {
        points[i] *= scale;
        cells[i] = cell_of(points[i]);
        grid.mark(cells[i]);
    }
    grid.dilate();

    std::array<std::array<float, kBinsPerBlock>, kBlocks> blocks{};
    struct Side {
        float length;
        LineKind kind;
    };
    std::vector<Side> sides;  // three per triple: p1p2, p1p3, p2p3
    struct Triangle {
        float root_area;
        float weight;  // PCL's wt_d3: 0 out, 1 in, else the occupied fraction
    };
    std::vector<Triangle> triangles;
    sides.reserve(3 * std::size_t{params.samples});
    triangles.reserve(params.samples);

    std::mt19937_64 random(params.seed);
    const auto n = static_cast<std::uint32_t>(points.size());
    const std::uint64_t budget = std::uint64_t{params.samples} * params.attempts_per_sample;
    constexpr float kHalfPi = std::numbers::pi_v<float> / 2.0f;
    // A dot product that rounds past 1 has no angle (PCL converts the NaN to an int): -1, drawn again.
    const auto angle_bin = [&](const Eigen::Vector3f& u, const Eigen::Vector3f& v) {
        const float angle = std::acos(std::abs(u.dot(v)));
        return std::isfinite(angle) ? bin_of(angle / kHalfPi) : -1;
    };
    for (std::uint64_t attempt = 0; attempt < budget && triangles.size() < params.samples; ++attempt) {
        const std::uint32_t i1 = draw_index(random, n), i2 = draw_index(random, n), i3 = draw_index(random, n);
        if (i1 == i2 || i1 == i3 || i2 == i3) continue;
        const Eigen::Vector3f &p1 = points[i1], &p2 = points[i2], &p3 = points[i3];
        Eigen::Vector3f v21 = p2 - p1, v31 = p3 - p1, v23 = p2 - p3;
        const float a = v21.norm(), b = v31.norm(), c = v23.norm(), s = (a + b + c) * 0.5f;
        const float heron = s * (s - a) * (s - b) * (s - c);
        if (!(heron > 0.001f)) continue;
        v21 /= a;
        v31 /= b;
        v23 /= c;
        const int th1 = angle_bin(v21, v31), th2 = angle_bin(v23, v31), th3 = angle_bin(v23, v21);
        if (std::min({th1, th2, th3}) < 0 || std::max({th1, th2, th3}) >= kBinsPerBlock) continue;

        const TracedLine l12 = trace(grid, cells[i1], cells[i2]);
        const TracedLine l13 = trace(grid, cells[i1], cells[i3]);
        const TracedLine l23 = trace(grid, cells[i2], cells[i3]);
        for (const TracedLine* line : {&l12, &l13, &l23})
            if (line->kind == LineKind::mixed) blocks[d2_ratio][bin_of(line->occupied_fraction)] += 1.0f;
        sides.push_back({a, l12.kind});
        sides.push_back({b, l13.kind});
        sides.push_back({c, l23.kind});

        const int occupied = l12.occupied + l13.occupied + l23.occupied;
        const int traced = l12.cells + l13.cells + l23.cells;
        Block angles;
        float weight;
        if (occupied <= 21) angles = a3_out, weight = 0.0f;
        else if (traced - occupied < 4) angles = a3_in, weight = 1.0f;
        else angles = a3_mixed, weight = static_cast<float>(occupied) / static_cast<float>(traced);
        // Each angle is weighted by the cell count of a line, as PCL pairs them.
        blocks[angles][th1] += static_cast<float>(l23.cells) / 32.0f;
        blocks[angles][th2] += static_cast<float>(l12.cells) / 32.0f;
        blocks[angles][th3] += static_cast<float>(l13.cells) / 32.0f;
        triangles.push_back({std::sqrt(std::sqrt(heron)), weight});
    }
    if (triangles.empty()) return std::nullopt;

    float longest_side = 0.0f, largest_root_area = 0.0f;
    for (const Side& side : sides) longest_side = std::max(longest_side, side.length);
    for (const Triangle& t : triangles) largest_root_area = std::max(largest_root_area, t.root_area);
    for (const Triangle& t : triangles) {
        const Block block = t.weight >= 0.999f ? d3_in : t.weight <= 0.001f ? d3_out : d3_mixed;
        blocks[block][bin_of(t.root_area / largest_root_area)] += 1.0f;
    }
    for (const Side& side : sides) {
        const Block block = side.kind == LineKind::in ? d2_in : side.kind == LineKind::out ? d2_out : d2_mixed;
        blocks[block][bin_of(side.length / longest_side)] += 1.0f;
    }

    EsfHistogram histogram;
    float total = 0.0f;
    for (int b = 0; b < kBlocks; ++b)
        for (int bin = 0; bin < kBinsPerBlock; ++bin) {
            const float value = blocks[b][bin] * kBlockWeight[b];
            histogram[static_cast<std::size_t>(b * kBinsPerBlock + bin)] = value;
            total += value;
        }
    for (float& bin : histogram) bin /= total;
    return histogram;
}

}  // namespace

std::optional<EsfHistogram> compute_esf(const Points& points, const EsfParams& params) {
    std::vector<Eigen::Vector3f> finite;
    finite.reserve(static_cast<std::size_t>(points.cols()));
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (points.col(i).allFinite()) finite.push_back(points.col(i));
    return esf_of_finite(std::move(finite), params);
}

std::optional<EsfHistogram> compute_esf(const Points& points, const Indices& cluster, const EsfParams& params) {
    std::vector<Eigen::Vector3f> finite;
    finite.reserve(cluster.size());
    for (std::uint32_t i : cluster) {
        if (i >= static_cast<std::size_t>(points.cols()))
            throw std::out_of_range("compute_esf: index " + std::to_string(i) + " is past the cloud's " +
                                    std::to_string(points.cols()) + " points");
        if (points.col(i).allFinite()) finite.push_back(points.col(i));
    }
    return esf_of_finite(std::move(finite), params);
}

}  // namespace vpod
