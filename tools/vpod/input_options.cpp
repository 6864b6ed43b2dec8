#include "input_options.hpp"

#include "detection_json.hpp"
#include "option_checks.hpp"

#include "vpod/engine/database_file.hpp"
#include "vpod/io/error.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <map>
#include <span>
#include <stdexcept>

namespace vpod::cli {

using nlohmann::json;

void add_input_options(CLI::App& command, InputOptions& options, bool with_frame) {
    const std::string group = "Input frame (real scans)";
    if (with_frame)
        command.add_option("--frame", options.frame, "world (z up, floor z = 0) or camera (z forward, y down)")
            ->transform(CLI::CheckedTransformer(
                std::map<std::string, CloudFrame>{{"world", CloudFrame::world}, {"camera", CloudFrame::camera}}))
            ->group(group);
    command.add_option("--up", options.up, "The world-frame cloud's up axis")
        ->check(CLI::IsMember({"x", "y", "z", "-x", "-y", "-z"}))
        ->capture_default_str()
        ->group(group);
    command.add_option("--min-range", options.min_range,
                       "Drop points closer than this to the sensor (metres: the robot's own returns; 0: none)")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber)
        ->check(kFinite)
        ->group(group);
    command.add_option("--crop", options.crop, "Keep only points inside this box: xmin,ymin,zmin,xmax,ymax,zmax (the file's coordinates)")
        ->expected(6)
        ->delimiter(',')
        ->check(kFinite)
        ->group(group);
    CLI::Option* floor = command.add_option("--floor", options.floor,
                                            "auto: fit the floor plane (the lowest large near-horizontal one), level "
                                            "the scan and put the floor at z = 0")
                             ->check(CLI::IsMember({"auto"}))
                             ->group(group);
    command.add_option("--floor-z", options.floor_z, "The floor's known height in the cloud's z-up frame: shifted to z = 0")
        ->expected(1)
        ->check(kFinite)
        ->excludes(floor)
        ->group(group);
}

ScanFrameConfig scan_frame_config(const InputOptions& options, const Eigen::Vector3d& origin_offset) {
    ScanFrameConfig config;
    config.frame = options.frame;
    const std::optional<UpAxis> up = parse_up_axis(options.up);
    if (!up) throw CLI::ValidationError("--up", "expected x, y, z, -x, -y or -z, got " + options.up);
    config.up = *up;
    if (config.frame == CloudFrame::camera && config.up != UpAxis::z)
        throw CLI::ValidationError("--up", "applies to world-frame clouds: a camera frame's up is its -y (drop --up or --frame camera)");
    config.min_range = options.min_range;
    if (!options.crop.empty()) {
        const std::vector<float>& c = options.crop;
        const Eigen::Vector3f offset = origin_offset.cast<float>();
        const Eigen::Vector3f low(c[0], c[1], c[2]), high(c[3], c[4], c[5]);
        if (!(low.array() < high.array()).all())
            throw CLI::ValidationError("--crop", "the box is empty: each of xmin, ymin, zmin must be below its max");
        config.crop = Eigen::AlignedBox3f(low - offset, high - offset);
    }
    if (options.floor == "auto") config.floor = FloorMode::fitted;
    if (!options.floor_z.empty()) {
        config.floor = FloorMode::known;
        config.floor_z = options.floor_z.front();
    }
    try {
        validate_scan_frame_config(config);
    } catch (const std::invalid_argument& error) {
        throw CLI::ValidationError("input frame", error.what());
    }
    return config;
}

Eigen::Isometry3f viewpoint_pose(const PointCloud& scan) {
    return Eigen::Isometry3f(Eigen::Translation3f(scan.viewpoint.origin.cast<float>()));
}

PreparedScan prepare_input(const InputOptions& options, const PointCloud& scan, const Eigen::Isometry3f& sensor_pose,
                           const std::string& pose_source) {
    const ScanFrameConfig config = scan_frame_config(options, scan.origin_offset);
    try {
        return prepare_scan(scan.points, sensor_pose, config);
    } catch (const std::invalid_argument& error) {
        // The options were checked: what is left is the sensor pose.
        throw IoError(pose_source, error.what());
    }
}

namespace {

const char* floor_mode_name(FloorMode mode) {
    switch (mode) {
        case FloorMode::assumed: return "assumed";
        case FloorMode::known: return "known";
        case FloorMode::fitted: return "auto";
    }
    return "assumed";
}

}  // namespace

