#pragma once
// The synthetic scanner: by default a Hokuyo UTM-30LX nodding on a pan-tilt unit, ray cast with
// Embree into a world of labelled triangle meshes. It stands in for the paper's real scans
// (section V), so its errors (noise, jitter, mixed pixels, dropouts) are modelled on that laser;
// other projections model a spinning laser and a depth camera (sensor_profiles.hpp).

#include "vpod/io/mesh.hpp"
#include "vpod/io/point_cloud.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string_view>

namespace vpod::scanner {

/// How a sweep lays out its rays.
enum class Projection : std::uint8_t {
    /// A 2D laser line nodded by a pan-tilt unit: each scan line is the horizontal line (azimuth
    /// about the heading) pitched about the sensor's y axis by its tilt. Negative tilt looks down
    /// in front of the sensor (and up behind it, beyond +-90 deg azimuth); every line passes
    /// through +-90 deg azimuth, so wide lines crowd there.
    nodding,
    /// A laser turned about the vertical (a spinning or panning unit, as room scanners are):
    /// azimuth about z from the heading, elevation (the tilt) above the horizontal. Neighbouring
    /// rays are step_deg apart in azimuth (times cos elevation on the sphere) and tilt_step_deg
    /// in elevation everywhere.
    spherical,
    /// A depth camera: pixel centres of a columns x rows image plane spanning hfov_deg x vfov_deg
    /// (edge to edge) about the optical axis, which is the heading pitched by pitch_deg.
    pinhole,
};

/// "nodding", "spherical", "pinhole": the scene file's `projection`.
std::string_view projection_name(Projection projection);
std::optional<Projection> parse_projection(std::string_view name);

/// The sensor. Angles in degrees, lengths in metres, world frame z up.
///
/// Ray grid of the lasers (nodding, spherical): azimuth runs -fov/2 .. +fov/2 in steps of
/// step_deg about the heading (yaw_deg, counter-clockwise from +x), tilt runs tilt_min ..
/// tilt_max in steps of tilt_step_deg; both ends are included while they fit, except that a
/// full 360 deg line leaves out its last azimuth, the first one again (defaults: 1081 x 161 =
/// 174,041 rays). A pinhole camera casts one ray per pixel, row by row from the top, each row
/// from the left. Defaults: today's laser, a Hokuyo UTM-30LX nodding on a pan-tilt unit 1.5 m up.
///
/// The measured value m is the range along the ray for the lasers and the depth along the
/// optical axis for a pinhole camera (structured-light and time-of-flight cameras report depth);
/// noise, quantisation and the min_range .. max_range gate apply to it, and the point moves
/// along its ray.
struct SensorModel {
    Eigen::Vector3f position{0, 0, 1.5f};
    float yaw_deg = 0;
    Projection projection = Projection::nodding;
    /// The lasers' ray grid.
    float fov_deg = 270, step_deg = 0.25f;
    float tilt_min_deg = -60, tilt_max_deg = 20, tilt_step_deg = 0.5f;
    /// The pinhole camera's image (defaults: a Kinect's depth image) and its pitch (up
    /// positive: -20 looks 20 deg below the horizontal).
    float hfov_deg = 57, vfov_deg = 43;
    std::uint32_t columns = 640, rows = 480;
    float pitch_deg = 0;
    float min_range = 0.1f, max_range = 30;
    /// Gaussian error of the measured value, sigma = range_noise_sigma + range_noise_quadratic
    /// * m^2 (the UTM-30LX's datasheet gives +-30 mm to 10 m; a Kinect's depth error grows with
    /// depth squared, Khoshelham and Elberink 2012).
    float range_noise_sigma = 0.01f;
    float range_noise_quadratic = 0;
    /// When > 0, 1 / m is rounded to a multiple of this step (1/m) after the noise: a
    /// structured-light camera measures disparity, proportional to 1 / depth, in fixed sub-pixel
    /// steps, so its depth resolution is inverse_range_step * m^2.
    float inverse_range_step = 0;
    /// Gaussian error of each ray's azimuth and tilt: encoder and servo play of the unit (a
    /// pinhole camera's image-plane offsets at unit focal length).
    float angular_jitter_deg = 0.02f;
    /// Full cone angle of the beam. A second ray, offset at random within this cone, probes
    /// for a depth edge inside the beam's footprint.
    float beam_divergence_deg = 0.25f;
    /// When the probe's range differs from the main ray's by more than mixed_pixel_min_gap,
    /// the return is, with this probability, a mixed pixel: a range drawn uniformly between
    /// the two surfaces, as a phase-shift or pulse laser averages the two echoes.
    float mixed_pixel_probability = 0.5f;
    float mixed_pixel_min_gap = 0.05f;
    /// Returns lost at random (dark or specular spots), independent of the geometry.
    float dropout_probability = 0.01f;
    /// Returns lost because the beam meets the surface too obliquely (angle between the ray
    /// and the surface normal above this); 90 keeps every grazing return.
    float max_incidence_deg = 85;
    /// Every random draw is a hash of (seed, ray index, draw): the same seed gives the same
    /// cloud, bit for bit, on any number of threads.
    std::uint64_t seed = 1;
};

/// Largest |x|, |y| or |z| (metres) of the sensor position and of mesh vertices. Embree aborts
/// on a ray from beyond ~1.8e18 m, and float geometry is far too coarse long before (a ulp is
/// 6 cm at 1e6 m), so positions are refused well inside both.
inline constexpr float max_scan_coordinate = 1e6f;

/// Throws std::invalid_argument naming the field ("step_deg must be > 0") when a value is not
/// finite, out of range (the position beyond max_scan_coordinate), or the sweep would exceed 20
/// million rays. Every field is checked, whether or not the projection uses it.
void validate(const SensorModel& sensor);

/// One object of the world. The mesh is already in the world frame; label 0 means background.
struct LabeledMesh {
    TriangleMesh mesh;
    std::uint32_t label;
};

struct Scan;

/// The first surface along a ray.
struct RayHit {
    float range;          ///< metres from the ray origin
    std::uint32_t label;  ///< the hit mesh's label (0 for the floor)
};

/// The Embree scene of a world, built once and scanned many times. Const members are safe to
/// call from any number of threads at once. The meshes are copied: the spans need not outlive
/// the world. Move-only.
class ScanWorld {
public:
    /// with_floor adds the plane z = 0 (a square 2 km wide) with label 0. Throws
    /// std::invalid_argument for a non-finite vertex, one beyond max_scan_coordinate, or a
    /// triangle index outside its mesh; meshes without triangles are allowed and never hit.
    explicit ScanWorld(std::span<const LabeledMesh> objects, bool with_floor = true);
    ~ScanWorld();
    ScanWorld(ScanWorld&&) noexcept;
    ScanWorld& operator=(ScanWorld&&) noexcept;

