#include "vpod/scanner/sensor_profiles.hpp"

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace vpod::scanner {
namespace {

// A laser of the UTM-30LX's class turned continuously about the vertical, 1 deg x 1 deg, as
// the 360 deg room scans users bring (2-5 cm between points at 1-3 m, ten times sparser than
// the pan-tilt sweep). It stands 1.27 m up, as those scans do. Elevations run from -60 deg,
// below which a robot's own base hides the floor (it starts 0.73 m out), to +45 deg, enough
// for the top of a 2.5 m wall 1.2 m away. Noise as the pan-tilt laser's, but the jitter of a
// spinning head's encoder (0.05 deg) instead of a servo's.
SensorModel sparse_360() {
    SensorModel s;
    s.position.z() = 1.27f;
    s.projection = Projection::spherical;
    s.fov_deg = 360;
    s.step_deg = 1;
    s.tilt_min_deg = -60;
    s.tilt_max_deg = 45;
    s.tilt_step_deg = 1;
    s.angular_jitter_deg = 0.05f;
    return s;
}

// A Kinect (v1) depth image: 640 x 480 pixels over 57 x 43 deg, depth 0.5-4.5 m. Depth noise
// sigma_z = 1.4e-3 z^2 m (Khoshelham and Elberink 2012: 1.4 cm at 3 m, about 3 cm at 4.5 m),
// and depth quantised in disparity steps of 1/8 pixel (focal length 580 px, baseline 7.5 cm:
// 1 / z in steps of 0.125 / (580 * 0.075) = 2.87e-3 /m, 2.6 mm at 1 m, 5.8 cm at 4.5 m). The
// projected pattern is lost on surfaces met beyond 70 deg of incidence and on dark or shiny
// spots (3 % of the pixels, at random). Structured light leaves depth edges as holes, not
// mixed pixels, and the pixels do not jitter. It stands 1.35 m up, pitched 20 deg down, as a
// robot's head camera looking at furniture 1.5-4 m ahead (the floor enters the image 1.5 m out).
SensorModel kinect() {
    SensorModel s;
    s.position.z() = 1.35f;
    s.projection = Projection::pinhole;
    s.hfov_deg = 57;
    s.vfov_deg = 43;
    s.columns = 640;
    s.rows = 480;
    s.pitch_deg = -20;
    s.min_range = 0.5f;
    s.max_range = 4.5f;
    s.range_noise_sigma = 0;
    s.range_noise_quadratic = 1.4e-3f;
    s.inverse_range_step = 2.87e-3f;
    s.angular_jitter_deg = 0;
    s.beam_divergence_deg = 0;
    s.mixed_pixel_probability = 0;
    s.dropout_probability = 0.03f;
    s.max_incidence_deg = 70;
    return s;
}

}  // namespace

std::span<const SensorProfile> sensor_profiles() {
    static const std::vector<SensorProfile> profiles{
        {"ptu-hokuyo",
         "Hokuyo UTM-30LX nodding on a pan-tilt unit, 1.5 m up (the paper's): 270 x 80 deg in 0.25 x 0.5 deg, "
         "174,041 rays, 1 cm range noise",
         SensorModel{}},
        {"sparse-360",
         "laser spinning about the vertical, 1.27 m up (real room scans): 360 x 105 deg in 1 x 1 deg, 38,160 rays, "
         "1 cm range noise",
         sparse_360()},
        {"kinect",
         "Kinect-like depth camera, 1.35 m up, pitched 20 deg down: 57 x 43 deg, 640 x 480 = 307,200 rays, "
         "depth 0.5-4.5 m, noise 1.4e-3 z^2 m, disparity steps, dropouts beyond 70 deg incidence and 3 % at random",
         kinect()},
    };
    return profiles;
}

const SensorProfile* find_sensor_profile(std::string_view name) {
    const std::span<const SensorProfile> profiles = sensor_profiles();
    const auto found =
        std::find_if(profiles.begin(), profiles.end(), [&](const SensorProfile& p) { return p.name == name; });
    return found == profiles.end() ? nullptr : &*found;
}

SensorModel sensor_profile(std::string_view name) {
    const SensorProfile* profile = find_sensor_profile(name);
    if (profile == nullptr)
        throw std::invalid_argument("unknown sensor profile '" + std::string(name) +
                                    "' (one of: " + sensor_profile_names() + ")");
    return profile->sensor;
}

std::string sensor_profile_names() {
    std::string names;
    for (const SensorProfile& profile : sensor_profiles()) names += (names.empty() ? "" : ", ") + std::string(profile.name);
    return names;
}

}  // namespace vpod::scanner
