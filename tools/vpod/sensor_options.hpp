#pragma once
// --sensor NAME|FILE and --sensor-height H, shared by the commands that scan (scan, synth office,
// acquire, eval of scene files, db build --default): they replace the sensor a scene (or the
// acquisition set-up) gives with a profile (sensor_profiles.hpp) or a sensor file, keeping
// where it stands and looks.

#include "vpod/scanner/scanner.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>

namespace vpod::cli {

/// What the command line chose; nothing chosen keeps the base sensor as it is.
struct SensorChoice {
    std::string sensor;           ///< a profile name or a sensor file (JSON); empty: none
    std::optional<float> height;  ///< metres above the floor; none: the profile's (or base's)

    bool chosen() const { return !sensor.empty() || height.has_value(); }
};

/// The heights --sensor-height accepts, metres.
inline constexpr float kMinSensorHeight = 0.05f;
inline constexpr float kMaxSensorHeight = 10.0f;

/// Adds --sensor and --sensor-height to `command`. `--sensor help` lists the profiles and exits
/// 0; a value that is neither a profile nor a readable file, or a height that is not a finite
/// number in [kMinSensorHeight, kMaxSensorHeight], is a usage error (exit status 1).
void add_sensor_options(CLI::App& command, SensorChoice& choice);

/// The sensor to scan with, for a scene (or set-up) whose sensor is `base`. With a profile or a
/// file: its model, standing at base's x and y, heading base's yaw_deg and seeded with base's
/// seed, at --sensor-height or else the profile's (the file's "profile"'s) default height. With
/// only --sensor-height: base at that height. With neither: base. Throws IoError or
/// std::invalid_argument naming the sensor file for a bad file (exit status 2).
scanner::SensorModel chosen_sensor(const SensorChoice& choice, const scanner::SensorModel& base);

/// The sensor `vpod acquire` and `db build --default` acquire with: the choice over the default
/// laser seeded with `seed`, adapted by scanner::acquisition_sensor.
scanner::SensorModel chosen_acquisition_sensor(const SensorChoice& choice, std::uint64_t seed);

/// The profile of chosen_acquisition_sensor: the one --sensor names, the default profile
/// (ptu-hokuyo) without --sensor, "" for a sensor file. A database records it beside its
/// acquisition sensor.
std::string chosen_profile(const SensorChoice& choice);

/// What a database records of its acquisition sensor (ModelDatabase::acquisition_sensor, as
/// JSON text): {"sensor": sensor_to_json's object, "profile": its name when it came from one}.
nlohmann::json sensor_record(const nlohmann::json& sensor, const std::string& profile);

/// A database's acquisition_sensor as JSON: the text parsed, or the text itself as a string
/// when it is not JSON (a file written by another program).
nlohmann::json recorded_sensor(const std::string& acquisition_sensor);

/// When scans made with `choice` differ from the sensor a database acquired its models with
/// (`database_sensor`: ModelDatabase::acquisition_sensor) by profile or by 5 cm or more of
/// height, a warning that says so and how to build a database for the scans' sensor; else
/// empty, as it is when nothing is chosen or the record names no sensor (an older database).
std::string sensor_mismatch(const SensorChoice& choice, const std::string& database_sensor);

/// The choice as a run records it (null when nothing is chosen): {"sensor": the chosen model's
/// keys, pose aside (null with only --sensor-height: the scene's), "height_m": the height}.
nlohmann::json sensor_choice_json(const SensorChoice& choice);

}  // namespace vpod::cli
