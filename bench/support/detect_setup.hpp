#pragma once
// The end-to-end benchmarks' input, shared so that vpod's detector, the PCL pipeline peer and the
// scaling study all run on the same bytes: the paper's reference database (data/reference's chair
// and table, 7 x 16 views each, scanner seed 1: what `vpod db build --default --reference`
// builds; VPOD_BENCH_DATABASE names another, such as the library default) and one
// office scene of data/office30 scanned by the synthetic laser. Building the database acquires
// 224 scans and takes tens of seconds, so callers build it once per program.

#include "vpod/engine/database_file.hpp"
#include "vpod/engine/model_database.hpp"
#include "vpod/scanner/acquire.hpp"
#include "vpod/scanner/scene.hpp"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace vpod::bench {

inline const std::filesystem::path kDataDir = VPOD_DATA_DIR;

/// `vpod db build --default --reference`'s views: data/reference's chair and table, scanner seed 1.
inline std::vector<ModelView> default_model_views() {
    std::vector<ModelView> views;
    for (const char* name : {"chair", "table"}) {
        const std::filesystem::path file = kDataDir / "reference" / (std::string(name) + ".json");
        std::ifstream in(file);
        const scanner::SceneObject object = scanner::parse_object_spec(nlohmann::json::parse(in), file);
        for (scanner::AcquiredView& view :
             scanner::acquire(scanner::object_mesh(object, file, ""), scanner::AcquireConfig{})) {
            std::string label = name;
            label += '_';
            label += std::to_string(views.size());
            views.push_back({std::string(scanner::class_name(object.object_class)), std::move(label),
                             std::move(view.cloud.points), view.cloud.viewpoint.origin.cast<float>()});
        }
    }
    return views;
}

/// The default database, built here, or when the environment variable VPOD_BENCH_DATABASE names
/// a file, read from it (and built and saved there first if it does not exist): building takes
/// tens of seconds, which a run of one benchmark should not pay every time. The cache is the
/// caller's to delete when the database code or data/reference change.
inline ModelDatabase default_database() {
    const char* cache = std::getenv("VPOD_BENCH_DATABASE");
    if (cache == nullptr || *cache == '\0') return build_model_database(default_model_views());
    if (std::filesystem::exists(cache)) return load_database(cache);
    ModelDatabase database = build_model_database(default_model_views());
    save_database(database, cache);
    return database;
}

/// A scan and the sensor pose it was taken from (sensor frame to world).
struct OfficeScan {
    Points points;
    Eigen::Isometry3f sensor_pose = Eigen::Isometry3f::Identity();
};

/// One sweep of the synthetic laser over data/office30/<stem>.json. `angular_scale` multiplies
/// the sensor's pan and tilt steps (1: the default 0.25 x 0.5 degree sweep, about 165,000
/// points for office_05; 0.5 gives four times the rays), the way to change a scan's size
/// without changing the scene.
inline OfficeScan office_scan(const std::string& stem = "office_05", float angular_scale = 1.0f) {
    const scanner::LoadedScene office = scanner::load_scene(kDataDir / "office30" / (stem + ".json"));
    scanner::SensorModel sensor = office.scene.sensor;
    sensor.step_deg *= angular_scale;
    sensor.tilt_step_deg *= angular_scale;
    OfficeScan made;
    made.points = scanner::scan(scanner::ScanWorld(office.world, office.scene.floor), sensor).cloud.points;
    const Viewpoint viewpoint = scanner::sensor_viewpoint(sensor);
    made.sensor_pose = Eigen::Translation3f(viewpoint.origin.cast<float>()) * viewpoint.orientation.cast<float>();
    return made;
}

}  // namespace vpod::bench
