#pragma once
// VFH-shaped histograms for the search tests and benchmarks: blocks of 45, 45, 45, 45 and 128
// bins (three angle histograms, the distance histogram, the viewpoint histogram), each a noisy
// peak with empty tails, normalised to sum 100.

#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

namespace vpod::test {

inline std::vector<float> vfh_like(std::mt19937& generator) {
    static constexpr std::size_t block_sizes[] = {45, 45, 45, 45, 128};
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<float> histogram;
    for (const std::size_t size : block_sizes) {
        const float centre = unit(generator) * static_cast<float>(size);
        const float width = 1.5f + unit(generator) * static_cast<float>(size) / 6.0f;
        std::vector<float> block(size);
        float total = 0.0f;
        for (std::size_t i = 0; i < size; ++i) {
            const float offset = (static_cast<float>(i) - centre) / width;
            const float value = std::exp(-0.5f * offset * offset) * (0.7f + 0.6f * unit(generator));
            block[i] = value < 0.02f ? 0.0f : value;
            total += block[i];
        }
        for (const float value : block) histogram.push_back(total > 0.0f ? value * 100.0f / total : 0.0f);
    }
    return histogram;
}

}  // namespace vpod::test
