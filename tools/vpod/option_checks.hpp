#pragma once
// Validators for numeric options that CLI11's own checks let through: CLI::PositiveNumber and
// CLI::Range pass NaN (every comparison with it is false) and infinity, and CLI11 reads "-1"
// or 2^64 into an unsigned option as 2^64 - 1 (strtoull's wrap-around and clamp). A refused
// value is a usage error (exit status 1) whose message names the option.

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <map>
#include <string>

namespace vpod::cli {

/// `text` read as a double, a leading '+' allowed (std::from_chars takes none); `whole` is
/// whether the number is all of the text.
struct ReadNumber {
    double value = 0;
    std::errc error{};
    bool whole = false;
};
inline ReadNumber read_number(const std::string& text) {
    ReadNumber number;
    const char* end = text.data() + text.size();
    const auto [stop, error] = std::from_chars(text.data() + (text.starts_with('+') ? 1 : 0), end, number.value);
    number.error = error;
    number.whole = stop == end;
    return number;
}

/// A number that is neither NaN nor infinite, nor beyond float's range (which would make the
/// float options infinite).
inline const CLI::Validator kFinite(
    [](std::string& text) -> std::string {
        const auto [value, error, whole] = read_number(text);
        if (error == std::errc::result_out_of_range ||
            (error == std::errc() && std::abs(value) > std::numeric_limits<float>::max()))
            return "value " + text + " is out of range";
        if (error == std::errc() && whole && !std::isfinite(value)) return "value " + text + " is not finite";
        return {};  // not a number at all: CLI11's conversion says so
    },
    "FINITE", "finite");

/// A limit: a number >= 0, or inf for none (CLI::NonNegativeNumber refuses inf); NaN refused.
inline const CLI::Validator kLimit(
    [](std::string& text) -> std::string {
        const auto [value, error, whole] = read_number(text);
        if (error == std::errc() && whole && !(value >= 0)) return "value " + text + " must be >= 0 (inf: no limit)";
        return {};  // not a number at all: CLI11's conversion says so
    },
    "LIMIT", "a limit >= 0 or inf");

/// A whole number in decimal digits that fits T: no sign, exponent or wrap-around.
template <class T>
CLI::Validator whole_number() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            T value{};
            const char* end = text.data() + text.size();
            const auto [stop, error] = std::from_chars(text.data(), end, value);
            if (text.empty() || text[0] < '0' || text[0] > '9' || error != std::errc() || stop != end)
                return "value " + text + " is not a whole number from 0 to " + std::to_string(std::numeric_limits<T>::max());
            return {};
        },
        "UINT", "whole number");
}

/// An enum option's transformer: each value under the name the library gives it (`name_of`), so
/// the CLI spells no name a second time, and the help lists those names.
template <class Enum, class NameOf>
CLI::CheckedTransformer choices(std::initializer_list<Enum> values, NameOf name_of) {
    std::map<std::string, Enum> named;
    std::string listed;
    for (const Enum value : values) {
        named.emplace(name_of(value), value);
        listed += (listed.empty() ? "" : "|") + std::string(name_of(value));
    }
    CLI::CheckedTransformer transformer(named);
    transformer.description(listed);
    return transformer;
}

}  // namespace vpod::cli
