#pragma once
// Preparing a scan from a real sensor for the detector, whose world frame is z up with the floor
// at z = 0 (paper IV-B). In order:
//   1. drop the columns that are not finite, that lie within min_range of the sensor (the robot's
//      own returns around the scanner axis), or outside the crop box (both in the input's frame);
//   2. collapse exact duplicate points (room scans store every point twice) to their first copy;
//   3. map the input into a z-up base frame: the camera axes (z forward, y down) and the sensor
//      pose for a camera-frame cloud, the up-axis rotation for a world-frame one;
//   4. put the floor at z = 0: assumed there (today's behaviour), at a known height, or fitted
//      (seeded RANSAC) and the scan levelled and shifted onto it.
// Dropped and collapsed columns become NaN rather than being removed, so that column i of the
// prepared points is still column i of the input: detections index the input cloud.

#include "vpod/engine/detector.hpp"
#include "vpod/kernels/types.hpp"

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace vpod {

/// The input axis that points up (away from the floor).
enum class UpAxis { x, y, z, neg_x, neg_y, neg_z };

/// "x", "y", "z", "-x", "-y", "-z"; nullopt for anything else.
std::optional<UpAxis> parse_up_axis(std::string_view text);

/// A proper rotation taking `up` to +z (z up is the identity; x up turns about y, y up about x).
Eigen::Matrix3f up_axis_rotation(UpAxis up);

enum class FloorMode {
    assumed,  ///< the floor is at z = 0 already: no change (vpod's own scans, `vpod acquire`)
    known,    ///< the floor is the plane z = floor_z of the base frame: shifted down by it
    fitted,   ///< the floor plane is fitted and the scan levelled onto it
};

/// The floor fit. The floor is taken to be the lowest large near-horizontal plane, not the
/// largest one: a table top or a bed seen from above can hold more points than the floor around
/// it, and nothing real lies below a floor. Planes are found one after another by RANSAC
/// (fit_ground_plane), each on the points the planes before it left; one that holds fewer than
/// twice the points lying 1 to 3 distance_threshold from it is a horizontal slice through walls,
/// not a surface, and is passed over (planes_found counts surfaces); a plane is large when it
/// holds at least min_plane_fraction of the largest plane's points (and min_plane_points);
/// planes lying more than kFloorAboveSensor above the sensor are ceilings, not floors; planes
/// are compared by the height of their points' centroid along the first plane's normal. The
/// chosen plane is then refitted (three rounds) on every point within distance_threshold of it,
/// by least squares weighted by 1 / range^4: a depth camera's noise grows with range squared,
/// and PCL's office1.pcd shows its floor bent beyond 4.5 m.
struct FloorFitConfig {
    /// Metres. 3 cm holds a Kinect's depth noise on a floor 3 m away (about 1.5 cm sigma).
    float distance_threshold = 0.03f;
    std::uint32_t iterations = 300;  ///< RANSAC candidates per plane
    float max_tilt_deg = 15.0f;      ///< planes tilted further from the up axis are not floors
    /// RANSAC runs on an evenly strided subset of at most this many points; the reported inliers
    /// and the final plane use every point.
    std::size_t sample_points = 30000;
    std::size_t max_planes = 4;
    float min_plane_fraction = 0.1f;
    std::size_t min_plane_points = 100;  ///< in the subset
    std::uint64_t seed = 1;
};

/// A plane more than this far above the sensor (metres) is not its floor.
inline constexpr float kFloorAboveSensor = 0.1f;

struct ScanFrameConfig {
    CloudFrame frame = CloudFrame::world;
    /// The world-frame input's up axis; a camera frame's is its -y (refused otherwise).
    UpAxis up = UpAxis::z;
    /// Points closer than this to the sensor are dropped (metres; 0: none).
    float min_range = 0.0f;
    /// Only points inside this box (input frame, bounds included) are kept.
    std::optional<Eigen::AlignedBox3f> crop;
    FloorMode floor = FloorMode::assumed;
    float floor_z = 0.0f;  ///< FloorMode::known: the floor's z in the base frame
    FloorFitConfig fit;
    bool collapse_duplicates = true;
};

/// Throws std::invalid_argument naming the first bad value (NaN or negative min_range, an empty
/// or non-finite crop box, a non-finite floor_z, an up axis with a camera frame, bad fit values).
void validate_scan_frame_config(const ScanFrameConfig& config);

struct FloorFit {
    FloorMode mode = FloorMode::assumed;
    /// FloorMode::fitted: whether a floor was found (when not, the scan is left as for
    /// FloorMode::assumed). Always true for the other modes.
    bool found = false;
    /// a x + b y + c z + d = 0 in the base frame, unit normal pointing up (c > 0).
    Eigen::Vector4f plane = Eigen::Vector4f(0.0f, 0.0f, 1.0f, 0.0f);
    float height = 0.0f;         ///< the floor's z at the base frame's x = y = 0
    float tilt_deg = 0.0f;       ///< between the floor's normal and the base frame's z
    float sensor_height = 0.0f;  ///< of the sensor above the floor
    std::size_t inliers = 0;     ///< kept points within distance_threshold of the floor (fitted)
    std::size_t planes_found = 0;  ///< near-horizontal surfaces found (fitted)
};

struct PreparedScan {
    /// The input's columns in the world frame (z up, floor at z = 0); dropped ones NaN.
    Points points;
    /// Maps input coordinates to the world frame.
    Eigen::Isometry3f input_to_world = Eigen::Isometry3f::Identity();
    /// The sensor in the world frame (what Detector::detect takes with CloudFrame::world).
    Eigen::Isometry3f sensor_pose = Eigen::Isometry3f::Identity();
    FloorFit floor;
    std::size_t kept = 0;
    std::size_t non_finite = 0;
    std::size_t within_min_range = 0;
    std::size_t outside_crop = 0;
    std::size_t duplicates = 0;  ///< extra copies collapsed
};

/// Prepares `input` (columns x, y, z) by `config`. `sensor_pose` is as Detector::detect takes
/// it: for CloudFrame::world the sensor's position in the input's frame (its rotation is not
/// used), for CloudFrame::camera the camera's pose in the world. Deterministic (the fit is
/// seeded) on any thread count. Throws std::invalid_argument for a bad config or a sensor pose
/// that is not finite and rigid.
PreparedScan prepare_scan(const Points& input, const Eigen::Isometry3f& sensor_pose, const ScanFrameConfig& config);

}  // namespace vpod
