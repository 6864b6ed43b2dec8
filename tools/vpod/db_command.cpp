// vpod db build / vpod db info: the model database of full and partial models (paper IV-A).
// `build --models DIR` reads what `vpod acquire` writes (PCDs listed in manifest.json, in DIR
// or in each of its subfolders); `build --default` acquires the furniture library (one object
// spec per chair or table type, data/library/*.json, and a smaller and a larger instance of each
// type, data/library-variants/*.json; with --reference the paper's chair and table,
// data/reference/*.json) at the paper's 7 distances x 16 rotations and builds in one step.

#include "commands.hpp"
#include "detector_options.hpp"
#include "option_checks.hpp"
#include "output_paths.hpp"
#include "sensor_options.hpp"

#include "vpod/engine/database_file.hpp"
#include "vpod/engine/model_database.hpp"
#include "vpod/kernels/normals.hpp"
#include "vpod/io/atomic_file.hpp"
#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/json_text.hpp"
#include "vpod/scanner/acquire.hpp"
#include "vpod/scanner/furniture.hpp"
#include "vpod/scanner/scanner.hpp"
#include "vpod/scanner/scene.hpp"

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vpod::cli {
namespace {

struct DbBuildOptions {
    std::string models, out;
    bool use_default = false;
    bool reference = false;         ///< the paper's two objects instead of the library
    std::vector<std::string> objects;  ///< other folders of object specs, all of them; none: the shipped one
    std::vector<std::string> types;  ///< spec names to keep; empty keeps all
    SensorChoice sensor;            ///< --default's acquisition sensor; none: ptu-hokuyo
    std::uint64_t seed = 1;
    DatabaseConfig config;
    bool normal_radius_given = false;  ///< --normal-radius on the command line
    float leaf_m = 0.01f;
};

struct DbInfoOptions {
    std::string file;
    bool json = false;
};

/// Where `vpod acquire` put the object of one view: from the manifest's sensor position and
/// heading and the scan's distance_m and rotation_deg; nullopt when any is missing (a manifest
/// written by hand), which only costs the evaluation its object-level figures.
std::optional<Eigen::Isometry3f> manifest_object_pose(const nlohmann::json& manifest, const nlohmann::json& scan) {
    const nlohmann::json sensor = manifest.value("sensor", nlohmann::json::object());
    const nlohmann::json position = sensor.is_object() ? sensor.value("position", nlohmann::json()) : nlohmann::json();
    if (!position.is_array() || position.size() != 3 || !scan.value("distance_m", nlohmann::json()).is_number() ||
        !scan.value("rotation_deg", nlohmann::json()).is_number())
        return std::nullopt;
    scanner::SensorModel model;
    for (int i = 0; i < 3; ++i) {
        if (!position[static_cast<std::size_t>(i)].is_number()) return std::nullopt;
        model.position[i] = position[static_cast<std::size_t>(i)].get<float>();
    }
    const nlohmann::json yaw = sensor.value("yaw_deg", nlohmann::json(0.0));
    if (!yaw.is_number()) return std::nullopt;
    model.yaw_deg = yaw.get<float>();
    return scanner::acquisition_pose(model, scan["distance_m"].get<double>(), scan["rotation_deg"].get<double>());
}

const nlohmann::json kUnknownSensor = "unknown";

/// The skipped views, as a line a reader can take in: `vpod acquire`'s views (OBJECT_dCCC_rDDDD)
/// counted per object with their distance range ("stool: 16 views at 2.59-3.37 m"), any other
/// names listed, the first 10 of them.
std::string skipped_summary(const std::vector<std::string>& views) {
    struct Object {
        std::size_t views = 0;
        int nearest_cm = 0, farthest_cm = 0;
    };
    std::vector<std::pair<std::string, Object>> objects;  // in first-skipped order
    std::vector<std::string> others;
    for (const std::string& name : views) {
        const std::optional<scanner::ViewName> view = scanner::parse_view_name(name);
        if (!view) {
            others.push_back(name);
            continue;
        }
        const int cm = view->distance_cm;
        auto it = std::find_if(objects.begin(), objects.end(), [&](const auto& o) { return o.first == view->object; });
        if (it == objects.end()) it = objects.insert(objects.end(), {view->object, Object{0, cm, cm}});
        ++it->second.views;
        it->second.nearest_cm = std::min(it->second.nearest_cm, cm);
        it->second.farthest_cm = std::max(it->second.farthest_cm, cm);
    }
    std::string text;
    const auto add = [&](const std::string& part) { text += (text.empty() ? "" : ", ") + part; };
    for (const auto& [object, o] : objects) {
        char range[64];
        if (o.nearest_cm == o.farthest_cm) std::snprintf(range, sizeof range, " at %.2f m", o.nearest_cm / 100.0);
        else std::snprintf(range, sizeof range, " at %.2f-%.2f m", o.nearest_cm / 100.0, o.farthest_cm / 100.0);
        add(object + ": " + std::to_string(o.views) + (o.views == 1 ? " view" : " views") + range);
    }
    constexpr std::size_t kListed = 10;
    for (std::size_t i = 0; i < std::min(others.size(), kListed); ++i) add(others[i]);
    if (others.size() > kListed) add("and " + std::to_string(others.size() - kListed) + " more");
    return text;
}

/// A manifest's sensor record, "unknown" when it holds no sensor (written by hand).
nlohmann::json manifest_sensor(const nlohmann::json& manifest) {
    const nlohmann::json sensor = manifest.value("sensor", nlohmann::json());
    if (!sensor.is_object()) return kUnknownSensor;
    const nlohmann::json profile = manifest.value("profile", nlohmann::json());
    return sensor_record(sensor, profile.is_string() ? profile.get<std::string>() : "");
}

/// Acquired views with the sensor they were acquired with.
struct AcquiredViews {
    std::vector<ModelView> views;
    nlohmann::json sensor = kUnknownSensor;
    /// The sensors as models, one per manifest that records one (none for a manifest written by
    /// hand without a sensor): what sets the normal radius.
    std::vector<scanner::SensorModel> sensor_models;
    /// Why a manifest's sensor record could not be read back, when one could not: the normal
    /// radius then has to be given.
    std::string unreadable_sensor;
};

/// The sensor a manifest records, read back; nullopt when it records none. Throws
/// std::invalid_argument, naming the file, for a record that is not a sensor.
std::optional<scanner::SensorModel> manifest_sensor_model(const nlohmann::json& manifest, const std::filesystem::path& file) {
    const nlohmann::json sensor = manifest.value("sensor", nlohmann::json());
    if (!sensor.is_object()) return std::nullopt;
    return scanner::parse_scene_sensor(sensor, file, "/sensor");
}

/// The views of one `vpod acquire` folder, in manifest order, added to `out` with its sensor;
/// returns its sensor record.
nlohmann::json read_manifest(const std::filesystem::path& folder, AcquiredViews& out) {
    const std::filesystem::path manifest = folder / "manifest.json";
    const nlohmann::json json = read_json_file<nlohmann::json>(manifest);
    if (!json.is_object() || !json.contains("scans") || !json["scans"].is_array())
        throw IoError(manifest, "expected an object with a \"scans\" array (as vpod acquire writes)");
    try {
        if (std::optional<scanner::SensorModel> sensor = manifest_sensor_model(json, manifest))
            out.sensor_models.push_back(*sensor);
    } catch (const std::invalid_argument& error) {
        if (out.unreadable_sensor.empty()) out.unreadable_sensor = error.what();
    }
    const std::string object_class = json.value("class", std::string());
    for (const nlohmann::json& scan : json["scans"]) {
        if (!scan.is_object() || !scan.contains("file") || !scan["file"].is_string())
            throw IoError(manifest, "a scan without a \"file\" name");
        const std::string file = scan["file"].get<std::string>();
        const std::string view_class =
            scan.contains("class") && scan["class"].is_string() ? scan["class"].get<std::string>() : object_class;
        if (view_class.empty()) throw IoError(manifest, file + ": no class");
        const PointCloud cloud = read_cloud(folder / file);
        out.views.push_back({view_class, std::filesystem::path(file).stem().string(), cloud.points,
                         cloud.viewpoint.origin.cast<float>(), manifest_object_pose(json, scan)});
    }
    return manifest_sensor(json);
}

/// The sensor of views from several folders: theirs when they agree, "unknown" when one does
/// not say, else the distinct records in folder order.
nlohmann::json common_sensor(const std::vector<nlohmann::json>& sensors) {
    nlohmann::json distinct = nlohmann::json::array();
    for (const nlohmann::json& sensor : sensors) {
        if (sensor == kUnknownSensor) return kUnknownSensor;
        if (std::find(distinct.begin(), distinct.end(), sensor) == distinct.end()) distinct.push_back(sensor);
    }
    return distinct.size() == 1 ? distinct[0] : distinct;
}

AcquiredViews views_from_folder(const std::filesystem::path& dir) {
    AcquiredViews out;
    if (std::filesystem::exists(dir / "manifest.json")) {
        out.sensor = read_manifest(dir, out);
        return out;
    }
    std::error_code error;
    std::vector<std::filesystem::path> folders;
    for (const auto& item : std::filesystem::directory_iterator(dir, error))
        if (item.is_directory() && std::filesystem::exists(item.path() / "manifest.json")) folders.push_back(item.path());
    if (error) throw IoError(dir, "cannot list the folder: " + error.message());
    std::sort(folders.begin(), folders.end());
    if (folders.empty()) throw IoError(dir, "no manifest.json here or in its subfolders (vpod acquire writes one)");
    std::vector<nlohmann::json> sensors;
    for (const std::filesystem::path& folder : folders) sensors.push_back(read_manifest(folder, out));
    out.sensor = common_sensor(sensors);
    return out;
}

/// One object spec of a --default build: its name (the file's stem) and file.
struct ObjectSpec {
    std::string name;
    std::filesystem::path file;
};

/// The object specs (*.json) of `folders` by name, folder after folder, or of them those named in
/// `types`. Throws CLI::ValidationError for a name not there, listing those that are, and for a
/// name in two folders (its views would be named alike).
std::vector<ObjectSpec> object_specs(const std::vector<std::filesystem::path>& folders, const std::vector<std::string>& types) {
    std::vector<ObjectSpec> specs;
    for (const std::filesystem::path& folder : folders) {
        std::vector<ObjectSpec> here;
        std::error_code error;
        for (const auto& item : std::filesystem::directory_iterator(folder, error))
            if (item.path().extension() == ".json" && item.is_regular_file())
                here.push_back({item.path().stem().string(), item.path()});
        if (error) throw IoError(folder, "cannot list the folder: " + error.message());
        if (here.empty()) throw IoError(folder, "no object spec (*.json) here");
        std::sort(here.begin(), here.end(), [](const ObjectSpec& a, const ObjectSpec& b) { return a.name < b.name; });
        for (const ObjectSpec& spec : here) {
            const auto twin = std::find_if(specs.begin(), specs.end(), [&](const ObjectSpec& s) { return s.name == spec.name; });
            if (twin != specs.end())
                throw CLI::ValidationError("--objects", "object '" + spec.name + "' is in both " + twin->file.parent_path().string() +
                                                            " and " + folder.string());
            specs.push_back(spec);
        }
    }
    if (types.empty()) return specs;
    std::string known;
    for (const ObjectSpec& spec : specs) known += (known.empty() ? "" : ", ") + spec.name;
    std::vector<ObjectSpec> chosen;
    for (const ObjectSpec& spec : specs)
        if (std::find(types.begin(), types.end(), spec.name) != types.end()) chosen.push_back(spec);
    for (const std::string& type : types)
        if (std::none_of(specs.begin(), specs.end(), [&](const ObjectSpec& spec) { return spec.name == type; }))
            throw CLI::ValidationError("--types", "no object '" + type + "' (known: " + known + ")");
    return chosen;
}

/// The objects acquired as `vpod acquire --object` does with `sensor` (its seed included),
/// named as its files are and prefixed by the spec's name: "office_chair_d086_r0225". Objects
/// are acquired in parallel (each scan runs in parallel too), joined in spec order: the views
/// are the same for any thread count.
std::vector<ModelView> default_views(const std::vector<ObjectSpec>& specs, const scanner::SensorModel& sensor) {
    std::vector<scanner::SceneObject> objects;
    std::vector<TriangleMesh> meshes;
    for (const ObjectSpec& spec : specs) {
        objects.push_back(scanner::parse_object_spec(read_json_file<nlohmann::json>(spec.file), spec.file));
        meshes.push_back(scanner::object_mesh(objects.back(), spec.file, ""));
    }
    scanner::AcquireConfig config;
    config.sensor = sensor;
    std::vector<std::vector<scanner::AcquiredView>> acquired(specs.size());
    tbb::parallel_for(std::size_t{0}, specs.size(), [&](std::size_t i) { acquired[i] = scanner::acquire(meshes[i], config); });
    std::vector<ModelView> views;
    for (std::size_t i = 0; i < specs.size(); ++i)
        for (scanner::AcquiredView& view : acquired[i]) {
            views.push_back({std::string(scanner::class_name(objects[i].object_class)), scanner::view_name(specs[i].name, view),
                             std::move(view.cloud.points), view.cloud.viewpoint.origin.cast<float>(),
                             scanner::acquisition_pose(config.sensor, view.distance_m, view.rotation_deg)});
        }
    return views;
}

/// Entries per class and cut kind: counts[class][kind].
std::vector<std::array<std::size_t, kCutKinds>> counts_of(const ModelDatabase& db) {
    std::vector<std::array<std::size_t, kCutKinds>> counts(db.classes.size(), std::array<std::size_t, kCutKinds>{});
    for (const ModelEntry& e : db.entries) ++counts[e.class_id][static_cast<std::size_t>(e.kind)];
    return counts;
}

std::string summary(const ModelDatabase& db) {
    const auto counts = counts_of(db);
    std::string text = std::to_string(db.full_models.size()) + " full, " +
                       std::to_string(db.entries.size() - db.full_models.size()) + " partial models";
    for (std::size_t c = 0; c < db.classes.size(); ++c) {
        text += c == 0 ? " (" : "; ";
        text += db.classes[c] + ":";
        for (std::size_t k = 0; k < kCutKinds; ++k) {
            text += ' ';
            text += cut_kind_name(static_cast<CutKind>(k));
            text += ' ';
            text += std::to_string(counts[c][k]);
        }
    }
    return text + (db.classes.empty() ? "" : ")");
}

/// The normal radius where --normal-radius is not given: the recipe's 3 cm, widened for a sensor
/// whose returns lie farther apart, so that the normals' disc still holds about 4 of them
/// on a surface 3 m away (radius sqrt(4 / pi) x the spacing): 5.9 cm for sparse-360's 1 deg grid;
/// ptu-hokuyo (1.9 cm) and the Kinect (0.5 cm) keep 3 cm. On office30-tune with databases
/// acquired by sparse-360, 3, 4.5, 6 and 8 cm found 13, 14, 17 and 14 of 40 objects (4, 9, 7
/// and 8 false furniture; candidate recall@8 83, 88, 81, 81 %); the ptu-hokuyo library at 4.5 cm
/// 44 of 112 against 47, with twice the false furniture.
/// Views acquired by several sensors take the sparsest one's radius.
float normal_radius_for(std::span<const scanner::SensorModel> sensors, float recipe_radius) {
    constexpr float kRange = 3.0f;
    float radius = recipe_radius;
    for (const scanner::SensorModel& sensor : sensors)
        radius = std::max(radius, 2 / std::sqrt(std::numbers::pi_v<float>) * scanner::sample_spacing_m(sensor, kRange));
    return radius;
}

void run_build(DbBuildOptions options) {
    if (options.models.empty() == !options.use_default)
        throw CLI::ValidationError("db build", "give exactly one of --models DIR and --default");
    if (!options.use_default && (options.reference || !options.objects.empty() || !options.types.empty()))
        throw CLI::ValidationError("db build", "--reference, --objects and --types choose the objects of --default");
    if (!options.use_default && options.sensor.chosen())
        throw CLI::ValidationError("db build", "--sensor and --sensor-height choose the acquisition sensor of --default; "
                                               "a --models folder was acquired with its own");
    options.config.features.voxel_grid = options.leaf_m > 0 ? std::optional<VoxelGridParams>(VoxelGridParams{options.leaf_m, 1})
                                                   : std::nullopt;
    const std::filesystem::path models = options.models;
    std::vector<std::filesystem::path> objects(options.objects.begin(), options.objects.end());
    if (objects.empty() && options.reference) objects = {VPOD_REFERENCE_DIR};
    if (objects.empty()) objects = {VPOD_LIBRARY_DIR, VPOD_LIBRARY_VARIANTS_DIR};
    const auto start = std::chrono::steady_clock::now();
    std::vector<NamedPath> inputs{{"--models", models / "manifest.json"}};
    std::vector<ObjectSpec> specs;
    if (options.use_default) {
        specs = object_specs(objects, options.types);
        inputs.clear();
        for (const ObjectSpec& spec : specs) inputs.push_back({"--objects", spec.file});
    }
    check_output_paths(inputs, {{"--out", options.out}});
    AcquiredViews acquired;
    if (options.use_default) {
        const scanner::SensorModel sensor = chosen_acquisition_sensor(options.sensor, options.seed);
        acquired.views = default_views(specs, sensor);
        acquired.sensor = sensor_record(scanner::sensor_to_json(sensor), chosen_profile(options.sensor));
        acquired.sensor_models = {sensor};
    } else {
        acquired = views_from_folder(options.models);
    }
    if (!options.normal_radius_given) {
        if (!acquired.unreadable_sensor.empty())
            throw CLI::ValidationError("db build", acquired.unreadable_sensor +
                                                       " (the sensor sets the normal radius: give --normal-radius to build without it)");
        options.config.features.normal_radius_m =
            normal_radius_for(acquired.sensor_models, options.config.features.normal_radius_m);
    }
    const auto read = std::chrono::steady_clock::now();
    ModelDatabase db;
    try {
        db = build_model_database(acquired.views, options.config);
    } catch (const std::invalid_argument& error) {
        throw CLI::ValidationError("db build", error.what());
    }
    db.acquisition_sensor = acquired.sensor.dump();
    const auto built = std::chrono::steady_clock::now();
    const std::string bytes = encode_database(db);
    write_file_atomically(options.out, bytes);
    const auto done = std::chrono::steady_clock::now();
    auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    std::printf("wrote %s: %s, %.1f MB (%s %.1f s, features %.1f s, write %.1f s)\n", options.out.c_str(),
                summary(db).c_str(), static_cast<double>(bytes.size()) / 1e6, options.use_default ? "acquire" : "read",
                seconds(start, read), seconds(read, built), seconds(built, done));
    if (!db.skipped_views.empty())
        std::fprintf(stderr, "db build: skipped %zu of %zu views, too sparse for the feature recipe: %s\n",
                     db.skipped_views.size(), acquired.views.size(), skipped_summary(db.skipped_views).c_str());
}

void run_info(const DbInfoOptions& options) {
    const ModelDatabase db = load_database(options.file);
    const auto bytes = std::filesystem::file_size(options.file);
    const auto counts = counts_of(db);
    std::size_t points = 0;
    for (const FullModel& full : db.full_models) points += static_cast<std::size_t>(full.points.cols());
    if (options.json) {
        nlohmann::json classes = nlohmann::json::array();
        for (std::size_t c = 0; c < db.classes.size(); ++c) {
            nlohmann::json entry{{"class", db.classes[c]}};
            std::size_t total = 0;
            for (std::size_t k = 0; k < kCutKinds; ++k)
                entry[std::string(cut_kind_name(static_cast<CutKind>(k)))] = counts[c][k], total += counts[c][k];
            entry["total"] = total;
            classes.push_back(entry);
        }
        const DatabaseConfig& c = db.config;
        const nlohmann::json info{
            {"file", options.file},
            {"bytes", bytes},
            {"format_version", kDatabaseFormatVersion},
            {"full_models", db.full_models.size()},
            {"partial_models", db.entries.size() - db.full_models.size()},
            {"entries", db.entries.size()},
            {"full_model_points", points},
            {"sensor", recorded_sensor(db.acquisition_sensor)},
            {"parameters",
             {{"step_m", c.partial.step_m},
              {"min_extent_m", c.partial.min_extent_m},
              {"max_extent_m", c.partial.max_extent_m},
              {"features", feature_recipe_json(c.features)}}},
            {"classes", classes}};
        std::cout << info.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
        return;
    }
    std::printf("%s: vpod database version %u, %.2f MB\n", options.file.c_str(), kDatabaseFormatVersion,
                static_cast<double>(bytes) / 1e6);
    std::printf("  %zu full models (%zu points), %zu partial models, %zu VFH rows\n", db.full_models.size(), points,
                db.entries.size() - db.full_models.size(), db.vfh.rows());
    const DatabaseConfig& c = db.config;
    std::printf("  cuts: step %.3g m until %.3g-%.3g m remain\n", static_cast<double>(c.partial.step_m),
                static_cast<double>(c.partial.min_extent_m), static_cast<double>(c.partial.max_extent_m));
    std::printf("  features: %s\n", feature_recipe_json(c.features).dump().c_str());
    const nlohmann::json sensor = recorded_sensor(db.acquisition_sensor);
    std::printf("  sensor: %s\n",
                (sensor.is_string() ? sensor.get<std::string>() : sensor.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace))
                    .c_str());
    std::printf("  %-10s %6s %6s %6s %6s %6s\n", "class", "full", "bottom", "left", "right", "total");
    for (std::size_t k = 0; k < db.classes.size(); ++k) {
        const auto& n = counts[k];
        std::printf("  %-10s %6zu %6zu %6zu %6zu %6zu\n", db.classes[k].c_str(), n[0], n[1], n[2], n[3],
                    n[0] + n[1] + n[2] + n[3]);
    }
}

}  // namespace

