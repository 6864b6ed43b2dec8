#pragma once
// A scan's evaluation record as one results line of `vpod eval` (results.jsonl), and back:
// `vpod eval merge` rebuilds the report from these lines alone, so reading one is a parser of
// files from elsewhere and checks every value it accepts.

#include "vpod/engine/evaluation.hpp"

#include <nlohmann/json.hpp>

namespace vpod::cli {

/// The layout of a record's candidates: 2 holds their evidence ([vfh distance, class, alignment
/// verdict, score, two-way score, unoccluded points, object pose]) for decide() to replay.
inline constexpr unsigned kScanRecordFormat = 2;

/// {"record": 2, "clusters": [...], "furniture": [...]} (the caller adds "item" and its own keys).
nlohmann::json scan_record_json(const ScanRecord& record);

/// The record of a line scan_record_json wrote. Throws std::invalid_argument naming the
/// first bad value (a JSON pointer): another record format, a missing key or wrong type, a
/// negative or non-finite distance, a share or score outside [0, 1], an unknown alignment
/// verdict, a non-finite pose, a negative symmetry.
ScanRecord scan_record_from_json(const nlohmann::json& line);

}  // namespace vpod::cli