json input_options_json(const InputOptions& options) {
    json given = json::object();
    if (options.frame == CloudFrame::camera) given["frame"] = "camera";
    if (options.up != "z") given["up"] = options.up;
    if (options.min_range > 0.0f) given["min_range_m"] = options.min_range;
    if (!options.crop.empty()) given["crop"] = options.crop;
    if (!options.floor.empty()) given["floor"] = options.floor;
    if (!options.floor_z.empty()) given["floor_z_m"] = options.floor_z.front();
    return given.empty() ? json(nullptr) : given;
}

std::string input_fingerprint(const std::string& fingerprint, const InputOptions& options) {
    const json given = input_options_json(options);
    if (given.is_null()) return fingerprint;
    const std::string text = fingerprint + "/" + given.dump();
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016" PRIx64, fnv1a_64(std::as_bytes(std::span(text.data(), text.size()))));
    return hex;
}

json prepared_scan_json(const PreparedScan& p) {
    const FloorFit& f = p.floor;
    json floor = {{"mode", floor_mode_name(f.mode)}, {"found", f.found}};
    if (f.found) {
        floor["height_m"] = f.height;
        floor["tilt_deg"] = f.tilt_deg;
        floor["sensor_height_m"] = f.sensor_height;
        floor["plane"] = {f.plane[0], f.plane[1], f.plane[2], f.plane[3]};
    }
    if (f.mode == FloorMode::fitted) {
        floor["inliers"] = f.inliers;
        floor["planes_found"] = f.planes_found;
    }
    return {{"floor", std::move(floor)},
            {"points_kept", p.kept},
            {"non_finite", p.non_finite},
            {"within_min_range", p.within_min_range},
            {"outside_crop", p.outside_crop},
            {"duplicates_collapsed", p.duplicates},
            {"input_to_world", matrix_json(p.input_to_world.matrix())}};
}

std::string prepared_scan_summary(const PreparedScan& p) {
    const FloorFit& f = p.floor;
    char text[384];
    if (f.mode == FloorMode::assumed)
        std::snprintf(text, sizeof text, "floor assumed at z = 0");
    else if (!f.found)
        std::snprintf(text, sizeof text, "no floor found (%zu near-horizontal planes), assumed at z = 0", f.planes_found);
    else if (f.mode == FloorMode::known)
        std::snprintf(text, sizeof text, "floor given at z = %.3f m", static_cast<double>(f.height));
    else
        std::snprintf(text, sizeof text, "floor at z = %.3f m, tilted %.2f deg, sensor %.3f m above it (%zu inliers)",
                      static_cast<double>(f.height), static_cast<double>(f.tilt_deg), static_cast<double>(f.sensor_height),
                      f.inliers);
    std::string line = text;
    std::snprintf(text, sizeof text, "; %zu points kept (%zu not finite, %zu within --min-range, %zu outside --crop, %zu duplicates collapsed)",
                  p.kept, p.non_finite, p.within_min_range, p.outside_crop, p.duplicates);
    return line + text;
}

std::vector<std::string> floor_warnings(const PreparedScan& prepared) {
    std::vector<std::string> warnings;
    if (prepared.floor.mode == FloorMode::fitted && !prepared.floor.found)
        warnings.push_back("--floor auto found no floor (no large near-horizontal plane below the sensor): the floor "
                           "is assumed at z = 0");
    std::vector<float> heights;
    for (Eigen::Index i = 0; i < prepared.points.cols(); ++i)
        if (prepared.points.col(i).allFinite()) heights.push_back(prepared.points(2, i));
    constexpr std::size_t kEnoughPoints = 1000;
    constexpr float kFloorBand = 0.3f;
    if (heights.size() >= kEnoughPoints) {
        const auto low = heights.begin() + static_cast<std::ptrdiff_t>(heights.size() / 100);
        std::nth_element(heights.begin(), low, heights.end());
        if (std::abs(*low) > kFloorBand) {
            char text[256];
            std::snprintf(text, sizeof text,
                          "the lowest points lie at z = %.2f m (1st percentile), not near z = 0: the detector expects "
                          "a z-up world frame with the floor at z = 0 (see --floor auto, --floor-z, --up and --frame)",
                          static_cast<double>(*low));
            warnings.push_back(text);
        }
    }
    return warnings;
}

}  // namespace vpod::cli
