#include "detector_options.hpp"
#include "option_checks.hpp"

#include "vpod/engine/database_file.hpp"

#include <tbb/task_arena.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace vpod::cli {
namespace {

using nlohmann::json;

json optional_grid_json(const std::optional<VoxelGridParams>& grid) {
    if (!grid) return nullptr;
    return {{"leaf_m", grid->leaf_size}, {"min_points_per_voxel", grid->min_points_per_voxel}};
}

}  // namespace

void add_detector_options(CLI::App& command, DetectorOptions& options) {
    DetectorConfig& c = options.config;
    const auto number = [&](const char* name, auto& value, const char* help, const char* group) {
        return command.add_option(name, value, help)->capture_default_str()->group(group);
    };
    const char* segment = "Detector: segmentation";
    number("--ground-z", c.segmentation.ground_z, "Points below this z are floor (world frame, floor at z = 0)", segment)
        ->check(kFinite);
    number("--cluster-tolerance", c.segmentation.clustering.tolerance, "Largest gap inside a cluster (m)", segment)
        ->check(kFinite & CLI::PositiveNumber);
    number("--min-cluster-points", c.segmentation.clustering.min_points, "Smallest cluster kept", segment)
        ->check(whole_number<std::size_t>())->check(CLI::Range(std::size_t{1}, std::size_t{1} << 32));
    command.add_option("--max-cluster-points", c.segmentation.clustering.max_points, "Largest cluster kept (default: any)")
        ->group(segment)
        ->check(whole_number<std::size_t>() & CLI::PositiveNumber);
    number("--outlier-radius", options.outlier_radius, "Stray filter: neighbours counted within this radius (m)", segment)
        ->check(kFinite & CLI::PositiveNumber);
    number("--outlier-neighbours", options.outlier_neighbours,
           "Stray filter: a point needs this many others within the radius (0: no filter)", segment)
        ->check(whole_number<std::uint32_t>())->check(CLI::Range(0, 1000));
    number("--prefilter-min-extent", c.segmentation.prefilter.min_extent,
           "Clusters whose largest side is smaller are dropped (m)", segment)
        ->check(kFinite & CLI::NonNegativeNumber);
    number("--prefilter-max-extent", c.segmentation.prefilter.max_extent,
           "Clusters with a side larger than this are dropped (m)", segment)
        ->check(kFinite & CLI::PositiveNumber);
    number("--prefilter-max-bottom", c.segmentation.prefilter.max_bottom_above_floor,
           "Clusters starting higher above the floor are dropped (m)", segment)
        ->check(kFinite & CLI::NonNegativeNumber);
    command
        .add_flag("--no-merge-stacked", options.no_merge_stacked,
                  "Do not verify clusters one above the other (a table's top and foot) as one object")
        ->group(segment);
    number("--merge-top-k", options.merge_top_k, "Candidates a pair of stacked clusters is verified with", segment)
        ->check(whole_number<std::uint32_t>())
        ->check(CLI::Range(1u, 4096u))
        ->excludes("--no-merge-stacked");
    command
        .add_flag("--no-split", options.no_split,
                  "Do not cut clusters left without a class at a tighter tolerance to verify their pieces")
        ->group(segment);
    number("--split-tolerance", options.split_tolerance,
           "Largest gap inside a piece of a cluster left without a class (m; below --cluster-tolerance)", segment)
        ->check(kFinite & CLI::PositiveNumber)
        ->excludes("--no-split");
    number("--split-top-k", options.split_top_k, "Candidates a piece of a cluster left without a class is verified with",
           segment)
        ->check(whole_number<std::uint32_t>())
        ->check(CLI::Range(1u, 4096u))
        ->excludes("--no-split");
    command
        .add_flag("--split-too-large", options.split_too_large,
                  "Also cut the clusters too large for the prefilter (walls with furniture against them)")
        ->group(segment)
        ->excludes("--no-split");
    command
        .add_flag("--no-join", options.no_join,
                  "Do not verify clusters left without a class side by side as one object")
        ->group(segment);
    number("--join-max-gap", options.join_max_gap, "Largest gap between the boxes of two clusters joined (m)", segment)
        ->check(kFinite & CLI::NonNegativeNumber)
        ->excludes("--no-join");
    number("--join-top-k", options.join_top_k, "Candidates a pair of clusters side by side is verified with", segment)
        ->check(whole_number<std::uint32_t>())
        ->check(CLI::Range(1u, 4096u))
        ->excludes("--no-join");

    const char* retrieve = "Detector: retrieval";
    number("--top-k", c.retrieval.top_k, "Candidates per cluster: the nearest entries", retrieve)
        ->check(whole_number<std::size_t>())->check(CLI::Range(std::size_t{1}, kMaxTopK));
    command.add_option("--ranking", c.retrieval.ranking,
                       "What ranks the entries: fused (ESF + weighted VFH distance), vfh (the paper's) or esf")
        ->transform(choices({Ranking::fused, Ranking::vfh, Ranking::esf}, ranking_name))
        ->default_str(ranking_name(c.retrieval.ranking))
        ->group(retrieve);
    number("--vfh-weight", c.retrieval.vfh_weight, "The VFH distance's weight in the fused ranking", retrieve)
        ->check(kFinite & CLI::PositiveNumber);
    number("--max-distance", c.retrieval.max_distance,
           "Candidates farther (the ranking's chi-squared) are dropped (inf: none)", retrieve)
        ->check(kLimit);
    command.add_flag("!--repeat-models", c.retrieval.one_per_model,
                     "Several entries of one full model (a view and its cuts) may be candidates; without it, the "
                     "nearest of each")
        ->group(retrieve);

    const char* align = "Detector: alignment";
    IcpParams& icp = c.verification.alignment.icp;
    number("--icp-max-distance", icp.max_correspondence_distance, "ICP correspondence distance (m)", align)
        ->check(kFinite & CLI::PositiveNumber);
    number("--icp-iterations", icp.max_iterations, "ICP iterations at most", align)
        ->check(whole_number<std::uint32_t>())
        ->check(CLI::Range(0, 10000));
    number("--icp-points", icp.max_source_points, "Model points ICP aligns", align)
        ->check(whole_number<std::uint32_t>())
        ->check(CLI::Range(3, 1000000));
    number("--icp-coarse-points", icp.coarse_source_points, "Of those, the points of ICP's coarse phase", align)
        ->check(whole_number<std::uint32_t>())->check(CLI::Range(3, 1000000));
    command.add_option("--icp-motion", icp.motion,
                       "What an ICP update may move: planar (a turn about z, a horizontal shift), upright (and a "
                       "vertical shift) or rigid")
        ->transform(choices({IcpMotion::planar, IcpMotion::upright, IcpMotion::rigid}, icp_motion_name))
        ->default_str(icp_motion_name(icp.motion))
        ->group(align);
    command.add_option("--icp-metric", icp.metric,
                       "What an ICP update minimises: point_to_plane (distances along the cluster's normals) or "
                       "point_to_point")
        ->transform(choices({IcpMetric::point_to_plane, IcpMetric::point_to_point}, icp_metric_name))
        ->default_str(icp_metric_name(icp.metric))
        ->group(align);
    number("--icp-point-weight", icp.point_to_point_weight,
           "point_to_plane ICP: the weight of each pair's point-to-point distance beside its distance along the normal",
           align)
        ->check(kFinite & CLI::NonNegativeNumber);
    number("--icp-normal-radius", c.verification.alignment.target_normal_radius,
           "The cluster's normals for point_to_plane ICP from its points within this radius (m)", align)
        ->check(kFinite & CLI::PositiveNumber);
    number("--turn-starts", c.verification.alignment.turn_starts,
           "ICP starts: the bearing-matched turn and this many - 1 more about the vertical, evenly spaced", align)
        ->check(whole_number<std::uint32_t>())
        ->check(CLI::Range(1u, kMaxTurnStarts));
    command.add_flag("!--no-floor-starts", c.verification.alignment.floor_starts,
                     "No ICP start from the model's own height where the centroids' heights differ by more than "
                     "--max-floor-offset")
        ->group(align);
    number("--max-tilt-deg", c.verification.alignment.max_tilt_deg, "Candidates tilted further from upright are rejected",
           align)
        ->check(kFinite & CLI::Range(0.0, 180.0));
    number("--max-floor-offset", c.verification.alignment.max_floor_offset,
           "Candidates moved further up or down are rejected (m)", align)
        ->check(kFinite & CLI::NonNegativeNumber);
    number("--max-top-difference", c.verification.alignment.max_top_difference,
           "Candidates whose top and the cluster's differ by more are rejected before ICP (m; inf: none)", align)
        ->check(kLimit);

    const char* verify = "Detector: occlusion and scoring";
    number("--occlusion-cone-deg", c.verification.occlusion.cone_half_angle_deg, "Line-of-sight cone half-angle", verify)
        ->check(kFinite & CLI::Range(1e-3, 10.0));
    number("--occlusion-gap", c.verification.occlusion.min_gap, "An occluder must be this much nearer (m)", verify)
        ->check(kFinite & CLI::NonNegativeNumber);
    number("--score-radius", c.verification.score_radius, "A model point matches a scan point this near (m)", verify)
        ->check(kFinite & CLI::PositiveNumber);
    number("--score-radius-spacing", c.verification.score_radius_per_spacing,
           "A cluster's score radius grows to this many times its points' median spacing (at most 3 x --score-radius; "
           "0: --score-radius for all)",
           verify)
        ->check(kFinite & CLI::NonNegativeNumber);
    number("--model-leaf", c.verification.model_leaf,
           "Occlusion and scoring see each full model on a voxel grid of this edge (m; 0: as stored)", verify)
        ->check(kFinite & CLI::NonNegativeNumber);

    const char* decide = "Detector: decision";
    number("--min-score", c.decision.min_score, "One-way score to verify", decide)->check(kFinite & CLI::Range(0.0, 1.0));
    number("--min-two-way-score", c.decision.min_two_way_score, "Two-way score to verify", decide)
        ->check(kFinite & CLI::Range(0.0, 1.0));
    command.add_flag("--one-way", options.one_way, "Verify on the one-way score alone (the paper's)")->group(decide);
    number("--min-evidence", c.decision.min_evidence, "Unoccluded model points needed to verify", decide)
        ->check(whole_number<std::uint32_t>())->check(CLI::Range(0u, 1u << 30));
    add_threads_option(command, c.threads);
}

