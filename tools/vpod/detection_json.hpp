#pragma once
// A detection result as JSON: what `vpod detect` writes and what `vpod eval --explain` adds to
// its results lines, so both describe a candidate the same way.

#include "vpod/engine/detector.hpp"

#include <nlohmann/json.hpp>

namespace vpod::cli {

/// 16 numbers, row-major.
nlohmann::json matrix_json(const Eigen::Matrix4f& matrix);

/// Everything known of one candidate: model, model_id, entry, cut, cut_m, retrieval_distance, pose,
/// tilt_deg, floor_offset_m, alignment, score, two_way_score, unoccluded_points, verdict.
nlohmann::json candidate_json(const ModelDatabase& database, const Candidate& candidate);

/// One entry of detections.json per detection: its class and best candidate, and with
/// `explain` every candidate (candidate_json) by ascending retrieval distance.
nlohmann::json detection_json(const ModelDatabase& database, const Detection& detection, bool explain);

}  // namespace vpod::cli
