// vpod segment IN --out-json clusters.json [--out-cloud labeled.pcd] [INPUT FRAME OPTIONS] [...]:
// the paper's clustering stage on a scan brought into the world frame (z up, floor at z = 0),
// with the prefilter's verdict on every cluster.

#include "commands.hpp"
#include "detector_options.hpp"
#include "input_options.hpp"
#include "option_checks.hpp"
#include "output_paths.hpp"

#include "vpod/engine/segmentation.hpp"
#include "vpod/io/atomic_file.hpp"
#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"

#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod::cli {
namespace {

struct SegmentOptions {
    std::string input;
    std::string out_json;
    std::string out_cloud;
    SegmentationConfig config;
    float leaf = 0.01f;
    std::uint32_t sor_k = 20;
    double sor_std = 2.0;
    InputOptions input_frame;
    ReadOptions read;
};

nlohmann::json vector_json(const Eigen::Vector3f& v) { return {v.x(), v.y(), v.z()}; }

/// Centroids and boxes are in the world frame (prepared.input_to_world of the input's frame less
/// `offset`, PointCloud::origin_offset).
nlohmann::json clusters_json(const SegmentedScan& scan, const PreparedScan& prepared, const Eigen::Vector3d& offset) {
    nlohmann::json clusters = nlohmann::json::array();
    for (std::size_t c = 0; c < scan.clusters.size(); ++c) {
        const SegmentedCluster& cluster = scan.clusters[c];
        clusters.push_back({{"id", c + 1},
                            {"point_count", cluster.indices.size()},
                            {"centroid", vector_json(cluster.centroid)},
                            {"bbox_min", vector_json(cluster.box.min())},
                            {"bbox_max", vector_json(cluster.box.max())},
                            {"prefilter", prefilter_reason(cluster.verdict)}});
    }
    return {{"clusters", clusters},
            {"far_points", scan.far_points},
            {"origin_offset", {offset.x(), offset.y(), offset.z()}},
            {"input", prepared_scan_json(prepared)}};
}

/// The segmented points with a label field: cluster id, 0 for points in no cluster, in the world
/// frame (the sensor's position there, and the offset a reader recentred the input by).
PointCloud labeled_cloud(const SegmentedScan& scan, const PointCloud& input, const PreparedScan& prepared) {
    PointCloud cloud = PointCloud::unorganized(scan.points.cols());
    cloud.points = scan.points;
    cloud.label.assign(cloud.size(), 0);
    for (std::size_t c = 0; c < scan.clusters.size(); ++c)
        for (std::uint32_t i : scan.clusters[c].indices) cloud.label[i] = static_cast<std::uint32_t>(c + 1);
    cloud.viewpoint.origin = prepared.sensor_pose.translation().cast<double>();
    cloud.origin_offset = input.origin_offset;
    return cloud;
}

void run_segment(SegmentOptions& options) {
    check_output_paths({{"IN", options.input}}, {{"--out-json", options.out_json}, {"--out-cloud", options.out_cloud}});
    SegmentationConfig& config = options.config;
    if (config.clustering.min_points > config.clustering.max_points)
        throw CLI::ValidationError("--min-points", "must not exceed --max-points (" +
                                                       std::to_string(config.clustering.max_points) + ")");
    const PointCloud scan = read_cloud(options.input, options.read);
    const PreparedScan prepared = prepare_input(options.input_frame, scan, viewpoint_pose(scan), options.input);
    config.voxel_grid = options.leaf > 0 ? std::optional(VoxelGridParams{options.leaf, 1}) : std::nullopt;
    config.statistical_outliers =
        options.sor_k > 0 ? std::optional(StatisticalOutlierParams{options.sor_k, options.sor_std}) : std::nullopt;
    SegmentedScan segmented;
    try {
        segmented = segment_scan(prepared.points, config);
    } catch (const std::invalid_argument& error) {
        throw CLI::ValidationError("segment", error.what());
    }
    // Both outputs are made before either is written, so a failure leaves both as they were.
    const std::string json = clusters_json(segmented, prepared, scan.origin_offset).dump(2) + "\n";
    std::vector<FileContents> outputs{{options.out_json, json}};
    std::string cloud;
    if (!options.out_cloud.empty()) {
        const std::optional<CloudFormat> format = format_for_extension(options.out_cloud);
        cloud = encode_cloud(labeled_cloud(segmented, scan, prepared), format.value_or(CloudFormat::PcdBinary));
        outputs.push_back({options.out_cloud, cloud});
    }
    for (const std::string& warning : floor_warnings(prepared)) std::cerr << "vpod: warning: " << warning << "\n";
    write_files_atomically(outputs);
    std::cout << prepared_scan_summary(prepared) << "\n";
    std::size_t kept = 0;
    for (const SegmentedCluster& cluster : segmented.clusters) kept += cluster.verdict == PrefilterVerdict::Kept;
    std::cout << segmented.clusters.size() << " clusters (" << kept << " kept by the prefilter) from "
              << segmented.points.cols() << " of " << scan.size() << " points";
    if (segmented.far_points > 0)
        std::cout << " (" << segmented.far_points << " dropped beyond " << kMaxCoordinate << " m)";
    std::cout << "; wrote " << options.out_json << "\n";
}

}  // namespace

void add_segment_command(CLI::App& app) {
    auto options = std::make_shared<SegmentOptions>();
    CLI::App* command = app.add_subcommand(
        "segment", "Segment a scan into clusters (outlier removal, voxel grid, ground removal, clustering, prefilter)");
    command->add_option("IN", options->input, "Scan (PCD, PLY or XYZ)")->required();
    command->add_option("--out-json", options->out_json, "Clusters as JSON")->required();
    command->add_option("--out-cloud", options->out_cloud, "Segmented points with a label field (cluster id, 0 = none)");
    command->add_option("--leaf", options->leaf, "Voxel grid leaf in metres (0: no downsampling)")
        ->capture_default_str()->check(CLI::NonNegativeNumber)->check(kFinite);
    command->add_option("--tolerance", options->config.clustering.tolerance, "Clustering distance in metres")
        ->capture_default_str()->check(CLI::PositiveNumber)->check(kFinite);
    command->add_option("--min-points", options->config.clustering.min_points, "Smallest cluster")
        ->capture_default_str()->check(whole_number<std::size_t>());
    command->add_option("--max-points", options->config.clustering.max_points, "Largest cluster")
        ->check(whole_number<std::size_t>());
    command->add_option("--ground-z", options->config.ground_z, "Points with z below this are removed as floor")
        ->capture_default_str()->check(kFinite);
    command->add_option("--sor-k", options->sor_k, "Statistical outlier removal neighbours (0: off)")
        ->capture_default_str()->check(whole_number<std::uint32_t>())->check(CLI::Range(0u, kMaxMeanK));
    command->add_option("--sor-std", options->sor_std, "Statistical outlier removal std multiplier")
        ->capture_default_str()->check(kFinite);
    add_input_options(*command, options->input_frame, true);
    // --max-points is the largest cluster here (vpod segment's first meaning of it).
    add_max_points_option(*command, options->read, "--max-input-points");
    threaded_callback(*command, [options] { run_segment(*options); });
}

}  // namespace vpod::cli
