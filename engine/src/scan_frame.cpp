#include "vpod/engine/scan_frame.hpp"

#include "vpod/engine/segmentation.hpp"
#include "vpod/kernels/ground_removal.hpp"

#include <Eigen/Eigenvalues>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void require(bool condition, const std::string& message) {
    if (!condition) throw std::invalid_argument("scan frame: " + message);
}

/// The kept columns whose coordinates were already seen in an earlier kept column, set to NaN;
/// returns how many. Sorting by the coordinates' bits (then the column) makes the first copy
/// the one kept whatever the thread count. Columns must fit 32 bits (Indices do). Points beyond
/// kMaxCoordinate (a driver's FLT_MAX sentinels) are left for the segmentation to count.
std::size_t collapse_duplicates(Points& points) {
    // (x and y bits, z bits and column): sorted, copies of a point are adjacent, first copy first.
    using Key = std::pair<std::uint64_t, std::uint64_t>;
    const auto bits = [](float v) { return static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(v + 0.0f)); };  // -0 is +0
    std::vector<Key> keys;
    keys.reserve(static_cast<std::size_t>(points.cols()));
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        if (points.col(i).allFinite() && points.col(i).cwiseAbs().maxCoeff() <= kMaxCoordinate)
            keys.emplace_back(bits(points(0, i)) << 32 | bits(points(1, i)), bits(points(2, i)) << 32 | static_cast<std::uint64_t>(i));
    tbb::parallel_sort(keys.begin(), keys.end());
    std::size_t collapsed = 0;
    for (std::size_t k = 1; k < keys.size(); ++k)
        if (keys[k].first == keys[k - 1].first && keys[k].second >> 32 == keys[k - 1].second >> 32) {
            points.col(static_cast<Eigen::Index>(keys[k].second & 0xFFFFFFFFu)).setConstant(kNaN);
            ++collapsed;
        }
    return collapsed;
}

struct Plane {
    Eigen::Vector3f normal;  // unit, up
    float offset;            // normal . p + offset = 0

    float signed_distance(const Eigen::Vector3f& p) const { return normal.dot(p) + offset; }
};

Plane plane_of(const GroundPlane& fit) {
    return {fit.coefficients.head<3>().normalized(), fit.coefficients[3] / fit.coefficients.head<3>().norm()};
}

/// The finite columns of `points` within `band` of `plane` (all finite ones without a plane).
Points columns_near(const Points& points, const std::optional<Plane>& plane, float band, std::size_t stride = 1) {
    std::vector<Eigen::Index> chosen;
    for (Eigen::Index i = 0; i < points.cols(); i += static_cast<Eigen::Index>(stride))
        if (points.col(i).allFinite() && (!plane || std::abs(plane->signed_distance(points.col(i))) <= band))
            chosen.push_back(i);
    Points out(3, static_cast<Eigen::Index>(chosen.size()));
    for (std::size_t k = 0; k < chosen.size(); ++k) out.col(static_cast<Eigen::Index>(k)) = points.col(chosen[k]);
    return out;
}

constexpr int kRefinements = 3;

/// The plane through the finite points within `band` of `plane`, each weighted by the inverse
/// fourth power of its range: a depth camera's noise grows with range squared, so this is the
/// inverse-variance (total) least-squares fit, and far points (a Kinect's distorted floor
/// beyond 4 m) do not tilt it. nullopt when fewer than three points are near, or when they fix
/// no plane.
std::optional<Plane> fit_plane_near_sensor(const Points& points, const Plane& plane, const Eigen::Vector3f& viewpoint,
                                           float band) {
    constexpr double kMinRange = 0.1;  // metres: a point on the sensor must not take all the weight
    double total = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d moments = Eigen::Matrix3d::Zero();
    std::size_t count = 0;
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const Eigen::Vector3f p = points.col(i);
        if (!p.allFinite() || !(std::abs(plane.signed_distance(p)) <= band)) continue;
        const double range = std::max(kMinRange, static_cast<double>((p - viewpoint).norm()));
        const double weight = 1.0 / (range * range * range * range);
        const Eigen::Vector3d q = (p - viewpoint).cast<double>();  // about the sensor: small numbers
        total += weight;
        sum += weight * q;
        moments += weight * q * q.transpose();
        ++count;
    }
    if (count < 3) return std::nullopt;
    const Eigen::Vector3d centroid = sum / total;
    const Eigen::Matrix3d covariance = moments / total - centroid * centroid.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
    Eigen::Vector3d normal = solver.eigenvectors().col(0);
    if (!normal.allFinite() || solver.eigenvalues()(1) <= 0.0) return std::nullopt;
    if (normal.z() < 0.0) normal = -normal;
    const Eigen::Vector3d on_plane = centroid + viewpoint.cast<double>();
    return Plane{normal.cast<float>(), static_cast<float>(-normal.dot(on_plane))};
}

struct FoundPlane {
    Plane plane;
    std::size_t points = 0;
    Eigen::Vector3f centroid;
};

