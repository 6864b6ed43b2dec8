#pragma once
// JSON input with bounded nesting, shared by every vpod reader of JSON (scene files, ground
// truth, results lines). Deeply nested input is refused before parsing: the parsed value would
// be printed, compared and destroyed recursively, and 100,000 levels overflow the stack.

#include "vpod/io/error.hpp"
#include "vpod/io/input_file.hpp"

#include <cstddef>
#include <filesystem>
#include <new>
#include <string>
#include <string_view>

namespace vpod {

/// Far beyond what any vpod file needs (scene files nest 4 levels).
inline constexpr std::size_t kMaxJsonDepth = 64;

/// Whether arrays and objects in the JSON text nest more than `max_depth` levels (brackets
/// inside strings do not count). Linear, allocates nothing; needs no valid JSON.
bool json_nests_deeper_than(std::string_view text, std::size_t max_depth);

/// Parses JSON text of at most `max_depth` nested levels. Every failure, a number too large
/// for a double ("1e400") and running out of memory included, is an IoError naming `name`.
/// A template on the JSON type (nlohmann::json) so that the io module needs no JSON library.
template <class Json>
Json parse_json_bounded(std::string_view text, const std::filesystem::path& name,
                        std::size_t max_depth = kMaxJsonDepth) {
    if (json_nests_deeper_than(text, max_depth))
        throw IoError(name, "JSON nests deeper than " + std::to_string(max_depth) +
                                " arrays and objects");
    try {
        return Json::parse(text.begin(), text.end());
    } catch (const typename Json::exception& error) {
        throw IoError(name, std::string("not valid JSON: ") + error.what());
    } catch (const std::bad_alloc&) {
        throw IoError(name, "not enough memory to parse its " + std::to_string(text.size()) + " bytes of JSON");
    }
}

/// A whole JSON file, opened as InputFile opens files (a regular file only, never blocking).
template <class Json>
Json read_json_file(const std::filesystem::path& path, std::size_t max_depth = kMaxJsonDepth) {
    const InputFile file(path);
    return parse_json_bounded<Json>(file.text(), path, max_depth);
}

}  // namespace vpod