DetectorConfig detector_config(const DetectorOptions& options, const ModelDatabase& database) {
    DetectorConfig config = options.config;
    config.segmentation.voxel_grid = database.config.features.voxel_grid;
    config.segmentation.radius_outliers =
        options.outlier_neighbours == 0 ? std::nullopt
                                        : std::optional<RadiusOutlierParams>({options.outlier_radius, options.outlier_neighbours});
    config.decision.use_two_way_score = !options.one_way;
    if (options.no_merge_stacked) config.merge_stacked.reset();
    else if (config.merge_stacked) config.merge_stacked->top_k = options.merge_top_k;
    if (options.no_split) config.split_unclassified.reset();
    else if (config.split_unclassified) {
        if (!(options.split_tolerance < config.segmentation.clustering.tolerance))
            throw CLI::ValidationError("--split-tolerance", "must be below --cluster-tolerance");
        config.split_unclassified = SplitConfig{options.split_tolerance, options.split_top_k, options.split_too_large};
    }
    if (options.no_join) config.join_unclassified.reset();
    else if (config.join_unclassified) config.join_unclassified = JoinConfig{options.join_max_gap, options.join_top_k};
    try {
        validate_detector_config(config);
    } catch (const std::invalid_argument& error) {
        throw CLI::ValidationError("detector options", error.what());
    }
    return config;
}

