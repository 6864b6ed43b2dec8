#pragma once
// Parametric office furniture for synthetic scans. Every builtin is a union of closed solids
// (boxes, capped cylinders) with outward winding, in real metres, in its object frame:
// footprint centred on the origin in x/y, lowest point at z = 0, front facing +x.

#include "vpod/io/mesh.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vpod::scanner {

/// The ground-truth class an object is scored against; `other` is clutter.
enum class ObjectClass { chair, table, other };

/// "chair", "table", "other".
std::string_view class_name(ObjectClass object_class);

/// Inverse of class_name; nullopt for anything else.
std::optional<ObjectClass> parse_object_class(std::string_view text);

/// One tunable of a builtin type: metres for lengths, 0/1 for switches, counts as whole numbers.
struct ParamSpec {
    std::string name;
    double default_value, min, max;
    std::string description;
};

/// A generator the scene files and `vpod acquire --builtin` refer to by name.
struct BuiltinType {
    std::string name;
    ObjectClass object_class;
    std::string description;
    std::vector<ParamSpec> params;
};

/// Every builtin type, in a fixed order (listings and seeded choices depend on it).
const std::vector<BuiltinType>& builtin_types();

/// The type called `name`, or nullptr if there is none.
const BuiltinType* find_builtin(std::string_view name);

/// Parameter values by name; a missing parameter takes its default.
using BuiltinParams = std::map<std::string, double, std::less<>>;

/// Builds the mesh of a builtin type. The ranges are chosen so that every combination inside
/// them builds (the widest door fits the narrowest wall). Throws std::invalid_argument naming
/// the type and the parameter for an unknown type, an unknown parameter, a non-finite value or
/// one outside [min, max], or a fractional value for a switch or count.
TriangleMesh make_builtin(std::string_view type, const BuiltinParams& params = {});

/// Every parameter of `type` drawn within its range, deterministically from `seed` (switches
/// and counts are whole numbers), so the result always builds. Throws std::invalid_argument
/// for an unknown type.
BuiltinParams random_params(std::string_view type, std::uint64_t seed);

}  // namespace vpod::scanner