    /// The exact first hit of one ray (no noise) between min_range and max_range, or nothing.
    /// The direction need not be unit length. Throws std::invalid_argument for a zero or
    /// non-finite direction or origin, or an origin beyond max_scan_coordinate.
    std::optional<RayHit> first_hit(const Eigen::Vector3f& origin,
                                    const Eigen::Vector3f& direction, float min_range = 0,
                                    float max_range = 1e30f) const;

    std::size_t triangle_count() const noexcept;

private:
    struct Impl;
    friend Scan scan(const ScanWorld& world, const SensorModel& sensor);
    std::unique_ptr<Impl> impl_;
};

struct Scan {
    /// x y z + label, unorganized, in ray order (tilt line by line, azimuth within a line; a
    /// camera's rows from the top, each from the left);
    /// viewpoint = sensor_viewpoint(sensor). Rays without a return are dropped.
    PointCloud cloud;
    std::map<std::uint32_t, std::size_t> points_per_label;  ///< only labels with points
    std::size_t rays_cast = 0;  ///< beams of the sweep (the edge probes are not counted)
};

/// One full sweep, parallel over scan lines (image rows) with oneTBB (honours
/// tbb::global_control). A mixed pixel takes the label of the surface nearer its range.
/// Throws std::invalid_argument as validate() does.
Scan scan(const ScanWorld& world, const SensorModel& sensor);

/// Rays of one sweep: columns x lines of the grid (pinhole: columns x rows).
std::size_t ray_count(const SensorModel& sensor);

/// How far apart neighbouring returns lie on a surface facing the sensor at `range_m`: the
/// geometric mean of the ray grid's two angular steps (pinhole: of a pixel's two angles) times
/// the range.
float sample_spacing_m(const SensorModel& sensor, float range_m);

/// The PCD VIEWPOINT of the sensor: its position, and its heading as a rotation about z, then
/// (pinhole) its pitch about the sensor's y axis, so that the orientation maps +x to the optical
/// axis.
Viewpoint sensor_viewpoint(const SensorModel& sensor);

}  // namespace vpod::scanner
