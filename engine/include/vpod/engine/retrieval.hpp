#pragma once
// The retrieve stage (paper IV-A, V): a cluster's candidates are the database entries whose
// descriptors are nearest to the cluster's by chi-squared distance. Which entries may be proposed
// (full and partial models, or full models only) and which distance ranks them are part of the
// configuration.
//
// Rankings:
//   fused  d_ESF + vfh_weight x d_VFH (the default); a cluster too sparse for normals, so with no
//          VFH, by d_ESF alone. On the first 15 tuning scenes (office30-tune, library database)
//          the right class is in the top 8 for 89 % of 66 furniture clusters on the default laser
//          (VFH alone 80 %, ESF alone 82 %) and 94 % of 18 on the sparse 360° laser (VFH 39 %:
//          10 of the 18 have no VFH; ESF 83 %). The weight puts the two distances' medians on
//          a par (ESF 0.76, VFH 226 there) at 3:4.
//   vfh    the paper's: d_VFH; clusters without a VFH get no candidates.
//   esf    d_ESF alone.
// Chi-squared of bins scaled by w is w times the distance, so the fused ranking is one exact
// top-k search over rows that hold the ESF and the weighted VFH side by side.

#include "vpod/engine/model_database.hpp"
#include "vpod/kernels/esf.hpp"
#include "vpod/kernels/histogram_search.hpp"
#include "vpod/kernels/vfh.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

namespace vpod {

enum class CandidatePool : std::uint8_t {
    all_entries,  ///< full and partial models
    full_models,  ///< the full models alone (CutKind::full)
};

enum class Ranking { fused, vfh, esf };

/// "fused", "vfh", "esf".
const char* ranking_name(Ranking ranking);

struct RetrievalConfig {
    /// The k nearest entries per cluster, those farther than max_distance dropped. 12: what fits
    /// the detector's budget (150 ms per office scan on 2 threads) with the library database;
    /// every candidate is aligned, and the right view is often past the 8th. On office30-tune
    /// (thresholds 0.6 / 0.75, one entry per model), objects found / false furniture: 12
    /// candidates 51 / 9, 16 55 / 7, 20 58 / 7; top 8 of the library without its variants (the
    /// previous default, 0.6 / 0.7) 47 / 8.
    std::size_t top_k = 12;
    /// In the ranking's distance.
    float max_distance = std::numeric_limits<float>::infinity();
    CandidatePool pool = CandidatePool::all_entries;
    Ranking ranking = Ranking::fused;
    /// The VFH distance's weight in the fused ranking; finite, > 0.
    float vfh_weight = 0.0025f;
    /// At most one entry per full model, its nearest (of the view and its cuts): k candidates are
    /// then k views, where several cuts of one view would otherwise take a third of them (office_05,
    /// top 32: 56 of 173 aligned candidates repeated a view). On office30-tune 12 such candidates
    /// find 51 objects with 9 false furniture, 16 find 55 / 7, 20 58 / 7, against 44 / 11, 48 / 11
    /// and 53 / 8 with repeats; at 32 repeats catch up (61 / 6), at twice the verification time.
    bool one_per_model = true;
};

/// Retrieval never proposes more than this many candidates per cluster: each is aligned by ICP.
inline constexpr std::size_t kMaxTopK = 4096;

/// Throws std::invalid_argument for top_k outside [1, kMaxTopK], a NaN or negative distance, or
/// a VFH weight that is not finite and > 0.
void validate_retrieval_config(const RetrievalConfig& config);

/// What describes a cluster (features.hpp); either may be missing.
struct ClusterDescriptors {
    std::optional<VfhHistogram> vfh;
    std::optional<EsfHistogram> esf;
};

/// The rows one configuration searches, built once per database: a view of the database's
/// matrices, or a copy of the pool's rows, or the fused rows (ESF and weighted VFH: 3.9 KB per
/// entry, 88 MB for a library database). Keeps views of the database's VFH and ESF rows: the
/// database must outlive it unchanged, but may be moved (a matrix's move keeps its storage), as
/// a Detector that owns both is. Const members are thread-safe.
class RetrievalIndex {
public:
    /// Throws as validate_retrieval_config, or std::invalid_argument for a database whose VFH
    /// or ESF rows are not one per entry.
    RetrievalIndex(const ModelDatabase& database, const RetrievalConfig& config);

    /// For each query, its candidates as indices into database.entries with their distances,
    /// nearest first (equal distances by ascending entry), at most `depth` (default top_k), and
    /// with one_per_model at most one per full model.
    /// Deterministic for any thread count. Throws std::invalid_argument for a depth outside
    /// [1, kMaxTopK] or a descriptor with a negative, NaN or infinite bin.
    std::vector<std::vector<Match>> search(std::span<const ClusterDescriptors> queries) const;
    std::vector<std::vector<Match>> search(std::span<const ClusterDescriptors> queries, std::size_t depth) const;

    const RetrievalConfig& config() const noexcept { return config_; }

private:
    HistogramMatrixView database_vfh_, database_esf_;
    RetrievalConfig config_;
    std::vector<std::uint32_t> entry_of_row_;  ///< the pool's entries (all: empty)
    std::vector<std::uint32_t> model_of_row_;  ///< each pool row's full model, when one_per_model
    /// The pool's rows when they are not the database's own: the fused rows, or the full models'.
    std::optional<HistogramMatrix> rows_;
    /// The fused ranking's rows for queries without a VFH: the pool's ESF (all entries: empty).
    std::optional<HistogramMatrix> esf_rows_;

    HistogramMatrixView rows() const;
    HistogramMatrixView esf_rows() const;
};

/// RetrievalIndex(database, config).search(queries): for a single search; a detector keeps its
/// index instead, since building one copies rows.
std::vector<std::vector<Match>> retrieve(const ModelDatabase& database, std::span<const ClusterDescriptors> queries,
                                         const RetrievalConfig& config);

}  // namespace vpod