json feature_recipe_json(const FeatureRecipe& recipe) {
    return {{"voxel_grid", optional_grid_json(recipe.voxel_grid)},
            {"normal_radius_m", recipe.normal_radius_m},
            {"normal_k", recipe.normal_k},
            {"vfh",
             {{"normalize_bins", recipe.vfh.normalize_bins},
              {"normalize_distances", recipe.vfh.normalize_distances},
              {"fill_size_component", recipe.vfh.fill_size_component}}},
            {"esf", {{"samples", recipe.esf.samples}, {"seed", recipe.esf.seed}}},
            {"min_points", recipe.min_points}};
}

json detector_config_json(const DetectorConfig& c) {
    const SegmentationConfig& s = c.segmentation;
    const auto statistical = s.statistical_outliers
                                 ? json{{"mean_k", s.statistical_outliers->mean_k},
                                        {"std_multiplier", s.statistical_outliers->std_multiplier}}
                                 : json(nullptr);
    const auto radius = s.radius_outliers
                            ? json{{"radius_m", s.radius_outliers->radius}, {"min_neighbours", s.radius_outliers->min_neighbors}}
                            : json(nullptr);
    const IcpParams& icp = c.verification.alignment.icp;
    return {{"segmentation",
             {{"statistical_outliers", statistical},
              {"radius_outliers", radius},
              {"voxel_grid", optional_grid_json(s.voxel_grid)},
              {"ground_z", s.ground_z},
              {"ground_plane", s.ground_plane.has_value()},
              {"cluster_tolerance_m", s.clustering.tolerance},
              {"min_cluster_points", s.clustering.min_points},
              {"max_cluster_points", s.clustering.max_points},
              {"prefilter",
               {{"min_extent_m", s.prefilter.min_extent},
                {"max_extent_m", s.prefilter.max_extent},
                {"floor_z", s.prefilter.floor_z},
                {"max_bottom_above_floor_m", s.prefilter.max_bottom_above_floor}}}}},
            {"merge_stacked", c.merge_stacked ? json{{"max_height_overlap_m", c.merge_stacked->stacking.max_height_overlap},
                                                     {"min_share_within", c.merge_stacked->stacking.min_share_within},
                                                     {"footprint_margin_m", c.merge_stacked->stacking.footprint_margin},
                                                     {"top_k", c.merge_stacked->top_k}}
                                              : json(nullptr)},
            {"split_unclassified",
             c.split_unclassified ? json{{"tolerance_m", c.split_unclassified->tolerance},
                                        {"top_k", c.split_unclassified->top_k},
                                        {"too_large", c.split_unclassified->too_large}}
                                  : json(nullptr)},
            {"join_unclassified",
             c.join_unclassified
                 ? json{{"max_gap_m", c.join_unclassified->max_gap}, {"top_k", c.join_unclassified->top_k}}
                 : json(nullptr)},
            {"retrieval",
             {{"top_k", c.retrieval.top_k},
              {"ranking", ranking_name(c.retrieval.ranking)},
              {"vfh_weight", c.retrieval.vfh_weight},
              {"max_distance", std::isfinite(c.retrieval.max_distance) ? json(c.retrieval.max_distance) : json(nullptr)},
              {"pool", c.retrieval.pool == CandidatePool::all_entries ? "all_entries" : "full_models"},
              {"one_per_model", c.retrieval.one_per_model}}},
            {"alignment",
             {{"icp_max_distance_m", icp.max_correspondence_distance},
              {"icp_iterations", icp.max_iterations},
              {"icp_translation_epsilon_m", icp.translation_epsilon},
              {"icp_rotation_epsilon_deg", icp.rotation_epsilon_deg},
              {"icp_points", icp.max_source_points},
              {"icp_coarse_points", icp.coarse_source_points},
              {"icp_motion", icp_motion_name(icp.motion)},
              {"icp_metric", icp_metric_name(icp.metric)},
              {"icp_normal_radius_m", c.verification.alignment.target_normal_radius},
              {"icp_point_to_point_weight", icp.point_to_point_weight},
              {"turn_starts", c.verification.alignment.turn_starts},
              {"floor_starts", c.verification.alignment.floor_starts},
              {"max_tilt_deg", c.verification.alignment.max_tilt_deg},
              {"max_floor_offset_m", c.verification.alignment.max_floor_offset},
              {"max_top_difference_m", c.verification.alignment.max_top_difference}}},
            {"occlusion",
             {{"cone_half_angle_deg", c.verification.occlusion.cone_half_angle_deg},
              {"min_gap_m", c.verification.occlusion.min_gap}}},
            {"score_radius_m", c.verification.score_radius},
            {"score_radius_per_spacing", c.verification.score_radius_per_spacing},
            {"model_leaf_m", c.verification.model_leaf},
            {"decision",
             {{"min_evidence", c.decision.min_evidence},
              {"min_score", c.decision.min_score},
              {"use_two_way_score", c.decision.use_two_way_score},
              {"min_two_way_score", c.decision.min_two_way_score}}},
            {"report_prefiltered", c.report_prefiltered}};
}