void add_db_command(CLI::App& app) {
    CLI::App* db = app.add_subcommand("db", "Build or describe a model database (.vpod) of full and partial models");
    db->require_subcommand(1);

    auto build = std::make_shared<DbBuildOptions>();
    CLI::App* b = db->add_subcommand("build", "Build a database from acquired views (--models) or the furniture library");
    b->add_option("--models", build->models, "Folder of `vpod acquire` output (manifest.json here or in subfolders)");
    b->add_flag("--default", build->use_default,
                "Acquire every object of the furniture library (data/library: each builtin chair and table type and "
                "the shipped meshes; data/library-variants: a smaller and a larger instance of each type; 7 x 16 "
                "views each) and build");
    b->add_flag("--reference", build->reference,
                "With --default: the paper's setting, its reference chair and table alone (data/reference)");
    b->add_option("--objects", build->objects,
                  "With --default: a folder of object specs (*.json, as vpod acquire --object reads) instead; "
                  "repeated, the objects of every folder (e.g. --objects data/library: the library without its variants)")
        ->excludes("--reference");
    b->add_option("--types", build->types, "With --default: only these objects, by spec name (e.g. office_chair,desk)")
        ->delimiter(',');
    b->add_option("--seed", build->seed, "Scanner seed for --default (as vpod acquire --seed)")
        ->capture_default_str()->check(whole_number<std::uint64_t>());
    add_sensor_options(*b, build->sensor);
    b->add_option("--out", build->out, "Database file to write")->required();
    b->add_option("--step", build->config.partial.step_m, "Cut step s in metres")->capture_default_str()
        ->check(CLI::PositiveNumber)->check(kFinite);
    b->add_option("--min-extent", build->config.partial.min_extent_m, "Lower end of t: no cut leaves less (m)")
        ->capture_default_str()->check(CLI::NonNegativeNumber)->check(kFinite);
    b->add_option("--max-extent", build->config.partial.max_extent_m, "Upper end of t: cutting stops within it (m)")
        ->capture_default_str()->check(CLI::PositiveNumber)->check(kFinite);
    CLI::Option* normal_radius =
        b->add_option("--normal-radius", build->config.features.normal_radius_m,
                      "Normal estimation radius for the VFHs (m); without it, widened for an acquisition sensor "
                      "(--default's, or the one the manifests record) whose returns are farther apart than 2.7 cm at 3 m")
            ->capture_default_str()->check(CLI::PositiveNumber)->check(kFinite);
    b->add_option("--normal-k", build->config.features.normal_k,
                  "Normals from the k nearest points instead of a radius (0: the radius)")
        ->capture_default_str()->check(whole_number<std::size_t>())->check(CLI::Range(std::size_t{0}, kMaxNormalNeighbors));
    b->add_option("--leaf", build->leaf_m, "Voxel grid leaf applied to each view first (m); 0 keeps every point")
        ->capture_default_str()->check(CLI::NonNegativeNumber)->check(kFinite);
    b->add_option("--min-points", build->config.features.min_points,
                  "Leave out cuts with fewer points (or points with a normal)")
        ->capture_default_str()->check(whole_number<std::size_t>())->check(CLI::Range(std::size_t{2}, std::size_t{1} << 32));
    threaded_callback(*b, [build, normal_radius] {
        build->normal_radius_given = normal_radius->count() > 0;
        run_build(*build);
    });

    auto info = std::make_shared<DbInfoOptions>();
    CLI::App* i = db->add_subcommand("info", "Classes, counts per class and cut kind, size and parameters");
    i->add_option("FILE", info->file, "A .vpod database")->required();
    i->add_flag("--json", info->json, "Print JSON");
    i->callback([info] { run_info(*info); });
}

}  // namespace vpod::cli
