#pragma once
// Checked reads of JSON values from files made elsewhere (results lines, ground truth): each
// failure names the value's JSON pointer, and no value reaches an unchecked conversion
// (nlohmann casts a float or an out-of-range integer to an integer type unchecked, which is
// undefined behaviour).

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace vpod::cli {

/// The reader's position, for messages: "/clusters/3/candidates/0".
struct Reader {
    using json = nlohmann::json;
    std::string where;

    [[noreturn]] void fail(const std::string& problem) const {
        throw std::invalid_argument((where.empty() ? "/" : where) + ": " + problem);
    }

    Reader at(const std::string& key) const { return {where + "/" + key}; }
    Reader at(std::size_t index) const { return {where + "/" + std::to_string(index)}; }

    const json& get(const json& parent, const std::string& key) const {
        if (!parent.is_object() || !parent.contains(key)) fail("missing \"" + key + "\"");
        return parent[key];
    }
    const json& get(const json& parent, std::size_t index) const {
        if (!parent.is_array() || index >= parent.size()) fail("missing element " + std::to_string(index));
        return parent[index];
    }
    template <class T>
    T value(const json& v) const {
        // nlohmann casts a float or an out-of-range integer to an integer type unchecked (UB).
        if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
            if (v.is_number_unsigned() && std::in_range<T>(v.get<std::uint64_t>())) return static_cast<T>(v.get<std::uint64_t>());
            if (v.is_number_integer() && !v.is_number_unsigned() && std::in_range<T>(v.get<std::int64_t>()))
                return static_cast<T>(v.get<std::int64_t>());
            if (v.is_number()) fail("not a whole number in range");
        }
        try {
            return v.get<T>();
        } catch (const json::exception&) {
            fail("wrong type (" + std::string(v.type_name()) + ")");
        }
    }
    double finite(const json& v) const {
        if (!v.is_number()) fail("not a number");
        const double d = v.get<double>();
        if (!std::isfinite(d)) fail("not finite");
        return d;
    }
    /// A finite number a float holds (a larger double converted to float is undefined behaviour).
    float single(const json& v) const {
        const double d = finite(v);
        if (std::abs(d) > std::numeric_limits<float>::max()) fail("out of a float's range");
        return static_cast<float>(d);
    }
    double fraction(const json& v) const {
        const double d = finite(v);
        if (d < 0 || d > 1) fail("not in [0, 1]");
        return d;
    }
    float distance(const json& v) const {
        const double d = finite(v);
        if (d < 0 || d > std::numeric_limits<float>::max()) fail("not a distance >= 0");
        return static_cast<float>(d);
    }
    const json& array(const json& v) const {
        if (!v.is_array()) fail("not an array");
        return v;
    }
};

}  // namespace vpod::cli
