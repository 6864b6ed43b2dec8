#pragma once
// A scan's evaluation record as one results line of `vpod eval` (results.jsonl), and back:
// `vpod eval merge` rebuilds the report from these lines alone, so reading one is a parser of
// files from elsewhere and checks every value it accepts.

#include "vpod/engine/evaluation.hpp"

#include <nlohmann/json.hpp>

namespace vpod::cli {

/// The layout of a record. 2: each candidate's evidence ([vfh distance, class, alignment verdict,
/// score, two-way score, unoccluded points, object pose]) for decide() to replay; 3 adds each
/// cluster's truth object type, and every chair and table of the ground truth (not only the
/// seen ones) with its type and whether it was seen, for the object level; 4 adds each cluster's
/// class_rank, for candidate recall.
inline constexpr unsigned kScanRecordFormat = 5;

/// {"record": 4, "clusters": [...], "furniture": [...]} (the caller adds "item" and its own keys).
nlohmann::json scan_record_json(const ScanRecord& record);

/// The record of a line scan_record_json wrote. Throws std::invalid_argument naming the
/// first bad value (a JSON pointer): another record format, a missing key or wrong type, a
/// negative or non-finite distance, a share or score outside [0, 1], an unknown alignment
/// verdict, a non-finite pose, a class rank outside [1, kRankDepth] or of a cluster that is not
/// furniture, a negative symmetry, furniture of a class other than chair and table, or with a
/// cluster of its own but not seen.
ScanRecord scan_record_from_json(const nlohmann::json& line);

}  // namespace vpod::cli
