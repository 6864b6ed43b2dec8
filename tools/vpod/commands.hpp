#pragma once
// Each subcommand of the vpod program registers itself on the top-level app.

#include "vpod/engine/evaluation.hpp"
#include "vpod/scanner/scene.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <vector>

namespace vpod::cli {

/// Exit statuses shared by every subcommand.
enum ExitStatus : int { kSuccess = 0, kUsageError = 1, kInputError = 2 };

void add_info_command(CLI::App& app);
void add_convert_command(CLI::App& app);
void add_segment_command(CLI::App& app);
void add_vfh_command(CLI::App& app);
void add_scan_command(CLI::App& app);
void add_synth_command(CLI::App& app);
void add_acquire_command(CLI::App& app);
void add_db_command(CLI::App& app);
void add_detect_command(CLI::App& app);
void add_eval_command(CLI::App& app);

/// The objects of a `.gt.json` (label, class, pose, heading symmetry of its type): what
/// evaluation.hpp scores clusters against. Throws IoError naming the file.
std::vector<TruthObject> read_truth_objects(const std::filesystem::path& truth_path);
/// The same from a `.gt.json` already read; `truth_path` labels errors.
std::vector<TruthObject> read_truth_objects(const nlohmann::json& truth, const std::filesystem::path& truth_path);

/// The objects' floor poses moved from the scan's frame into the world's by `input_to_world`
/// (PreparedScan's), where detections are posed.
void move_truth_to_world(std::vector<TruthObject>& objects, const Eigen::Isometry3f& input_to_world);

/// `scan.pcd` -> `scan.gt.json`: where a scan's ground truth goes.
std::filesystem::path ground_truth_path(const std::filesystem::path& cloud);

/// Scans a loaded scene and writes the cloud (format from its extension) and its ground truth;
/// both are encoded before either file is touched. Shared by `vpod scan` and `vpod synth`.
scanner::Scan write_scan(const scanner::LoadedScene& loaded, const std::filesystem::path& cloud_path);

}  // namespace vpod::cli
