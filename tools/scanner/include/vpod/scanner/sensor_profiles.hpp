#pragma once
// Named sensors: the synthetic laser of the paper's setting and the sensors users actually
// have (a sparse spinning room scanner, a Kinect-like depth camera), so that a database can be
// built, and a benchmark run, for each. A profile is a complete SensorModel: in a scene file or
// a sensor file, {"profile": "kinect"} stands for every one of its fields, and the file's other
// keys change some of them.

#include "vpod/scanner/scanner.hpp"

#include <span>
#include <string>
#include <string_view>

namespace vpod::scanner {

struct SensorProfile {
    std::string_view name;
    std::string_view description;  ///< one line: what it models, its rays and its noise
    /// At (0, 0, the profile's default height), heading +x, seed 1.
    SensorModel sensor;
};

/// ptu-hokuyo (SensorModel's defaults, the paper's), sparse-360, kinect, in this order.
std::span<const SensorProfile> sensor_profiles();

/// The profile of that name, or null.
const SensorProfile* find_sensor_profile(std::string_view name);

/// The profile's sensor. Throws std::invalid_argument "unknown sensor profile 'x' (one of: ...)".
SensorModel sensor_profile(std::string_view name);

/// "ptu-hokuyo, sparse-360, kinect": for messages.
std::string sensor_profile_names();

}  // namespace vpod::scanner
