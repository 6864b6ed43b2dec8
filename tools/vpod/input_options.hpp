#pragma once
// The options that bring a real scan into the detector's world frame (z up, floor at z = 0):
// --up, --min-range, --crop, --floor auto, --floor-z, and --frame where the command has it;
// shared by `vpod detect`, `vpod segment` and `vpod eval` (engine/scan_frame.hpp does the work).

#include "vpod/engine/scan_frame.hpp"
#include "vpod/io/point_cloud.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace vpod::cli {

struct InputOptions {
    CloudFrame frame = CloudFrame::world;
    std::string up = "z";
    float min_range = 0.0f;
    std::vector<float> crop;  ///< xmin ymin zmin xmax ymax zmax, the file's coordinates
    std::string floor;        ///< "" or "auto"
    std::vector<float> floor_z;  ///< empty or one height
};

/// Adds the options to `command` (grouped in its help); `with_frame` adds --frame world|camera.
void add_input_options(CLI::App& command, InputOptions& options, bool with_frame);

/// The configuration for a cloud read with `origin_offset` (PointCloud::origin_offset: the crop
/// box is given in the file's coordinates). Throws CLI::ValidationError naming the option.
ScanFrameConfig scan_frame_config(const InputOptions& options, const Eigen::Vector3d& origin_offset);

/// The sensor pose of `scan` as prepare_scan takes it: the VIEWPOINT's position. Its rotation is
/// not used: a world-frame cloud needs only the position, and PCL writes a 180 degree turn about
/// x into the VIEWPOINT of camera-frame clouds from its OpenNI grabber (for its viewer, identity
/// in others), which is not how the camera stood; a camera-frame cloud is taken level (its y
/// axis down) and --floor auto measures the actual roll and pitch.
Eigen::Isometry3f viewpoint_pose(const PointCloud& scan);

/// prepare_scan with the options' configuration; a bad sensor pose is reported against
/// `pose_source` (the scan's file or --sensor-pose).
PreparedScan prepare_input(const InputOptions& options, const PointCloud& scan, const Eigen::Isometry3f& sensor_pose,
                           const std::string& pose_source);

/// The "input" block of detect's and segment's JSON: the floor (mode, found, height, tilt,
/// sensor height, inliers, plane), the points dropped and collapsed, and input_to_world.
nlohmann::json prepared_scan_json(const PreparedScan& prepared);

/// The options as given, for `vpod eval`'s config.json; null when every one is at its default
/// (the scans are used as they are).
nlohmann::json input_options_json(const InputOptions& options);

/// `fingerprint` (evaluation_fingerprint) for a run with these input options: the same when
/// they are all defaults, else a hash of both, so that --resume and merge never mix scans
/// prepared otherwise.
std::string input_fingerprint(const std::string& fingerprint, const InputOptions& options);

/// One line for the printed summary: the floor and the points dropped.
std::string prepared_scan_summary(const PreparedScan& prepared);

/// A warning when --floor auto found no floor, and when the lowest points of the prepared scan
/// are not near z = 0 (a scan in another frame); empty when neither.
std::vector<std::string> floor_warnings(const PreparedScan& prepared);

}  // namespace vpod::cli
