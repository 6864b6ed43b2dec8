// libFuzzer target: any byte string given to the scene reader either parses or throws
// IoError (not JSON, or nested too deep) or std::invalid_argument (a scene error naming the
// file and the JSON pointer).
#include "vpod/io/error.hpp"
#include "vpod/io/json_text.hpp"
#include "vpod/scanner/scene.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    nlohmann::json json;
    try {
        json = vpod::parse_json_bounded<nlohmann::json>({reinterpret_cast<const char*>(data), size}, "fuzz.json");
    } catch (const vpod::IoError&) {
        return 0;
    }
    try {
        const vpod::scanner::Scene scene = vpod::scanner::parse_scene(json, "fuzz.json");
        // What parses must write back to JSON that parses to the same scene.
        if (vpod::scanner::scene_to_json(vpod::scanner::parse_scene(vpod::scanner::scene_to_json(scene), "fuzz.json")) !=
            vpod::scanner::scene_to_json(scene))
            __builtin_trap();
    } catch (const std::invalid_argument&) {
    }
    return 0;
}
