#pragma once
// Model acquisition as in the paper (section V): one object alone, scanned from 7 distances
// x 16 rotations, floor points removed. These full views are what the model database is
// built from.
//
// The paper says the distances give "a constant vertical viewpoint change on the obstacle of
// 9 deg" for a sensor 1.5 m high. They do not: the elevation of the line of sight to the
// object's foot, atan(1.5 / d), is 60.2, 54.0, 48.0, 42.0, 36.0, 30.0, 24.0 deg, i.e. the
// distances are d_k = 1.5 tan(30 + 6 k deg) and the step is 6 deg. We keep the paper's
// distances (they are what the database was built from) and report the real angles.

#include "vpod/io/mesh.hpp"
#include "vpod/io/point_cloud.hpp"
#include "vpod/scanner/scanner.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vpod::scanner {

/// The paper's acquisition distances, metres from the sensor's foot to the object's origin.
inline constexpr std::array<double, 7> kPaperDistances{0.86, 1.09, 1.35, 1.66, 2.06, 2.59, 3.37};

/// A sensor adapted to acquisition: a laser looks down to at least -85 deg (at 0.86 m the near
/// edge of a table is only a few centimetres from the sensor's foot, far below the default
/// -60 deg); a pinhole camera is kept as it is, since acquire() aims it at the object in each
/// view. Everything else (height, grid, noise) stays the sensor's.
SensorModel acquisition_sensor(SensorModel sensor);

struct AcquireConfig {
    /// acquisition_sensor of the default laser.
    SensorModel sensor = acquisition_sensor(SensorModel{});
    std::vector<double> distances_m{kPaperDistances.begin(), kPaperDistances.end()};
    int rotations = 16;  ///< evenly spaced over 360 deg: 22.5 deg steps
};

/// One view. The cloud is in the world frame (floor z = 0, sensor at config.sensor.position,
/// VIEWPOINT set, with the view's pitch), label 1 on every point: the object's points only.
struct AcquiredView {
    PointCloud cloud;
    std::size_t distance_index = 0, rotation_index = 0;
    double distance_m = 0;
    double rotation_deg = 0;   ///< 0: the object's front (+x of its frame) faces the sensor
    double elevation_deg = 0;  ///< viewing_elevation_deg of this distance
    /// The pitch the sensor had (pinhole: aimed at the object, else config.sensor's pitch_deg).
    double pitch_deg = 0;
};

/// Degrees below the horizontal of the line from the sensor to the floor point `distance_m`
/// ahead of the sensor's foot: atan(height / distance).
double viewing_elevation_deg(const SensorModel& sensor, double distance_m);

/// Places `object` (object frame, mesh_ops.hpp) `distance_m` ahead of the sensor along its
/// heading, turned by `rotation_deg` from facing the sensor: the object pose of a view.
Eigen::Isometry3f acquisition_pose(const SensorModel& sensor, double distance_m, double rotation_deg);

/// distances x rotations views, distance-major, each a scan of the object alone on the floor
/// with the floor's points dropped. The sensor's seed is varied per view (hash of seed and
/// view index). A pinhole camera is pitched in each view so that its optical axis passes
/// through the centre of the placed object's bounding box (a camera 1.5 m up, level, would not
/// see an object 0.86 m ahead); its heading stays the sensor's. Throws std::invalid_argument
/// for a mesh without triangles, a non-positive or non-finite distance, rotations < 1, or a bad
/// sensor.
std::vector<AcquiredView> acquire(const TriangleMesh& object, const AcquireConfig& config = {});

/// A view's name, `<object>_d086_r0225`: the distance in centimetres and the rotation in tenths
/// of a degree. The stem of `vpod acquire`'s files and the model names of a database.
std::string view_name(std::string_view object, const AcquiredView& view);

struct ViewName {
    std::string object;
    int distance_cm = 0;
    int rotation_decidegrees = 0;
};

/// view_name's parts, or nullopt for a name of any other form.
std::optional<ViewName> parse_view_name(std::string_view name);

}  // namespace vpod::scanner
