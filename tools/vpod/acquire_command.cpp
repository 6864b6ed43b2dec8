// vpod acquire: one object alone, scanned as the paper built its models (section V): 7
// distances x 16 rotations = 112 PCDs, floor removed, listed with their metadata in
// manifest.json. `vpod acquire --list` lists the builtin types.

#include "commands.hpp"
#include "detector_options.hpp"
#include "option_checks.hpp"
#include "sensor_options.hpp"

#include "vpod/io/atomic_file.hpp"
#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/json_text.hpp"
#include "vpod/scanner/acquire.hpp"

#include <charconv>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

namespace vpod::cli {
namespace {

struct AcquireOptions {
    bool list = false;
    std::string builtin, mesh, object, object_class, out, name, up, origin;
    std::vector<std::string> params;
    double scale = 0, height_m = 0;
    std::uint64_t seed = 1;
    SensorChoice sensor;
};

void print_list() {
    for (const scanner::BuiltinType& type : scanner::builtin_types()) {
        std::cout << type.name << " (" << scanner::class_name(type.object_class) << "): " << type.description << "\n";
        for (const scanner::ParamSpec& p : type.params)
            std::cout << "    " << p.name << " = " << p.default_value << "  [" << p.min << ", " << p.max << "]  "
                      << p.description << "\n";
    }
}

/// The object as a spec JSON (the keys of data/reference/*.json), from the flags or the file.
scanner::SceneObject object_from_options(const AcquireOptions& options, std::filesystem::path& file) {
    const int sources = !options.builtin.empty() + !options.mesh.empty() + !options.object.empty();
    if (sources != 1) throw CLI::ValidationError("acquire", "give exactly one of --builtin, --mesh, --object (or --list)");
    if (options.out.empty()) throw CLI::ValidationError("acquire", "--out is required");
    if (!options.object.empty()) {
        file = options.object;
        nlohmann::json spec = read_json_file<nlohmann::json>(file);
        if (!options.object_class.empty() && spec.is_object()) spec["class"] = options.object_class;
        return scanner::parse_object_spec(spec, file);
    }
    file = "command line";
    nlohmann::json spec;
    if (!options.builtin.empty()) {
        spec["builtin"] = options.builtin;
        for (const std::string& param : options.params) {
            const std::size_t equals = param.find('=');
            if (equals == std::string::npos) throw CLI::ValidationError("--param", "expected NAME=VALUE, got " + param);
            const std::string text = param.substr(equals + 1);
            double value = 0;
            const auto [stop, error] = std::from_chars(text.data(), text.data() + text.size(), value);
            if (error != std::errc() || stop != text.data() + text.size() || !std::isfinite(value))
                throw CLI::ValidationError("--param", "not a finite number: " + param);
            spec["params"][param.substr(0, equals)] = value;
        }
    } else {
        if (options.object_class.empty()) throw CLI::ValidationError("--class", "is required with --mesh");
        spec["mesh"] = options.mesh;
        if (!options.up.empty()) spec["up"] = options.up;
        if (!options.origin.empty()) spec["origin"] = options.origin;
        if (options.scale != 0) spec["scale"] = options.scale;
        if (options.height_m != 0) spec["height_m"] = options.height_m;
    }
    if (!options.object_class.empty()) spec["class"] = options.object_class;
    return scanner::parse_object_spec(spec, file);
}

std::string default_name(const AcquireOptions& options) {
    if (!options.name.empty()) return options.name;
    if (!options.builtin.empty()) return options.builtin;
    return std::filesystem::path(options.mesh.empty() ? options.object : options.mesh).stem().string();
}

std::string view_file(const std::string& name, const scanner::AcquiredView& view) {
    return scanner::view_name(name, view) + ".pcd";
}

void run_acquire(const AcquireOptions& options) {
    if (options.list) {
        print_list();
        return;
    }
    std::filesystem::path file;
    const scanner::SceneObject object = object_from_options(options, file);
    const TriangleMesh mesh = scanner::object_mesh(object, file, "");
    scanner::AcquireConfig config;
    config.sensor = chosen_acquisition_sensor(options.sensor, options.seed);
    const std::vector<scanner::AcquiredView> views = scanner::acquire(mesh, config);

    const std::string name = default_name(options);
    nlohmann::json scans = nlohmann::json::array();
    std::vector<std::string> encoded;
    for (const scanner::AcquiredView& view : views) {
        scans.push_back({{"file", view_file(name, view)},
                         {"class", scanner::class_name(object.object_class)},
                         {"object", name},
                         {"distance_m", view.distance_m},
                         {"rotation_deg", view.rotation_deg},
                         {"elevation_deg", view.elevation_deg},
                         {"pitch_deg", view.pitch_deg},
                         {"points", view.cloud.size()}});
        encoded.push_back(encode_cloud(view.cloud, CloudFormat::PcdCompressed));
    }
    const nlohmann::json manifest = {{"object", name},
                                     {"class", scanner::class_name(object.object_class)},
                                     {"source", scanner::object_spec_json(object)},
                                     {"sensor", scanner::sensor_to_json(config.sensor)},
                                     {"profile", chosen_profile(options.sensor)},
                                     {"frame", "world: z up, floor z = 0, sensor at sensor.position facing +x "
                                               "(a camera pitched by each scan's pitch_deg); "
                                               "object at distance_m along the heading, rotation 0 = its front faces the sensor"},
                                     {"scans", scans}};
    const std::filesystem::path dir = options.out;
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error) throw IoError(dir, "cannot create the folder: " + error.message());
    for (std::size_t i = 0; i < views.size(); ++i) write_file_atomically(dir / scans[i]["file"].get<std::string>(), encoded[i]);
    write_file_atomically(dir / "manifest.json",
                          manifest.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    std::cout << "wrote " << views.size() << " scans of " << name << " and manifest.json to " << dir.string() << "\n";
}

}  // namespace

void add_acquire_command(CLI::App& app) {
    auto options = std::make_shared<AcquireOptions>();
    CLI::App* command = app.add_subcommand(
        "acquire", "Scan one object alone at the paper's 7 distances x 16 rotations (112 PCDs + manifest.json)");
    command->add_flag("--list", options->list, "List the builtin types with their class and parameters");
    command->add_option("--builtin", options->builtin, "Builtin type (see --list)");
    command->add_option("--param", options->params, "Builtin parameter NAME=VALUE (repeatable)");
    command->add_option("--mesh", options->mesh, "OBJ or PLY mesh file");
    command->add_option("--up", options->up, "Mesh axis that points up: x, y, z, -x, -y, -z (default z)");
    command->add_option("--scale", options->scale, "Mesh unit factor (0.01 for centimetres)")
        ->check(CLI::PositiveNumber)->check(kFinite);
    command->add_option("--height-m", options->height_m, "Scale the mesh to this height in metres")
        ->check(CLI::PositiveNumber)->check(kFinite);
    command->add_option("--origin", options->origin, "Mesh origin: base_center (default), centroid, keep");
    command->add_option("--object", options->object, "Object spec JSON, e.g. data/reference/chair.json");
    command->add_option("--class", options->object_class, "chair, table or other (default: the builtin's or the spec's)");
    command->add_option("--name", options->name, "Name in the file names (default: type, mesh or spec file stem)");
    command->add_option("--seed", options->seed, "Scanner seed")->capture_default_str()->check(whole_number<std::uint64_t>());
    command->add_option("--out", options->out, "Output folder");
    add_sensor_options(*command, options->sensor);
    threaded_callback(*command, [options] { run_acquire(*options); });
}

}  // namespace vpod::cli
