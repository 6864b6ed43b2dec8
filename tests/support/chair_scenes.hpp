#pragma once
// A small chairs-only model database and synthetic scenes to detect in: shared by the detector
// and evaluation tests (the database takes seconds to build, so the test binary builds it once).

#include "vpod/engine/detector.hpp"
#include "vpod/scanner/acquire.hpp"
#include "vpod/scanner/furniture.hpp"
#include "vpod/scanner/mesh_ops.hpp"
#include "vpod/scanner/scanner.hpp"
#include "vpod/scanner/scene.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace vpod::test {

/// data/reference/chair.json: the chair the default database is built from.
inline scanner::SceneObject reference_chair() {
    scanner::SceneObject chair;
    chair.source = scanner::BuiltinSource{"four_leg_chair", {}};
    chair.object_class = scanner::ObjectClass::chair;
    return chair;
}

/// One object of a test database: the object, its class and its full models' name.
struct DatabaseObject {
    scanner::SceneObject object;
    std::string class_name;
    std::string name;
};

/// A database from 2 of the paper's distances x 16 rotations of each object, each full model
/// (`name`_distance_rotation) of its class with its object pose.
inline ModelDatabase objects_database(const std::vector<DatabaseObject>& objects) {
    scanner::AcquireConfig config;
    config.distances_m = {1.66, 2.59};
    std::vector<ModelView> views;
    for (const DatabaseObject& object : objects) {
        const TriangleMesh mesh = scanner::object_mesh(object.object, object.name, "");
        for (const scanner::AcquiredView& view : scanner::acquire(mesh, config))
            views.push_back({object.class_name,
                             object.name + "_" + std::to_string(view.distance_index) + "_" + std::to_string(view.rotation_index),
                             view.cloud.points, view.cloud.viewpoint.origin.cast<float>(),
                             scanner::acquisition_pose(config.sensor, view.distance_m, view.rotation_deg)});
    }
    return build_model_database(views);
}

/// objects_database of one object.
inline ModelDatabase one_object_database(const scanner::SceneObject& object, const std::string& class_name,
                                         const std::string& name) {
    return objects_database({{object, class_name, name}});
}

/// A chairs-only database (a one-class database, itself a case of the issue) of the reference chair.
inline const ModelDatabase& chair_database() {
    static const ModelDatabase database = one_object_database(reference_chair(), "chair", "chair");
    return database;
}

inline const Detector& chair_detector() {
    static const Detector detector(chair_database());
    return detector;
}

struct SceneScan {
    scanner::Scan scan;
    Eigen::Isometry3f sensor_pose = Eigen::Isometry3f::Identity();
};

/// The default sensor's sweep of `objects` on the floor.
inline SceneScan scan_scene(std::vector<scanner::SceneObject> objects) {
    scanner::Scene scene;
    scene.objects = std::move(objects);
    const std::vector<scanner::LabeledMesh> world = scanner::build_world(scene, "test_scene.json");
    SceneScan result{scanner::scan(scanner::ScanWorld(world, scene.floor), scene.sensor), {}};
    const Viewpoint viewpoint = scanner::sensor_viewpoint(scene.sensor);
    result.sensor_pose = Eigen::Translation3f(viewpoint.origin.cast<float>()) * viewpoint.orientation.cast<float>();
    return result;
}

/// The detection whose points are mostly of scene object `label`, or nullptr.
inline const Detection* detection_of(const DetectionResult& result, const scanner::Scan& scan, std::uint32_t label) {
    for (const Detection& detection : result.detections) {
        std::size_t hits = 0;
        for (std::uint32_t i : detection.points) hits += scan.cloud.label[i] == label;
        if (2 * hits > detection.points.size()) return &detection;
    }
    return nullptr;
}

}  // namespace vpod::test
