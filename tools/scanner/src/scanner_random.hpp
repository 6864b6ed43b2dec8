#pragma once
// Counter-based random numbers: every draw is a pure function of (seed, item, draw), so results
// never depend on which thread handles an item or in which order.

#include <cmath>
#include <cstdint>

namespace vpod::scanner::detail {

/// SplitMix64's finaliser: a bijection with full avalanche, enough for simulation noise.
constexpr std::uint64_t mix64(std::uint64_t x) noexcept {
    x ^= x >> 30;
    x *= 0xBF58476D1CE4E5B9ULL;
    x ^= x >> 27;
    x *= 0x94D049BB133111EBULL;
    x ^= x >> 31;
    return x;
}

/// The random stream of one item (a ray): draws are numbered 0, 1, 2 ...
class CounterRng {
public:
    CounterRng(std::uint64_t seed, std::uint64_t item) noexcept
        : key_(mix64(mix64(seed + 0x9E3779B97F4A7C15ULL) ^ item)) {}

    /// Uniform in [0, 1), 24 bits: every value is exact in float.
    float uniform(std::uint32_t draw) const noexcept {
        return static_cast<float>(mix64(key_ + draw * 0x9E3779B97F4A7C15ULL) >> 40) * 0x1p-24f;
    }

    /// Two independent standard normal values by Marsaglia's polar method (no trigonometry),
    /// using draws draw .. draw + 2 * kTries - 1. Gives 0, 0 in the ~1e-19 case that every try
    /// is rejected.
    void normal_pair(std::uint32_t draw, float& a, float& b) const noexcept {
        float u, v;
        const float s = disc_point(draw, u, v);
        const float scale = s > 0 ? std::sqrt(-2.0f * std::log(s) / s) : 0.0f;
        a = u * scale;
        b = v * scale;
    }

    /// A point uniform in the unit disc by rejection from the square, using draws draw ..
    /// draw + 2 * kTries - 1; returns its squared radius (0 and the centre if all tries fail).
    float disc_point(std::uint32_t draw, float& u, float& v) const noexcept {
        for (std::uint32_t k = 0; k < kTries; ++k) {
            u = 2.0f * uniform(draw + 2 * k) - 1.0f;
            v = 2.0f * uniform(draw + 2 * k + 1) - 1.0f;
            const float s = u * u + v * v;
            if (s > 0 && s < 1) return s;
        }
        u = v = 0;
        return 0;
    }

    /// Tries of a rejection draw; each is accepted with probability pi / 4.
    static constexpr std::uint32_t kTries = 28;

private:
    std::uint64_t key_;
};

}  // namespace vpod::scanner::detail