/// Whether `plane` is a surface rather than a horizontal slice through walls: it holds at least
/// twice the points of the shells from `threshold` to 3 `threshold` on either side of it (a slice
/// of a wall has the wall's next rows there; a floor only the feet of what stands on it).
bool stands_out(const Points& points, const Plane& plane, float threshold) {
    std::size_t on = 0, shell = 0;
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const float distance = std::abs(plane.signed_distance(points.col(i)));
        on += distance <= threshold;
        shell += distance > threshold && distance <= 3 * threshold;
    }
    return on >= 2 * shell;
}

/// The lowest large near-horizontal plane of `base` (see FloorFitConfig), or nullopt.
std::optional<Plane> fit_floor(const Points& base, std::size_t kept, const Eigen::Vector3f& viewpoint,
                               const FloorFitConfig& config, std::size_t& planes_found) {
    const std::size_t stride = std::max<std::size_t>(1, (kept + config.sample_points - 1) / config.sample_points);
    // Strided over all columns: NaN columns are spread through an organized cloud, so this keeps
    // about sample_points of the finite ones.
    const Points sample = columns_near(base, std::nullopt, 0.0f, stride);
    Points remaining = sample;
    GroundPlaneParams params;
    params.distance_threshold = config.distance_threshold;
    params.iterations = config.iterations;
    params.max_tilt_deg = config.max_tilt_deg;
    std::vector<FoundPlane> planes;
    for (std::size_t p = 0; p < config.max_planes && remaining.cols() >= 3; ++p) {
        params.seed = config.seed + p;
        const GroundPlane fit = fit_ground_plane(remaining, params);
        if (!fit.found || fit.inlier_count < config.min_plane_points) break;
        const Plane plane = plane_of(fit);
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        Points off(3, static_cast<Eigen::Index>(fit.off_plane.size()));
        std::size_t at = 0, on = 0;
        for (Eigen::Index i = 0; i < remaining.cols(); ++i) {
            if (at < fit.off_plane.size() && fit.off_plane[at] == static_cast<std::uint32_t>(i)) {
                off.col(static_cast<Eigen::Index>(at++)) = remaining.col(i);
            } else {
                sum += remaining.col(i);
                ++on;
            }
        }
        if (stands_out(sample, plane, config.distance_threshold))
            planes.push_back({plane, on, sum / static_cast<float>(std::max<std::size_t>(on, 1))});
        remaining = std::move(off);
    }
    planes_found = planes.size();  // surfaces, not slices
    if (planes.empty()) return std::nullopt;
    std::size_t largest = 0;
    for (const FoundPlane& plane : planes) largest = std::max(largest, plane.points);
    const Eigen::Vector3f up = planes.front().plane.normal;
    const FoundPlane* floor = nullptr;
    for (const FoundPlane& candidate : planes) {
        const bool large = static_cast<float>(candidate.points) >= config.min_plane_fraction * static_cast<float>(largest);
        const bool below_sensor = candidate.plane.signed_distance(viewpoint) >= -kFloorAboveSensor;
        if (large && below_sensor && (!floor || up.dot(candidate.centroid) < up.dot(floor->centroid))) floor = &candidate;
    }
    if (!floor) return std::nullopt;
    // Refitted on every point near it: the subset's plane carries its sampling noise.
    Plane plane = floor->plane;
    for (int round = 0; round < kRefinements; ++round)
        if (const std::optional<Plane> refined = fit_plane_near_sensor(base, plane, viewpoint, config.distance_threshold))
            plane = *refined;
    return plane;
}

}  // namespace

std::optional<UpAxis> parse_up_axis(std::string_view text) {
    static constexpr std::pair<std::string_view, UpAxis> kNames[] = {
        {"x", UpAxis::x},           {"y", UpAxis::y},           {"z", UpAxis::z},
        {"-x", UpAxis::neg_x}, {"-y", UpAxis::neg_y}, {"-z", UpAxis::neg_z}};
    for (const auto& [name, axis] : kNames)
        if (name == text) return axis;
    return std::nullopt;
}

Eigen::Matrix3f up_axis_rotation(UpAxis up) {
    Eigen::Matrix3f r;
    switch (up) {
        case UpAxis::x: r << 0, 0, -1, 0, 1, 0, 1, 0, 0; break;    // about y by -90 deg
        case UpAxis::neg_x: r << 0, 0, 1, 0, 1, 0, -1, 0, 0; break;
        case UpAxis::y: r << 1, 0, 0, 0, 0, -1, 0, 1, 0; break;    // about x by 90 deg
        case UpAxis::neg_y: r << 1, 0, 0, 0, 0, 1, 0, -1, 0; break;
        case UpAxis::z: r.setIdentity(); break;
        case UpAxis::neg_z: r << 1, 0, 0, 0, -1, 0, 0, 0, -1; break;  // about x by 180 deg
    }
    return r;
}

