// vpod scan SCENE.json --out scan.pcd [--sensor NAME|FILE] [--sensor-height H]: one synthetic
// sweep of a scene file, with the ground truth (sensor, objects, points per object) in
// scan.gt.json beside it.

#include "commands.hpp"
#include "detector_options.hpp"
#include "output_paths.hpp"
#include "sensor_options.hpp"

#include "vpod/io/atomic_file.hpp"
#include "vpod/io/cloud_io.hpp"
#include "vpod/scanner/scene.hpp"

#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace vpod::cli {
namespace {

struct ScanOptions {
    std::string scene;
    std::string out;
    SensorChoice sensor;
};

}  // namespace

std::filesystem::path ground_truth_path(const std::filesystem::path& cloud) {
    std::filesystem::path path = cloud;
    return path.replace_extension(".gt.json");
}

scanner::Scan write_scan(const scanner::LoadedScene& loaded, const std::filesystem::path& cloud_path) {
    const std::optional<CloudFormat> format = format_for_extension(cloud_path);
    if (!format) throw CLI::ValidationError("--out", cloud_path.string() + ": unknown cloud extension (.pcd, .ply, .xyz)");
    const scanner::Scan result = scanner::scan(scanner::ScanWorld(loaded.world, loaded.scene.floor), loaded.scene.sensor);
    const std::vector<scanner::ObjectVisibility> visibility =
        scanner::object_visibility(loaded.world, loaded.scene.floor, result, loaded.scene.sensor);
    // Both files are encoded before either is written, so an error leaves neither behind.
    const std::string truth = scanner::ground_truth_json(loaded, result, visibility)
                                  .dump(2, ' ', false, nlohmann::json::error_handler_t::replace) +
                              "\n";
    const std::string cloud = encode_cloud(result.cloud, *format);
    const std::filesystem::path truth_path = ground_truth_path(cloud_path);
    write_files_atomically(std::vector<FileContents>{{cloud_path, cloud}, {truth_path, truth}});
    return result;
}

void add_scan_command(CLI::App& app) {
    auto options = std::make_shared<ScanOptions>();
    CLI::App* command = app.add_subcommand("scan", "Scan a scene file with the synthetic sensor (PCD with a label field + .gt.json)");
    command->add_option("SCENE", options->scene, "Scene JSON (schema in the README)")->required();
    command->add_option("--out", options->out, "Cloud to write (.pcd, .ply, .xyz); the ground truth goes to <name>.gt.json")
        ->required();
    add_sensor_options(*command, options->sensor);
    threaded_callback(*command, [options] {
        check_output_paths({{"SCENE", options->scene}},
                           {{"--out", options->out}, {"ground truth", ground_truth_path(options->out)}});
        const scanner::LoadedScene loaded = scanner::load_scene(
            options->scene, [&](const scanner::SensorModel& scene) { return chosen_sensor(options->sensor, scene); });
        const scanner::Scan result = write_scan(loaded, options->out);
        std::cout << result.cloud.size() << " points from " << result.rays_cast << " rays; wrote " << options->out
                  << " and " << ground_truth_path(options->out).string() << "\n";
    });
}

}  // namespace vpod::cli
