#include "vpod/engine/retrieval.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

constexpr std::size_t kFusedBins = kEsfBins + kVfhBins;

/// The fused row of one ESF and one VFH: ESF bins, then the VFH's times the weight.
void fuse(std::span<const float> esf, std::span<const float> vfh, float vfh_weight, std::vector<float>& out) {
    out.resize(kFusedBins);
    std::copy(esf.begin(), esf.end(), out.begin());
    std::transform(vfh.begin(), vfh.end(), out.begin() + kEsfBins, [&](float bin) { return vfh_weight * bin; });
}

}  // namespace

const char* ranking_name(Ranking ranking) {
    switch (ranking) {
        case Ranking::fused: return "fused";
        case Ranking::vfh: return "vfh";
        case Ranking::esf: return "esf";
    }
    return "?";
}

void validate_retrieval_config(const RetrievalConfig& config) {
    if (config.top_k == 0 || config.top_k > kMaxTopK)
        throw std::invalid_argument("retrieval: top_k must be in [1, " + std::to_string(kMaxTopK) + "]");
    if (std::isnan(config.max_distance) || config.max_distance < 0)
        throw std::invalid_argument("retrieval: max_distance must be >= 0");
    if (!(config.vfh_weight > 0) || !std::isfinite(config.vfh_weight))
        throw std::invalid_argument("retrieval: vfh_weight must be finite and > 0");
}

RetrievalIndex::RetrievalIndex(const ModelDatabase& database, const RetrievalConfig& config)
    : database_vfh_(database.vfh.view()), database_esf_(database.esf.view()), config_(config) {
    validate_retrieval_config(config);
    const std::size_t entries = database.entries.size();
    if (database.vfh.rows() != entries || database.esf.rows() != entries)
        throw std::invalid_argument("RetrievalIndex: the database has " + std::to_string(database.vfh.rows()) +
                                    " VFH and " + std::to_string(database.esf.rows()) + " ESF rows for " +
                                    std::to_string(entries) + " entries");
    if (config.pool == CandidatePool::full_models)
        for (std::size_t e = 0; e < entries; ++e)
            if (database.entries[e].kind == CutKind::full) entry_of_row_.push_back(static_cast<std::uint32_t>(e));
    const bool all = config.pool == CandidatePool::all_entries;
    const std::size_t pool_rows = all ? entries : entry_of_row_.size();
    const auto entry = [&](std::size_t row) { return all ? row : entry_of_row_[row]; };
    // The full-model pool holds one entry per model already.
    if (config.one_per_model && all)
        for (const ModelEntry& e : database.entries) model_of_row_.push_back(e.full_model);
    const auto copy_of = [&](const HistogramMatrix& source) {
        HistogramMatrix copy(source.dimension());
        copy.reserve(pool_rows);
        for (std::size_t row = 0; row < pool_rows; ++row) copy.append(source.row(entry(row)));
        return copy;
    };
    switch (config.ranking) {
        case Ranking::vfh:
            if (!all) rows_ = copy_of(database.vfh);
            break;
        case Ranking::esf:
            if (!all) rows_ = copy_of(database.esf);
            break;
        case Ranking::fused: {
            rows_.emplace(kFusedBins);
            rows_->reserve(pool_rows);
            std::vector<float> fused;
            for (std::size_t row = 0; row < pool_rows; ++row) {
                fuse(database.esf.row(entry(row)), database.vfh.row(entry(row)), config.vfh_weight, fused);
                rows_->append(fused);
            }
            if (!all) esf_rows_ = copy_of(database.esf);
            break;
        }
    }
}

HistogramMatrixView RetrievalIndex::rows() const {
    if (rows_) return rows_->view();
    return config_.ranking == Ranking::vfh ? database_vfh_ : database_esf_;
}

HistogramMatrixView RetrievalIndex::esf_rows() const { return esf_rows_ ? esf_rows_->view() : database_esf_; }

std::vector<std::vector<Match>> RetrievalIndex::search(std::span<const ClusterDescriptors> queries) const {
    return search(queries, config_.top_k);
}

std::vector<std::vector<Match>> RetrievalIndex::search(std::span<const ClusterDescriptors> queries, std::size_t depth) const {
    if (depth == 0 || depth > kMaxTopK)
        throw std::invalid_argument("RetrievalIndex::search: depth must be in [1, " + std::to_string(kMaxTopK) + "]");
    std::vector<std::vector<Match>> found(queries.size());
    // Each query goes to the matrix its descriptors can be compared with: the ranking's rows, or
    // for a fused query without a VFH the ESF rows; one batched search per matrix.
    HistogramMatrix main_queries(rows().dimension), esf_queries(kEsfBins);
    std::vector<std::size_t> main_of, esf_of;
    std::vector<float> fused;
    for (std::size_t q = 0; q < queries.size(); ++q) {
        const ClusterDescriptors& d = queries[q];
        switch (config_.ranking) {
            case Ranking::vfh:
                if (d.vfh) main_queries.append(*d.vfh), main_of.push_back(q);
                break;
            case Ranking::esf:
                if (d.esf) main_queries.append(*d.esf), main_of.push_back(q);
                break;
            case Ranking::fused:
                if (d.esf && d.vfh) {
                    fuse(*d.esf, *d.vfh, config_.vfh_weight, fused);
                    main_queries.append(fused);
                    main_of.push_back(q);
                } else if (d.esf) {
                    esf_queries.append(*d.esf);
                    esf_of.push_back(q);
                }
                break;
        }
    }
    const auto run = [&](const HistogramMatrixView& rows, const HistogramMatrix& batch, const std::vector<std::size_t>& of) {
        if (batch.rows() == 0 || rows.rows == 0) return;
        std::vector<std::vector<Match>> matches = top_k_batch(rows, batch.view(), depth, config_.max_distance, model_of_row_);
        for (std::size_t b = 0; b < matches.size(); ++b) {
            if (!entry_of_row_.empty())
                for (Match& match : matches[b]) match.index = entry_of_row_[match.index];
            found[of[b]] = std::move(matches[b]);
        }
    };
    run(rows(), main_queries, main_of);
    run(esf_rows(), esf_queries, esf_of);
    return found;
}

std::vector<std::vector<Match>> retrieve(const ModelDatabase& database, std::span<const ClusterDescriptors> queries,
                                         const RetrievalConfig& config) {
    return RetrievalIndex(database, config).search(queries);
}

}  // namespace vpod