void validate_scan_frame_config(const ScanFrameConfig& c) {
    require(std::isfinite(c.min_range) && c.min_range >= 0.0f, "min_range must be finite and >= 0, got " + std::to_string(c.min_range));
    if (c.crop) {
        require(c.crop->min().allFinite() && c.crop->max().allFinite(), "the crop box must be finite");
        require((c.crop->min().array() < c.crop->max().array()).all(), "the crop box is empty (each min must be below its max)");
    }
    require(std::isfinite(c.floor_z), "floor_z must be finite");
    require(c.frame == CloudFrame::world || c.up == UpAxis::z,
            "an up axis applies to world-frame clouds (a camera frame's up is its -y)");
    const FloorFitConfig& f = c.fit;
    require(std::isfinite(f.distance_threshold) && f.distance_threshold > 0.0f, "the floor fit's distance_threshold must be > 0");
    require(f.iterations >= 1, "the floor fit needs at least one iteration");
    require(f.max_tilt_deg >= 0.0f && f.max_tilt_deg < 90.0f, "the floor fit's max_tilt_deg must be in [0, 90)");
    require(f.sample_points >= 3 && f.max_planes >= 1, "the floor fit needs sample_points >= 3 and max_planes >= 1");
    require(f.min_plane_fraction >= 0.0f && f.min_plane_fraction <= 1.0f, "the floor fit's min_plane_fraction must be in [0, 1]");
}

PreparedScan prepare_scan(const Points& input, const Eigen::Isometry3f& sensor_pose, const ScanFrameConfig& config) {
    validate_scan_frame_config(config);
    const Eigen::Matrix3f rotation = sensor_pose.linear();
    require(sensor_pose.matrix().allFinite(), "the sensor pose is not finite");
    require((rotation.transpose() * rotation).isIdentity(1e-3f) && rotation.determinant() > 0,
            "the sensor pose is not a rigid transform");

    PreparedScan prepared;
    prepared.points = input;
    Points& points = prepared.points;
    // A camera-frame cloud has the camera at its origin.
    const Eigen::Vector3f input_viewpoint =
        config.frame == CloudFrame::camera ? Eigen::Vector3f::Zero() : Eigen::Vector3f(sensor_pose.translation());
    const float min_range_squared = config.min_range * config.min_range;
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const auto p = points.col(i);
        if (!p.allFinite()) {
            ++prepared.non_finite;
        } else if (config.min_range > 0.0f && (Eigen::Vector3f(p) - input_viewpoint).squaredNorm() < min_range_squared) {
            ++prepared.within_min_range;
        } else if (config.crop && !config.crop->contains(Eigen::Vector3f(p))) {
            ++prepared.outside_crop;
        } else {
            continue;
        }
        points.col(i).setConstant(kNaN);
    }
    if (config.collapse_duplicates) prepared.duplicates = collapse_duplicates(points);
    prepared.kept = static_cast<std::size_t>(points.cols()) - prepared.non_finite - prepared.within_min_range -
                    prepared.outside_crop - prepared.duplicates;

    Eigen::Isometry3f input_to_base = Eigen::Isometry3f::Identity();
    Eigen::Isometry3f base_sensor = sensor_pose;
    if (config.frame == CloudFrame::camera) {
        input_to_base = sensor_pose;
        input_to_base.linear() = sensor_pose.linear() * camera_to_sensor_rotation();
    } else {
        input_to_base.linear() = up_axis_rotation(config.up);
        base_sensor = input_to_base * sensor_pose;
    }
    points = input_to_base * points;  // NaN columns stay NaN
    const Eigen::Vector3f viewpoint = base_sensor.translation();

    FloorFit& floor = prepared.floor;
    floor.mode = config.floor;
    floor.found = config.floor != FloorMode::fitted;
    std::optional<Plane> plane;
    if (config.floor == FloorMode::known) plane = Plane{Eigen::Vector3f::UnitZ(), -config.floor_z};
    if (config.floor == FloorMode::fitted) {
        plane = fit_floor(points, prepared.kept, viewpoint, config.fit, floor.planes_found);
        floor.found = plane.has_value();
    }
    Eigen::Isometry3f level = Eigen::Isometry3f::Identity();
    if (plane) {
        floor.plane << plane->normal, plane->offset;
        floor.height = -plane->offset / plane->normal.z();
        floor.tilt_deg = static_cast<float>(std::acos(std::clamp(static_cast<double>(plane->normal.z()), -1.0, 1.0)) *
                                            180.0 / std::numbers::pi);
        floor.sensor_height = plane->signed_distance(viewpoint);
        if (config.floor == FloorMode::fitted)
            for (Eigen::Index i = 0; i < points.cols(); ++i)
                floor.inliers += points.col(i).allFinite() &&
                                 std::abs(plane->signed_distance(points.col(i))) <= config.fit.distance_threshold;
        // The least rotation taking the normal to z keeps the heading; the floor then lies at
        // z = -offset.
        level.linear() = Eigen::Quaternionf::FromTwoVectors(plane->normal, Eigen::Vector3f::UnitZ()).toRotationMatrix();
        level.translation() = Eigen::Vector3f(0.0f, 0.0f, plane->offset);
        points = level * points;
    } else {
        floor.sensor_height = viewpoint.z();
    }
    prepared.input_to_world = level * input_to_base;
    prepared.sensor_pose = level * base_sensor;
    return prepared;
}

}  // namespace vpod
