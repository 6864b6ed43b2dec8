#include "sensor_options.hpp"

#include "option_checks.hpp"

#include "vpod/scanner/acquire.hpp"
#include "vpod/scanner/scene.hpp"
#include "vpod/scanner/sensor_profiles.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <system_error>

namespace vpod::cli {
namespace {

constexpr const char* kHelp = "help";

void print_profiles() {
    for (const scanner::SensorProfile& profile : scanner::sensor_profiles())
        std::cout << profile.name << ": " << profile.description << "\n";
    std::cout << "Or a JSON file of a scene's sensor keys (README, Scenes) without position, yaw_deg and seed, "
                 "e.g. {\"profile\": \"kinect\", \"max_range\": 3.5}\n";
}

/// The sensor the name or file describes, at its own default height.
scanner::SensorModel named_sensor(const std::string& sensor) {
    if (const scanner::SensorProfile* profile = scanner::find_sensor_profile(sensor)) return profile->sensor;
    return scanner::load_sensor_file(sensor);
}

}  // namespace

void add_sensor_options(CLI::App& command, SensorChoice& choice) {
    const CLI::Validator profile_or_file(
        [](std::string& text) -> std::string {
            if (text == kHelp || scanner::find_sensor_profile(text) != nullptr) return {};
            std::error_code error;
            if (std::filesystem::is_regular_file(text, error)) return {};
            return "'" + text + "' is neither a sensor profile (" + scanner::sensor_profile_names() +
                   ", or help) nor a file";
        },
        "PROFILE|FILE", "profile or file");
    command
        .add_option("--sensor", choice.sensor,
                    "Scan with this sensor: a profile (" + scanner::sensor_profile_names() +
                        "; `--sensor help` describes them) or a JSON file of sensor keys. It replaces the scene's "
                        "sensor, keeping its x, y, yaw_deg and seed; the height is --sensor-height or the profile's")
        ->check(profile_or_file)
        ->each([](const std::string& value) {
            if (value != kHelp) return;
            print_profiles();
            throw CLI::Success();
        });
    command
        .add_option("--sensor-height", choice.height,
                    "Sensor height above the floor in metres (default: the profile's; without --sensor, the scene's "
                    "sensor at this height)")
        ->check(kFinite)
        ->check(CLI::Range(kMinSensorHeight, kMaxSensorHeight));
}

scanner::SensorModel chosen_acquisition_sensor(const SensorChoice& choice, std::uint64_t seed) {
    scanner::SensorModel base;
    base.seed = seed;
    return scanner::acquisition_sensor(chosen_sensor(choice, base));
}

std::string chosen_profile(const SensorChoice& choice) {
    if (choice.sensor.empty()) return std::string(scanner::sensor_profiles().front().name);
    return scanner::find_sensor_profile(choice.sensor) != nullptr ? choice.sensor : std::string();
}

scanner::SensorModel chosen_sensor(const SensorChoice& choice, const scanner::SensorModel& base) {
    scanner::SensorModel sensor = base;
    if (!choice.sensor.empty()) {
        sensor = named_sensor(choice.sensor);
        sensor.position.head<2>() = base.position.head<2>();
        sensor.yaw_deg = base.yaw_deg;
        sensor.seed = base.seed;
    }
    if (choice.height) sensor.position.z() = *choice.height;
    scanner::validate(sensor);
    return sensor;
}

nlohmann::json sensor_record(const nlohmann::json& sensor, const std::string& profile) {
    nlohmann::json record{{"sensor", sensor}};
    if (!profile.empty()) record["profile"] = profile;
    return record;
}

nlohmann::json recorded_sensor(const std::string& acquisition_sensor) {
    nlohmann::json sensor = nlohmann::json::parse(acquisition_sensor, nullptr, false);
    return sensor.is_discarded() ? nlohmann::json(acquisition_sensor) : sensor;
}

std::string sensor_mismatch(const SensorChoice& choice, const std::string& database_sensor) {
    constexpr float kHeightTolerance = 0.05f;
    if (!choice.chosen()) return {};
    const nlohmann::json record = recorded_sensor(database_sensor);
    if (!record.is_object() || !record.contains("sensor")) return {};
    const nlohmann::json position = record["sensor"].value("position", nlohmann::json());
    if (!position.is_array() || position.size() != 3 || !position[2].is_number()) return {};
    const float database_height = position[2].get<float>();
    const std::string database_profile = record.value("profile", std::string());
    const float height = chosen_sensor(choice, scanner::SensorModel{}).position.z();
    const std::string profile = chosen_profile(choice);
    const bool other_profile = !profile.empty() && !database_profile.empty() && profile != database_profile;
    if (!other_profile && std::abs(height - database_height) < kHeightTolerance) return {};
    // What --sensor named (a profile or a file), or the default profile with --sensor-height alone.
    const std::string scans_sensor = choice.sensor.empty() ? profile : choice.sensor;
    const auto at = [](float metres) {
        char text[32];
        std::snprintf(text, sizeof text, "%.2f", static_cast<double>(metres));
        return std::string(text);
    };
    return "the scans are made with " + scans_sensor + " at " + at(height) + " m and the database was acquired with " +
           (database_profile.empty() ? std::string("a sensor file's sensor") : database_profile) + " at " +
           at(database_height) + " m: a database acquired with the scans' sensor (vpod db build --default --sensor " +
           scans_sensor + " --sensor-height " + at(height) + ") finds more of their furniture";
}

nlohmann::json sensor_choice_json(const SensorChoice& choice) {
    if (!choice.chosen()) return nullptr;
    nlohmann::json keys = scanner::sensor_to_json(chosen_sensor(choice, scanner::SensorModel{}));
    const nlohmann::json height = keys["position"][2];  // the shortest decimal of the float
    for (const char* pose : {"position", "yaw_deg", "seed"}) keys.erase(pose);
    return {{"sensor", choice.sensor.empty() ? nlohmann::json(nullptr) : keys}, {"height_m", height}};
}

}  // namespace vpod::cli