std::string evaluation_fingerprint(const DetectorConfig& config, std::uint64_t database_id) {
    const std::string text = detector_config_json(config).dump() + "/" + std::to_string(database_id);
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016" PRIx64, fnv1a_64(std::as_bytes(std::span(text.data(), text.size()))));
    return hex;
}

void add_max_points_option(CLI::App& command, ReadOptions& options, const std::string& name) {
    command.add_option(name, options.max_points, "Refuse clouds of more points than this")
        ->capture_default_str()
        ->check(whole_number<std::size_t>() & CLI::PositiveNumber);
}

void add_threads_option(CLI::App& command, std::size_t& threads) {
    command.add_option("--threads", threads, "Worker threads (0: all cores)")
        ->capture_default_str()
        ->check(whole_number<std::size_t>())
        ->check(CLI::Range(std::size_t{0}, kMaxDetectorThreads));
}

void run_with_threads(std::size_t threads, const std::function<void()>& work) {
    if (threads == 0) return work();
    tbb::task_arena(static_cast<int>(threads)).execute(work);
}

void threaded_callback(CLI::App& command, std::function<void()> work) {
    auto threads = std::make_shared<std::size_t>(0);
    add_threads_option(command, *threads);
    command.callback([threads, work = std::move(work)] { run_with_threads(*threads, work); });
}

}  // namespace vpod::cli
