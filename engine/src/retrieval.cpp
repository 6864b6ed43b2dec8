#include "vpod/engine/retrieval.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace vpod {

void validate_retrieval_config(const RetrievalConfig& config) {
    if (config.top_k == 0 || config.top_k > kMaxTopK)
        throw std::invalid_argument("retrieval: top_k must be in [1, " + std::to_string(kMaxTopK) + "]");
    if (std::isnan(config.max_vfh_distance) || config.max_vfh_distance < 0)
        throw std::invalid_argument("retrieval: max_vfh_distance must be >= 0");
}

std::vector<std::vector<Match>> retrieve(const ModelDatabase& database, const HistogramMatrix& queries,
                                         const RetrievalConfig& config) {
    validate_retrieval_config(config);
    if (queries.rows() == 0 || database.vfh.rows() == 0) return std::vector<std::vector<Match>>(queries.rows());
    if (config.pool == CandidatePool::all_entries)
        return top_k_batch(database.vfh.view(), queries.view(), config.top_k, config.max_vfh_distance);

    HistogramMatrix rows(kVfhBins);
    std::vector<std::uint32_t> entry_of_row;
    for (std::size_t e = 0; e < database.entries.size(); ++e)
        if (database.entries[e].kind == CutKind::full) {
            rows.append(database.vfh.row(e));
            entry_of_row.push_back(static_cast<std::uint32_t>(e));
        }
    if (rows.rows() == 0) return std::vector<std::vector<Match>>(queries.rows());
    std::vector<std::vector<Match>> found = top_k_batch(rows.view(), queries.view(), config.top_k, config.max_vfh_distance);
    for (std::vector<Match>& matches : found)
        for (Match& match : matches) match.index = entry_of_row[match.index];
    return found;
}

}  // namespace vpod
