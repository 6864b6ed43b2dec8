#include "vpod/scanner/acquire.hpp"

#include "vpod/scanner/mesh_ops.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

namespace vpod::scanner {
namespace {

/// SplitMix64 finaliser: a view's seed from the acquisition seed and the view index.
std::uint64_t mix(std::uint64_t seed, std::uint64_t index) {
    std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (index + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/// The points of `scan` that are not the floor (label 0), viewpoint kept.
PointCloud without_floor(const PointCloud& cloud) {
    std::size_t kept = 0;
    for (std::uint32_t label : cloud.label) kept += label != 0;
    PointCloud object = PointCloud::unorganized(kept);
    object.label.reserve(kept);
    std::size_t out = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        if (cloud.label[i] == 0) continue;
        object.points.col(static_cast<Eigen::Index>(out++)) = cloud.points.col(static_cast<Eigen::Index>(i));
        object.label.push_back(cloud.label[i]);
    }
    object.viewpoint = cloud.viewpoint;
    return object;
}

/// The pitch that points the optical axis, along the sensor's heading, at the centre of the
/// placed object's bounding box.
float aimed_pitch_deg(const SensorModel& sensor, const TriangleMesh& placed) {
    const Eigen::Vector3f to_centre = mesh_bounds(placed).center() - sensor.position;
    const double ahead = to_centre.head<2>().norm();
    return static_cast<float>(std::atan2(static_cast<double>(to_centre.z()), ahead) * 180.0 / std::numbers::pi);
}

}  // namespace

SensorModel acquisition_sensor(SensorModel sensor) {
    if (sensor.projection != Projection::pinhole) sensor.tilt_min_deg = std::min(sensor.tilt_min_deg, -85.0f);
    return sensor;
}

double viewing_elevation_deg(const SensorModel& sensor, double distance_m) {
    return std::atan2(static_cast<double>(sensor.position.z()), distance_m) * 180.0 / std::numbers::pi;
}

Eigen::Isometry3f acquisition_pose(const SensorModel& sensor, double distance_m, double rotation_deg) {
    const double heading = static_cast<double>(sensor.yaw_deg) * std::numbers::pi / 180.0;
    const Eigen::Vector3f position(sensor.position.x() + static_cast<float>(distance_m * std::cos(heading)),
                                   sensor.position.y() + static_cast<float>(distance_m * std::sin(heading)), 0.0f);
    // Yaw 180 deg past the heading turns the object's front (+x) back towards the sensor.
    return object_pose(position, static_cast<float>(static_cast<double>(sensor.yaw_deg) + 180.0 + rotation_deg));
}

std::vector<AcquiredView> acquire(const TriangleMesh& object, const AcquireConfig& config) {
    if (object.triangle_count() == 0) throw std::invalid_argument("acquire: the object mesh has no triangles");
    if (config.rotations < 1) throw std::invalid_argument("acquire: rotations must be >= 1");
    for (double d : config.distances_m)
        if (!std::isfinite(d) || d <= 0) throw std::invalid_argument("acquire: distances must be finite and > 0");
    validate(config.sensor);

    std::vector<AcquiredView> views;
    views.reserve(config.distances_m.size() * static_cast<std::size_t>(config.rotations));
    for (std::size_t k = 0; k < config.distances_m.size(); ++k)
        for (std::size_t r = 0; r < static_cast<std::size_t>(config.rotations); ++r) {
            AcquiredView view;
            view.distance_index = k;
            view.rotation_index = r;
            view.distance_m = config.distances_m[k];
            view.rotation_deg = 360.0 * static_cast<double>(r) / config.rotations;
            view.elevation_deg = viewing_elevation_deg(config.sensor, view.distance_m);
            const LabeledMesh placed[] = {
                {transformed(object, acquisition_pose(config.sensor, view.distance_m, view.rotation_deg)), 1}};
            SensorModel sensor = config.sensor;
            sensor.seed = mix(config.sensor.seed, views.size());
            if (sensor.projection == Projection::pinhole) sensor.pitch_deg = aimed_pitch_deg(sensor, placed[0].mesh);
            view.pitch_deg = sensor.pitch_deg;
            view.cloud = without_floor(scan(ScanWorld(placed, true), sensor).cloud);
            views.push_back(std::move(view));
        }
    return views;
}

std::string view_name(std::string_view object, const AcquiredView& view) {
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, "_d%03d_r%04d", static_cast<int>(std::lround(view.distance_m * 100)),
                  static_cast<int>(std::lround(view.rotation_deg * 10)));
    return std::string(object) + suffix;
}

std::optional<ViewName> parse_view_name(std::string_view name) {
    constexpr std::size_t kSuffix = 11;  // "_d" 3 digits "_r" 4 digits
    if (name.size() <= kSuffix) return std::nullopt;
    const std::string_view suffix = name.substr(name.size() - kSuffix);
    const auto number = [&](std::size_t first, std::size_t digits) -> std::optional<int> {
        int value = 0;
        for (std::size_t i = first; i < first + digits; ++i) {
            if (suffix[i] < '0' || suffix[i] > '9') return std::nullopt;
            value = 10 * value + (suffix[i] - '0');
        }
        return value;
    };
    if (suffix.substr(0, 2) != "_d" || suffix.substr(5, 2) != "_r") return std::nullopt;
    const std::optional<int> distance = number(2, 3), rotation = number(7, 4);
    if (!distance || !rotation) return std::nullopt;
    return ViewName{std::string(name.substr(0, name.size() - kSuffix)), *distance, *rotation};
}

}  // namespace vpod::scanner
