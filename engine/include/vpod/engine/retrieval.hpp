#pragma once
// The retrieve stage (paper IV-A, V): a cluster's candidates are the database entries whose VFH
// is nearest to the cluster's by chi-squared distance. Which entries may be proposed is part of
// the configuration: full and partial models (VPOD) or full models only (plain VFH).

#include "vpod/engine/model_database.hpp"
#include "vpod/kernels/histogram_search.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace vpod {

enum class CandidatePool : std::uint8_t {
    all_entries,  ///< full and partial models
    full_models,  ///< the full models alone (CutKind::full)
};

struct RetrievalConfig {
    /// The k nearest entries per cluster, those farther than max_vfh_distance dropped.
    std::size_t top_k = 8;
    float max_vfh_distance = std::numeric_limits<float>::infinity();
    CandidatePool pool = CandidatePool::all_entries;
};

/// Retrieval never proposes more than this many candidates per cluster: each is aligned by ICP.
inline constexpr std::size_t kMaxTopK = 4096;

/// Throws std::invalid_argument for top_k outside [1, kMaxTopK] or a NaN or negative distance.
void validate_retrieval_config(const RetrievalConfig& config);

/// For each row of `queries`, its candidates as indices into database.entries with their
/// distances, nearest first (equal distances by ascending entry). Deterministic for any thread
/// count. Throws as validate_retrieval_config and top_k_batch.
std::vector<std::vector<Match>> retrieve(const ModelDatabase& database, const HistogramMatrix& queries,
                                         const RetrievalConfig& config);

}  // namespace vpod
