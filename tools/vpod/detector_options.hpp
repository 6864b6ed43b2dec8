#pragma once
// The options every computing command shares: the detector's (one set for `vpod detect` and
// `vpod eval`, every threshold of every stage), the thread count, and the configuration as
// JSON with its fingerprint (what `vpod eval` records and checks on --resume and merge).

#include "vpod/engine/detector.hpp"
#include "vpod/engine/features.hpp"
#include "vpod/io/cloud_io.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace vpod::cli {

/// What the command line sets; detector_config() completes it from the database.
struct DetectorOptions {
    DetectorConfig config;
    bool one_way = false;
    float outlier_radius = 0.05f;         ///< the radius filter (segmentation.radius_outliers)
    std::uint32_t outlier_neighbours = 2;  ///< 0 turns it off
    bool no_merge_stacked = false;         ///< DetectorConfig::merge_stacked off
    std::uint32_t merge_top_k = MergeConfig{}.top_k;
    bool no_split = false;                 ///< DetectorConfig::split_unclassified off
    float split_tolerance = SplitConfig{}.tolerance;
    std::uint32_t split_top_k = SplitConfig{}.top_k;
    bool split_too_large = SplitConfig{}.too_large;
    bool no_join = false;                  ///< DetectorConfig::join_unclassified off
    float join_max_gap = JoinConfig{}.max_gap;
    std::uint32_t join_top_k = JoinConfig{}.top_k;
};

/// Adds the detector's options to `command` (grouped in its help), writing into `options`.
void add_detector_options(CLI::App& command, DetectorOptions& options);

/// The configuration for `database`: the options, with the segmentation downsampling on the
/// database's voxel grid. Throws CLI::ValidationError (exit status 1) for a bad combination.
DetectorConfig detector_config(const DetectorOptions& options, const ModelDatabase& database);

/// Every value of the configuration (threads aside: they do not change results).
nlohmann::json detector_config_json(const DetectorConfig& config);
nlohmann::json feature_recipe_json(const FeatureRecipe& recipe);

/// 16 hex digits identifying a detector configuration on a database (its content id from
/// load_database): results made with another fingerprint are not comparable.
std::string evaluation_fingerprint(const DetectorConfig& config, std::uint64_t database_id);

/// `--max-points N` (or `name`): the most points a cloud file may hold (ReadOptions), so that a
/// hostile or mistaken file is refused before it is allocated.
void add_max_points_option(CLI::App& command, ReadOptions& options, const std::string& name = "--max-points");

/// `--threads N` (0: all cores).
void add_threads_option(CLI::App& command, std::size_t& threads);

/// Runs `work` on `threads` oneTBB worker threads (0: all cores).
void run_with_threads(std::size_t threads, const std::function<void()>& work);

/// Adds `--threads N` to `command` and makes `work`, run on that many threads, its callback.
void threaded_callback(CLI::App& command, std::function<void()> work);

}  // namespace vpod::cli
