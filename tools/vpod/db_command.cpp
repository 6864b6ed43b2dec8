// vpod db build / vpod db info: the model database of full and partial models (paper IV-A).
// `build --models DIR` reads what `vpod acquire` writes (PCDs listed in manifest.json, in DIR
// or in each of its subfolders); `build --default` acquires the reference chair and table
// (data/reference/*.json) at the paper's 7 distances x 16 rotations and builds in one step.

#include "commands.hpp"
#include "detector_options.hpp"
#include "option_checks.hpp"
#include "output_paths.hpp"

#include "vpod/engine/database_file.hpp"
#include "vpod/engine/model_database.hpp"
#include "vpod/kernels/normals.hpp"
#include "vpod/io/atomic_file.hpp"
#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/json_text.hpp"
#include "vpod/scanner/acquire.hpp"
#include "vpod/scanner/furniture.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vpod::cli {
namespace {

struct DbBuildOptions {
    std::string models, out;
    bool use_default = false;
    std::string reference = VPOD_REFERENCE_DIR;
    std::uint64_t seed = 1;
    DatabaseConfig config;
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

/// The views of one `vpod acquire` folder, in manifest order.
void read_manifest(const std::filesystem::path& folder, std::vector<ModelView>& views) {
    const std::filesystem::path manifest = folder / "manifest.json";
    const nlohmann::json json = read_json_file<nlohmann::json>(manifest);
    if (!json.is_object() || !json.contains("scans") || !json["scans"].is_array())
        throw IoError(manifest, "expected an object with a \"scans\" array (as vpod acquire writes)");
    const std::string object_class = json.value("class", std::string());
    for (const nlohmann::json& scan : json["scans"]) {
        if (!scan.is_object() || !scan.contains("file") || !scan["file"].is_string())
            throw IoError(manifest, "a scan without a \"file\" name");
        const std::string file = scan["file"].get<std::string>();
        const std::string view_class =
            scan.contains("class") && scan["class"].is_string() ? scan["class"].get<std::string>() : object_class;
        if (view_class.empty()) throw IoError(manifest, file + ": no class");
        const PointCloud cloud = read_cloud(folder / file);
        views.push_back({view_class, std::filesystem::path(file).stem().string(), cloud.points,
                         cloud.viewpoint.origin.cast<float>(), manifest_object_pose(json, scan)});
    }
}

std::vector<ModelView> views_from_folder(const std::filesystem::path& dir) {
    std::vector<ModelView> views;
    if (std::filesystem::exists(dir / "manifest.json")) {
        read_manifest(dir, views);
        return views;
    }
    std::error_code error;
    std::vector<std::filesystem::path> folders;
    for (const auto& item : std::filesystem::directory_iterator(dir, error))
        if (item.is_directory() && std::filesystem::exists(item.path() / "manifest.json")) folders.push_back(item.path());
    if (error) throw IoError(dir, "cannot list the folder: " + error.message());
    std::sort(folders.begin(), folders.end());
    if (folders.empty()) throw IoError(dir, "no manifest.json here or in its subfolders (vpod acquire writes one)");
    for (const std::filesystem::path& folder : folders) read_manifest(folder, views);
    return views;
}

/// The reference chair and table acquired as `vpod acquire --object` does (same seed, same
/// sensor), named as its files are.
std::vector<ModelView> default_views(const std::filesystem::path& reference, std::uint64_t seed) {
    std::vector<ModelView> views;
    for (const char* name : {"chair", "table"}) {
        const std::filesystem::path file = reference / (std::string(name) + ".json");
        const scanner::SceneObject object = scanner::parse_object_spec(read_json_file<nlohmann::json>(file), file);
        scanner::AcquireConfig config;
        config.sensor.seed = seed;
        for (scanner::AcquiredView& view : scanner::acquire(scanner::object_mesh(object, file, ""), config)) {
            char suffix[32];
            std::snprintf(suffix, sizeof suffix, "_d%03d_r%04d", static_cast<int>(std::lround(view.distance_m * 100)),
                          static_cast<int>(std::lround(view.rotation_deg * 10)));
            views.push_back({std::string(scanner::class_name(object.object_class)), name + std::string(suffix),
                             std::move(view.cloud.points), view.cloud.viewpoint.origin.cast<float>(),
                             scanner::acquisition_pose(config.sensor, view.distance_m, view.rotation_deg)});
        }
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

void run_build(DbBuildOptions options) {
    if (options.models.empty() == !options.use_default)
        throw CLI::ValidationError("db build", "give exactly one of --models DIR and --default");
    options.config.features.voxel_grid = options.leaf_m > 0 ? std::optional<VoxelGridParams>(VoxelGridParams{options.leaf_m, 1})
                                                   : std::nullopt;
    const std::filesystem::path models = options.models, reference = options.reference;
    check_output_paths(options.use_default ? std::vector<NamedPath>{{"--reference", reference / "chair.json"},
                                                                    {"--reference", reference / "table.json"}}
                                           : std::vector<NamedPath>{{"--models", models / "manifest.json"}},
                       {{"--out", options.out}});
    const auto start = std::chrono::steady_clock::now();
    const std::vector<ModelView> views =
        options.use_default ? default_views(options.reference, options.seed) : views_from_folder(options.models);
    const auto acquired = std::chrono::steady_clock::now();
    ModelDatabase db;
    try {
        db = build_model_database(views, options.config);
    } catch (const std::invalid_argument& error) {
        throw CLI::ValidationError("db build", error.what());
    }
    const std::string bytes = encode_database(db);
    write_file_atomically(options.out, bytes);
    const auto done = std::chrono::steady_clock::now();
    auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    std::printf("wrote %s: %s, %.1f MB (%s %.1f s, build %.1f s)\n", options.out.c_str(), summary(db).c_str(),
                static_cast<double>(bytes.size()) / 1e6, options.use_default ? "acquire" : "read",
                seconds(start, acquired), seconds(acquired, done));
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
    CLI::App* b = db->add_subcommand("build", "Build a database from acquired views (--models) or the reference objects");
    b->add_option("--models", build->models, "Folder of `vpod acquire` output (manifest.json here or in subfolders)");
    b->add_flag("--default", build->use_default, "Acquire the reference chair and table (7 x 16 views each) and build");
    b->add_option("--reference", build->reference, "Folder with chair.json and table.json for --default")
        ->capture_default_str();
    b->add_option("--seed", build->seed, "Scanner seed for --default (as vpod acquire --seed)")
        ->capture_default_str()->check(whole_number<std::uint64_t>());
    b->add_option("--out", build->out, "Database file to write")->required();
    b->add_option("--step", build->config.partial.step_m, "Cut step s in metres")->capture_default_str()
        ->check(CLI::PositiveNumber)->check(kFinite);
    b->add_option("--min-extent", build->config.partial.min_extent_m, "Lower end of t: no cut leaves less (m)")
        ->capture_default_str()->check(CLI::NonNegativeNumber)->check(kFinite);
    b->add_option("--max-extent", build->config.partial.max_extent_m, "Upper end of t: cutting stops within it (m)")
        ->capture_default_str()->check(CLI::PositiveNumber)->check(kFinite);
    b->add_option("--normal-radius", build->config.features.normal_radius_m, "Normal estimation radius for the VFHs (m)")
        ->capture_default_str()->check(CLI::PositiveNumber)->check(kFinite);
    b->add_option("--normal-k", build->config.features.normal_k,
                  "Normals from the k nearest points instead of a radius (0: the radius)")
        ->capture_default_str()->check(whole_number<std::size_t>())->check(CLI::Range(std::size_t{0}, kMaxNormalNeighbors));
    b->add_option("--leaf", build->leaf_m, "Voxel grid leaf applied to each view first (m); 0 keeps every point")
        ->capture_default_str()->check(CLI::NonNegativeNumber)->check(kFinite);
    b->add_option("--min-points", build->config.features.min_points,
                  "Leave out cuts with fewer points (or points with a normal)")
        ->capture_default_str()->check(whole_number<std::size_t>())->check(CLI::Range(std::size_t{2}, std::size_t{1} << 32));
    threaded_callback(*b, [build] { run_build(*build); });

    auto info = std::make_shared<DbInfoOptions>();
    CLI::App* i = db->add_subcommand("info", "Classes, counts per class and cut kind, size and parameters");
    i->add_option("FILE", info->file, "A .vpod database")->required();
    i->add_flag("--json", info->json, "Print JSON");
    i->callback([info] { run_info(*info); });
}

}  // namespace vpod::cli
