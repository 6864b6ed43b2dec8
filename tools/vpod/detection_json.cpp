#include "detection_json.hpp"

namespace vpod::cli {

using nlohmann::json;

json matrix_json(const Eigen::Matrix4f& m) {
    json values = json::array();
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) values.push_back(m(r, c));
    return values;
}

json candidate_json(const ModelDatabase& database, const Candidate& candidate) {
    const ModelEntry& entry = database.entries[candidate.entry];
    return {{"model", database.full_models[candidate.full_model].name},
            {"model_id", candidate.full_model},
            {"class", database.classes[entry.class_id]},
            {"entry", candidate.entry},
            {"cut", cut_kind_name(entry.kind)},
            {"cut_m", entry.cut_m},
            {"retrieval_distance", candidate.retrieval_distance},
            {"pose", matrix_json(candidate.pose)},
            {"tilt_deg", candidate.tilt_deg},
            {"floor_offset_m", candidate.floor_offset},
            {"alignment", alignment_verdict_name(candidate.alignment)},
            {"score", candidate.score},
            {"two_way_score", candidate.two_way_score},
            {"unoccluded_points", candidate.unoccluded_points},
            {"verdict", candidate_verdict_name(candidate.verdict)}};
}

json detection_json(const ModelDatabase& database, const Detection& detection, bool explain) {
    json item = {{"cluster", detection.cluster},
                 {"merged_clusters", detection.merged_clusters},
                 {"split_from", detection.split_from ? json(*detection.split_from) : json(nullptr)},
                 {"class", detection.object_class ? json(*detection.object_class) : json(nullptr)}};
    static constexpr const char* kBestFields[] = {"model", "model_id", "entry", "cut", "cut_m", "pose", "score",
                                                  "two_way_score", "retrieval_distance", "unoccluded_points", "verdict"};
    const Candidate* best = detection.best_candidate();
    const json described = best ? candidate_json(database, *best) : json::object();
    for (const char* key : kBestFields) item[key] = best ? described[key] : json(nullptr);
    item["candidates"] = detection.candidates.size();
    if (explain) {
        json candidates = json::array();
        for (const Candidate& candidate : detection.candidates) candidates.push_back(candidate_json(database, candidate));
        item["explain"] = std::move(candidates);
    }
    item["points"] = detection.points;
    return item;
}

}  // namespace vpod::cli
