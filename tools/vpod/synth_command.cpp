// vpod synth office --count N --seed S --out DIR: random office scenes like the paper's test
// set, each as office_NN.json plus its scan (office_NN.pcd) and ground truth (office_NN.gt.json).

#include "commands.hpp"
#include "detector_options.hpp"
#include "option_checks.hpp"
#include "sensor_options.hpp"

#include "vpod/io/atomic_file.hpp"
#include "vpod/io/error.hpp"
#include "vpod/scanner/office.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>

namespace vpod::cli {
namespace {

struct SynthOptions {
    int count = 1;
    std::uint64_t seed = 1;
    std::string out;
    bool json_only = false;
    SensorChoice sensor;
};

std::string scene_name(int index) {
    char name[32];
    std::snprintf(name, sizeof name, "office_%02d", index + 1);
    return name;
}

void run_synth_office(const SynthOptions& options) {
    const std::filesystem::path dir = options.out;
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error) throw IoError(dir, "cannot create the folder: " + error.message());
    scanner::OfficeConfig config;
    config.sensor = chosen_sensor(options.sensor, config.sensor);
    for (int i = 0; i < options.count; ++i) {
        const std::uint64_t seed = scanner::office_scene_seed(options.seed, static_cast<std::uint64_t>(i));
        scanner::Scene scene = scanner::random_office(seed, config);
        scene.comment = "vpod synth office --seed " + std::to_string(options.seed) + ": scene " + std::to_string(i + 1) +
                        " (" + scene.comment + ")";
        const std::filesystem::path json = dir / (scene_name(i) + ".json");
        write_file_atomically(json, scanner::scene_to_json(scene).dump(2) + "\n");
        if (!options.json_only) {
            scanner::LoadedScene loaded{scene, scanner::build_world(scene, json)};
            write_scan(loaded, dir / (scene_name(i) + ".pcd"));
        }
        std::cout << "wrote " << json.string() << " (" << scene.objects.size() << " objects)\n";
    }
}

}  // namespace

void add_synth_command(CLI::App& app) {
    CLI::App* synth = app.add_subcommand("synth", "Generate synthetic scenes");
    synth->require_subcommand(1);
    auto options = std::make_shared<SynthOptions>();
    CLI::App* office = synth->add_subcommand(
        "office", "Random office scenes: walls with a door, chairs (some under or behind tables), tables, clutter");
    office->add_option("--count", options->count, "Number of scenes")->capture_default_str()
        ->check(whole_number<int>())->check(CLI::Range(1, 10000));
    office->add_option("--seed", options->seed, "Seed of the set; scene i uses a seed derived from it")
        ->capture_default_str()->check(whole_number<std::uint64_t>());
    office->add_option("--out", options->out, "Folder for office_NN.json, .pcd and .gt.json")->required();
    office->add_flag("--json-only", options->json_only, "Write the scene files only, no scans");
    add_sensor_options(*office, options->sensor);
    threaded_callback(*office, [options] { run_synth_office(*options); });
}

}  // namespace vpod::cli
