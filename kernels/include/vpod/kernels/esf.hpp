#pragma once
// The Ensemble of Shape Functions (Wohlkinger & Vincze 2011) of a cluster, as PCL 1.13's
// pcl::ESFEstimation computes it, but repeatable: PCL reseeds rand() from the clock on every
// call, vpod draws from a seeded generator, so the same cloud and seed give the same histogram
// on every machine and thread count. It needs no normals, so it describes sparse clusters that
// VFH cannot, and it compares partial views well (issue 15: 93 % / 92 % right class in the top 8
// on dense / sparse office clusters, VFH 87 % / 60 %).
//
// The cloud is centred on its mean and scaled so its farthest point lies 32 cells out; each
// point marks its 3 x 3 x 3 cells of a 64³ occupancy grid. `samples` triples of distinct points
// are drawn (a triple whose triangle has Heron product s(s-a)(s-b)(s-c) <= 0.001 in grid units,
// or an angle bin that cannot be computed, is drawn again). The lines between the points are
// traced through the grid and classed in (all cells occupied), out (at most 7) or mixed:
//   0-191    A3, the triangle's angles, in / out / mixed (by the three lines' occupancy);
//   192-383  D3, the square root of its area, in / out / mixed;
//   384-575  D2, the three side lengths, in / out / mixed;
//   576-639  the occupied fraction of the mixed lines.
// Blocks of 64 bins each with PCL's weights (0.5 for A3 and for D3 in and out, 1 for D3 mixed,
// 0.5 for D2 in, 2 for D2 out and mixed, 1 for the ratios), the whole normalised to sum to 1.
//
// Against PCL: the same computation on a different random sample, so the two agree in
// distribution (tests/oracle/esf_oracle_test.cpp), not bin for bin. Departures, all where PCL
// misbehaves: grid cells are clamped to the grid (PCL indexes past it when rounding puts the
// farthest point beyond 32), an attempt budget stops a cloud with no valid triangle (PCL loops
// forever), and NaN angles are rejected explicitly.

#include "vpod/kernels/types.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace vpod {

constexpr std::size_t kEsfBins = 640;
using EsfHistogram = std::array<float, kEsfBins>;

struct EsfParams {
    /// Point triples drawn (PCL: 20,000). Cost is linear in it, about 1 µs per triple; fewer
    /// triples make a noisier histogram.
    std::uint32_t samples = 20000;
    /// The generator's seed: the triples drawn depend only on it and the cloud's point order.
    std::uint64_t seed = 0x45534621;
    /// Draws allowed per triple before giving up on a degenerate cloud (collinear points).
    std::uint32_t attempts_per_sample = 20;
};

/// ESF of the finite columns of `points`; NaN columns are skipped. nullopt when fewer than 3
/// finite points remain, they all coincide, or no valid triangle turns up within the attempt
/// budget. A budget that runs out after some triples were drawn gives the histogram of those.
/// Throws std::invalid_argument for samples == 0 or attempts_per_sample == 0.
std::optional<EsfHistogram> compute_esf(const Points& points, const EsfParams& params = {});

/// ESF of the columns listed in `cluster`. Also std::out_of_range for an index past the last
/// column.
std::optional<EsfHistogram> compute_esf(const Points& points, const Indices& cluster, const EsfParams& params = {});

}  // namespace vpod
