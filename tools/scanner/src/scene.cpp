#include "vpod/scanner/scene.hpp"

#include "vpod/scanner/sensor_profiles.hpp"

#include "vpod/io/error.hpp"
#include "vpod/io/json_text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <utility>
#include <vector>

namespace vpod::scanner {
namespace {

using nlohmann::json;

/// JSON pointer escaping (RFC 6901), for keys we quote back in messages.
std::string pointer_token(std::string_view key) {
    std::string token;
    for (char c : key) {
        if (c == '~') token += "~0";
        else if (c == '/') token += "~1";
        else token += c;
    }
    return token;
}

/// Formats every scene error the same way: "<file>: <pointer>: <problem>".
class Checker {
public:
    explicit Checker(const std::filesystem::path& file) : file_(file.string()) {}

    [[noreturn]] void fail(const std::string& pointer, const std::string& problem) const {
        throw std::invalid_argument(file_ + ": " + (pointer.empty() ? "/" : pointer) + ": " + problem);
    }

    const json& object(const json& value, const std::string& pointer) const {
        if (!value.is_object()) fail(pointer, std::string("expected an object, found ") + value.type_name());
        return value;
    }

    void allow_keys(const json& value, const std::string& pointer, std::initializer_list<std::string_view> keys) const {
        for (const auto& [key, item] : value.items()) {
            if (std::find(keys.begin(), keys.end(), key) != keys.end()) continue;
            std::string expected;
            for (std::string_view k : keys) expected += (expected.empty() ? "" : ", ") + std::string(k);
            fail(pointer + "/" + pointer_token(key), "unknown key (expected one of: " + expected + ")");
        }
    }

    const json& required(const json& value, const std::string& pointer, const char* key) const {
        const auto found = value.find(key);
        if (found == value.end()) fail(pointer, std::string("missing field '") + key + "'");
        return *found;
    }

    float number(const json& value, const std::string& pointer) const {
        if (!value.is_number()) fail(pointer, std::string("expected a number, found ") + value.type_name());
        const double v = value.get<double>();
        if (!std::isfinite(v) || std::abs(v) > std::numeric_limits<float>::max()) fail(pointer, "expected a finite number");
        return static_cast<float>(v);
    }

    double positive(const json& value, const std::string& pointer) const {
        const float v = number(value, pointer);
        if (!(v > 0)) fail(pointer, "expected a number > 0");
        return value.get<double>();
    }

    Eigen::Vector3f vector3(const json& value, const std::string& pointer) const {
        const bool numbers = value.is_array() && value.size() == 3 &&
                             std::all_of(value.begin(), value.end(), [](const json& v) { return v.is_number(); });
        if (!numbers) fail(pointer, "expected an array of 3 numbers");
        return {number(value[0], pointer + "/0"), number(value[1], pointer + "/1"), number(value[2], pointer + "/2")};
    }

    std::string string(const json& value, const std::string& pointer) const {
        if (!value.is_string()) fail(pointer, std::string("expected a string, found ") + value.type_name());
        return value.get<std::string>();
    }

    const std::string& file() const { return file_; }

private:
    std::string file_;
};

/// The float fields of a SensorModel in a scene's `sensor` object, each with the projections
/// that use it: a key the sensor's projection does not use is refused, so that a camera's
/// `fov_deg` cannot pass for its field of view.
enum Uses : unsigned { kLasers = 1, kPinhole = 2, kAll = kLasers | kPinhole };
struct SensorFloat {
    const char* key;
    float SensorModel::* field;
    Uses uses;
};
constexpr SensorFloat kSensorFloats[] = {
    {"yaw_deg", &SensorModel::yaw_deg, kAll},
    {"fov_deg", &SensorModel::fov_deg, kLasers},
    {"step_deg", &SensorModel::step_deg, kLasers},
    {"tilt_min_deg", &SensorModel::tilt_min_deg, kLasers},
    {"tilt_max_deg", &SensorModel::tilt_max_deg, kLasers},
    {"tilt_step_deg", &SensorModel::tilt_step_deg, kLasers},
    {"hfov_deg", &SensorModel::hfov_deg, kPinhole},
    {"vfov_deg", &SensorModel::vfov_deg, kPinhole},
    {"pitch_deg", &SensorModel::pitch_deg, kPinhole},
    {"min_range", &SensorModel::min_range, kAll},
    {"max_range", &SensorModel::max_range, kAll},
    {"range_noise_sigma", &SensorModel::range_noise_sigma, kAll},
    {"range_noise_quadratic", &SensorModel::range_noise_quadratic, kAll},
    {"inverse_range_step", &SensorModel::inverse_range_step, kAll},
    {"angular_jitter_deg", &SensorModel::angular_jitter_deg, kAll},
    {"beam_divergence_deg", &SensorModel::beam_divergence_deg, kAll},
    {"mixed_pixel_probability", &SensorModel::mixed_pixel_probability, kAll},
    {"mixed_pixel_min_gap", &SensorModel::mixed_pixel_min_gap, kAll},
    {"dropout_probability", &SensorModel::dropout_probability, kAll},
    {"max_incidence_deg", &SensorModel::max_incidence_deg, kAll},
};
constexpr std::pair<const char*, std::uint32_t SensorModel::*> kSensorCounts[] = {
    {"columns", &SensorModel::columns},
    {"rows", &SensorModel::rows},
};

Uses uses_of(Projection projection) { return projection == Projection::pinhole ? kPinhole : kLasers; }

/// Which of the pose keys a `sensor` object may hold: all of them in a scene, none in a
/// sensor file (`vpod scan --sensor FILE`), whose pose comes from the scene.
enum class SensorKeys { scene, sensor_file };

SensorModel parse_sensor(const Checker& check, const json& value, const std::string& pointer, SensorKeys keys) {
    check.object(value, pointer);
    std::vector<std::string_view> allowed{"profile", "projection", "columns", "rows"};
    if (keys == SensorKeys::scene) allowed.insert(allowed.end(), {"position", "seed"});
    for (const SensorFloat& f : kSensorFloats)
        if (keys == SensorKeys::scene || std::string_view(f.key) != "yaw_deg") allowed.push_back(f.key);
    for (const auto& [key, item] : value.items())
        if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
            const bool pose = key == "position" || key == "seed" || key == "yaw_deg";
            if (pose && keys == SensorKeys::sensor_file)
                check.fail(pointer + "/" + pointer_token(key),
                           "comes from the scene, not a sensor file (--sensor-height sets the height)");
            std::string expected;
            for (std::string_view k : allowed) expected += (expected.empty() ? "" : ", ") + std::string(k);
            check.fail(pointer + "/" + pointer_token(key), "unknown key (expected one of: " + expected + ")");
        }

    SensorModel sensor;
    if (value.contains("profile")) {
        const std::string name = check.string(value["profile"], pointer + "/profile");
        try {
            sensor = sensor_profile(name);
        } catch (const std::invalid_argument& error) {
            check.fail(pointer + "/profile", error.what());
        }
    }
    if (value.contains("projection")) {
        const std::optional<Projection> projection =
            parse_projection(check.string(value["projection"], pointer + "/projection"));
        if (!projection) check.fail(pointer + "/projection", "expected one of nodding, spherical, pinhole");
        sensor.projection = *projection;
    }
    const Uses uses = uses_of(sensor.projection);
    const auto check_use = [&](const char* key, Uses field_uses) {
        if ((field_uses & uses) == 0)
            check.fail(pointer + "/" + key, std::string("not a field of the ") +
                                                std::string(projection_name(sensor.projection)) + " projection");
    };
    if (keys == SensorKeys::scene)
        sensor.position = check.vector3(check.required(value, pointer, "position"), pointer + "/position");
    for (const SensorFloat& f : kSensorFloats)
        if (value.contains(f.key)) {
            check_use(f.key, f.uses);
            sensor.*f.field = check.number(value[f.key], pointer + "/" + f.key);
        }
    for (const auto& [key, field] : kSensorCounts)
        if (value.contains(key)) {
            check_use(key, kPinhole);
            const json& count = value[key];
            if (!count.is_number_unsigned() || count.get<std::uint64_t>() > std::numeric_limits<std::uint32_t>::max())
                check.fail(pointer + "/" + key, "expected a whole number from 1 to 4294967295");
            sensor.*field = count.get<std::uint32_t>();
        }
    if (value.contains("seed")) {
        if (!value["seed"].is_number_unsigned()) check.fail(pointer + "/seed", "expected an unsigned integer");
        sensor.seed = value["seed"].get<std::uint64_t>();
    }
    try {
        validate(sensor);
    } catch (const std::invalid_argument& error) {
        // The scanner names the field first ("sensor: step_deg must be > 0"): point at it.
        std::string message = error.what();
        if (message.starts_with("sensor: ")) message.erase(0, 8);
        const std::string field = message.substr(0, message.find(' '));
        check.fail(value.contains(field) ? pointer + "/" + field : pointer, message);
    }
    return sensor;
}

BuiltinSource parse_builtin(const Checker& check, const json& value, const std::string& pointer) {
    BuiltinSource source{check.string(value["builtin"], pointer + "/builtin"), {}};
    const BuiltinType* type = find_builtin(source.type);
    if (type == nullptr) check.fail(pointer + "/builtin", "unknown builtin type '" + source.type + "' (vpod acquire --list)");
    if (!value.contains("params")) return source;
    const std::string params_pointer = pointer + "/params";
    check.object(value["params"], params_pointer);
    for (const auto& entry : value["params"].items()) {
        // Named copies rather than a structured binding: clang 14 cannot capture bindings in lambdas.
        const std::string key = entry.key();
        const json& item = entry.value();
        const std::string param_pointer = params_pointer + "/" + pointer_token(key);
        const auto spec = std::find_if(type->params.begin(), type->params.end(),
                                       [&](const ParamSpec& p) { return p.name == key; });
        if (spec == type->params.end()) check.fail(param_pointer, "unknown parameter of " + source.type);
        check.number(item, param_pointer);
        const double v = item.get<double>();
        if (v < spec->min || v > spec->max) {
            std::ostringstream range;
            range << v << " is outside [" << spec->min << ", " << spec->max << "]";
            check.fail(param_pointer, range.str());
        }
        source.params[key] = v;
    }
    return source;
}

MeshSource parse_mesh(const Checker& check, const json& value, const std::string& pointer,
                      const std::filesystem::path& file) {
    MeshSource source;
    source.path = check.string(value["mesh"], pointer + "/mesh");
    if (source.path.empty()) check.fail(pointer + "/mesh", "expected a file path");
    source.resolved = std::filesystem::path(source.path).is_absolute() ? std::filesystem::path(source.path)
                                                                        : file.parent_path() / source.path;
    if (value.contains("up")) {
        const std::optional<UpAxis> up = parse_up_axis(check.string(value["up"], pointer + "/up"));
        if (!up) check.fail(pointer + "/up", "expected one of x, y, z, -x, -y, -z");
        source.placement.up = *up;
    }
    if (value.contains("scale") && value.contains("height_m"))
        check.fail(pointer + "/height_m", "scale and height_m are exclusive");
    if (value.contains("scale")) source.placement.scale = check.positive(value["scale"], pointer + "/scale");
    if (value.contains("height_m")) source.placement.height_m = check.positive(value["height_m"], pointer + "/height_m");
    if (value.contains("origin")) {
        const std::optional<MeshOrigin> origin = parse_mesh_origin(check.string(value["origin"], pointer + "/origin"));
        if (!origin) check.fail(pointer + "/origin", "expected one of base_center, centroid, keep");
        source.placement.origin = *origin;
    }
    return source;
}

SceneObject parse_object(const Checker& check, const json& value, const std::string& pointer,
                         const std::filesystem::path& file, bool placed) {
    check.object(value, pointer);
    const bool builtin = value.contains("builtin"), mesh = value.contains("mesh");
    if (builtin == mesh) check.fail(pointer, builtin ? "both 'builtin' and 'mesh'" : "missing field 'builtin' or 'mesh'");
    if (builtin && placed) check.allow_keys(value, pointer, {"builtin", "params", "class", "position", "yaw_deg"});
    if (builtin && !placed) check.allow_keys(value, pointer, {"builtin", "params", "class"});
    if (mesh && placed)
        check.allow_keys(value, pointer, {"mesh", "up", "scale", "height_m", "origin", "class", "position", "yaw_deg"});
    if (mesh && !placed) check.allow_keys(value, pointer, {"mesh", "up", "scale", "height_m", "origin", "class"});

    SceneObject object;
    if (builtin) object.source = parse_builtin(check, value, pointer);
    else object.source = parse_mesh(check, value, pointer, file);
    if (value.contains("class") || mesh) {
        const std::string name = check.string(check.required(value, pointer, "class"), pointer + "/class");
        const std::optional<ObjectClass> object_class = parse_object_class(name);
        if (!object_class) check.fail(pointer + "/class", "expected one of chair, table, other");
        object.object_class = *object_class;
    } else {
        object.object_class = find_builtin(std::get<BuiltinSource>(object.source).type)->object_class;
    }
    if (!placed) return object;
    object.position = check.vector3(check.required(value, pointer, "position"), pointer + "/position");
    if (value.contains("yaw_deg")) object.yaw_deg = check.number(value["yaw_deg"], pointer + "/yaw_deg");
    return object;
}

std::string object_pointer(std::size_t i) { return "/objects/" + std::to_string(i); }

std::string object_name(const SceneObject& object) {
    if (const auto* builtin = std::get_if<BuiltinSource>(&object.source)) return builtin->type;
    return std::get<MeshSource>(object.source).path;
}

/// A float as the shortest decimal that reads back to it, so 0.1f is written 0.1, not 0.100000001.
double tidy(float v) {
    char text[32];
    const auto end = std::to_chars(text, text + sizeof text, v).ptr;
    return std::stod(std::string(text, end));
}

json vector_json(const Eigen::Vector3f& v) { return {tidy(v.x()), tidy(v.y()), tidy(v.z())}; }

std::string_view up_axis_name(UpAxis up) {
    switch (up) {
        case UpAxis::x: return "x";
        case UpAxis::y: return "y";
        case UpAxis::z: return "z";
        case UpAxis::neg_x: return "-x";
        case UpAxis::neg_y: return "-y";
        case UpAxis::neg_z: return "-z";
    }
    return "z";
}

std::string_view origin_name(MeshOrigin origin) {
    switch (origin) {
        case MeshOrigin::base_center: return "base_center";
        case MeshOrigin::centroid: return "centroid";
        case MeshOrigin::keep: return "keep";
    }
    return "base_center";
}

TriangleMesh checked_mesh(const Checker& check, const SceneObject& object, const std::string& pointer) {
    if (const auto* builtin = std::get_if<BuiltinSource>(&object.source)) {
        try {
            return make_builtin(builtin->type, builtin->params);
        } catch (const std::invalid_argument& error) {
            check.fail(pointer + "/params", error.what());
        }
    }
    const MeshSource& source = std::get<MeshSource>(object.source);
    TriangleMesh mesh;
    try {
        mesh = read_mesh(source.resolved);
    } catch (const IoError& error) {
        throw IoError(check.file(), pointer + "/mesh: " + error.what());
    }
    if (mesh.triangle_count() == 0) check.fail(pointer + "/mesh", source.resolved.string() + " has no triangles");
    try {
        return place_mesh(std::move(mesh), source.placement);
    } catch (const std::invalid_argument& error) {
        check.fail(pointer, error.what());
    }
}

double box_volume(const Eigen::AlignedBox3f& box) {
    return box.isEmpty() ? 0.0 : static_cast<double>(box.volume());
}

/// The two "object inside another" tests of build_world, and the sensor test.
void check_geometry(const Checker& check, const Scene& scene, std::span<const LabeledMesh> world) {
    std::vector<Eigen::AlignedBox3f> bounds;
    for (const LabeledMesh& object : world) bounds.push_back(mesh_bounds(object.mesh));
    auto inside = [&](std::size_t j, const Eigen::Vector3f& point) {
        return bounds[j].contains(point) && winding_number(world[j].mesh, point) > 0.5;
    };
    // Each pair is reported at its later object, the one a user most likely just added.
    for (std::size_t i = 0; i < world.size(); ++i)
        for (std::size_t j = 0; j < i; ++j) {
            const std::string other = object_pointer(j) + " (" + object_name(scene.objects[j]) + ")";
            if (inside(j, bounds[i].center()))
                check.fail(object_pointer(i), "inside " + other + ": the centre of its bounding box is in that solid");
            if (inside(i, bounds[j].center()))
                check.fail(object_pointer(i), "encloses " + other + ": the centre of that bounding box is in this solid");
            const double shared = box_volume(bounds[i].intersection(bounds[j]));
            const double either = box_volume(bounds[i]) + box_volume(bounds[j]) - shared;
            if (either > 0 && shared / either > 0.8)
                check.fail(object_pointer(i), "occupies the same space as " + other +
                                                  " (their bounding boxes overlap by more than 80 %)");
        }
    for (std::size_t j = 0; j < world.size(); ++j)
        if (inside(j, scene.sensor.position))
            check.fail("/sensor/position", "inside " + object_pointer(j) + " (" + object_name(scene.objects[j]) + ")");
}

}  // namespace

Scene parse_scene(const json& value, const std::filesystem::path& file) {
    const Checker check(file);
    check.object(value, "");
    check.allow_keys(value, "", {"comment", "sensor", "floor", "objects"});
    Scene scene;
    scene.sensor = parse_scene_sensor(check.required(value, "", "sensor"), file, "/sensor");
    if (value.contains("comment")) scene.comment = check.string(value["comment"], "/comment");
    if (value.contains("floor")) {
        if (!value["floor"].is_boolean()) check.fail("/floor", "expected true or false");
        scene.floor = value["floor"].get<bool>();
    }
    const json& objects = check.required(value, "", "objects");
    if (!objects.is_array()) check.fail("/objects", std::string("expected an array, found ") + objects.type_name());
    if (objects.size() > kMaxSceneObjects)
        check.fail("/objects", std::to_string(objects.size()) + " objects, more than the limit of " +
                                   std::to_string(kMaxSceneObjects) + " (each costs a scan of its own)");
    for (std::size_t i = 0; i < objects.size(); ++i)
        scene.objects.push_back(parse_object(check, objects[i], object_pointer(i), file, true));
    return scene;
}

LoadedScene load_scene(const std::filesystem::path& file, const std::function<SensorModel(const SensorModel&)>& sensor) {
    const json value = read_json_file<json>(file);
    try {
        LoadedScene loaded{parse_scene(value, file), {}};
        if (sensor) loaded.scene.sensor = sensor(loaded.scene.sensor);
        loaded.world = build_world(loaded.scene, file);
        return loaded;
    } catch (const std::bad_alloc&) {
        throw IoError(file, "not enough memory for the scene's meshes");
    }
}

std::vector<LabeledMesh> build_world(const Scene& scene, const std::filesystem::path& file) {
    const Checker check(file);
    std::vector<LabeledMesh> world;
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
        const SceneObject& object = scene.objects[i];
        const TriangleMesh mesh = checked_mesh(check, object, object_pointer(i));
        world.push_back({transformed(mesh, object_pose(object.position, object.yaw_deg)), static_cast<std::uint32_t>(i + 1)});
    }
    check_geometry(check, scene, world);
    return world;
}

json sensor_to_json(const SensorModel& sensor) {
    json value = {{"position", vector_json(sensor.position)},
                  {"seed", sensor.seed},
                  {"projection", projection_name(sensor.projection)}};
    const Uses uses = uses_of(sensor.projection);
    for (const SensorFloat& f : kSensorFloats)
        if (f.uses & uses) value[f.key] = tidy(sensor.*f.field);
    if (uses & kPinhole)
        for (const auto& [key, field] : kSensorCounts) value[key] = sensor.*field;
    return value;
}

SensorModel parse_scene_sensor(const json& value, const std::filesystem::path& file, const std::string& pointer) {
    return parse_sensor(Checker(file), value, pointer, SensorKeys::scene);
}

SensorModel parse_sensor_file(const json& value, const std::filesystem::path& file) {
    return parse_sensor(Checker(file), value, "", SensorKeys::sensor_file);
}

SensorModel load_sensor_file(const std::filesystem::path& file) {
    return parse_sensor_file(read_json_file<json>(file), file);
}

SceneObject parse_object_spec(const json& value, const std::filesystem::path& file) {
    return parse_object(Checker(file), value, "", file, false);
}

TriangleMesh object_mesh(const SceneObject& object, const std::filesystem::path& file, const std::string& pointer) {
    return checked_mesh(Checker(file), object, pointer);
}

json object_spec_json(const SceneObject& object) {
    json item;
    if (const auto* builtin = std::get_if<BuiltinSource>(&object.source)) {
        item["builtin"] = builtin->type;
        if (!builtin->params.empty()) item["params"] = builtin->params;
    } else {
        const MeshSource& mesh = std::get<MeshSource>(object.source);
        item["mesh"] = mesh.path;
        item["up"] = up_axis_name(mesh.placement.up);
        if (mesh.placement.scale) item["scale"] = *mesh.placement.scale;
        if (mesh.placement.height_m) item["height_m"] = *mesh.placement.height_m;
        item["origin"] = origin_name(mesh.placement.origin);
    }
    item["class"] = class_name(object.object_class);
    return item;
}

json scene_to_json(const Scene& scene) {
    json objects = json::array();
    for (const SceneObject& object : scene.objects) {
        json item = object_spec_json(object);
        item["position"] = vector_json(object.position);
        item["yaw_deg"] = tidy(object.yaw_deg);
        objects.push_back(std::move(item));
    }
    json value;
    if (!scene.comment.empty()) value["comment"] = scene.comment;
    value["sensor"] = sensor_to_json(scene.sensor);
    value["floor"] = scene.floor;
    value["objects"] = std::move(objects);
    return value;
}

std::vector<ObjectVisibility> object_visibility(std::span<const LabeledMesh> world, bool floor, const Scan& scan,
                                                const SensorModel& sensor) {
    std::vector<ObjectVisibility> visibility(world.size());
    for (std::size_t i = 0; i < world.size(); ++i) {
        const auto seen = scan.points_per_label.find(world[i].label);
        visibility[i].points = seen == scan.points_per_label.end() ? 0 : seen->second;
        const LabeledMesh alone[] = {{world[i].mesh, 1}};
        const Scan solo = vpod::scanner::scan(ScanWorld(alone, floor), sensor);
        const auto found = solo.points_per_label.find(1);
        visibility[i].points_alone = found == solo.points_per_label.end() ? 0 : found->second;
    }
    return visibility;
}

json ground_truth_json(const LoadedScene& loaded, const Scan& scan, std::span<const ObjectVisibility> visibility) {
    const Scene& scene = loaded.scene;
    const Viewpoint viewpoint = sensor_viewpoint(scene.sensor);
    const Eigen::Quaterniond& q = viewpoint.orientation;
    json objects = json::array();
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
        const SceneObject& object = scene.objects[i];
        const Eigen::AlignedBox3f bounds = mesh_bounds(loaded.world[i].mesh);
        json item = {{"id", loaded.world[i].label}, {"class", class_name(object.object_class)}};
        if (const auto* builtin = std::get_if<BuiltinSource>(&object.source)) {
            item["type"] = builtin->type;
            item["params"] = builtin->params;
        } else {
            item["type"] = "mesh";
            item["mesh"] = std::get<MeshSource>(object.source).path;
        }
        item["position"] = vector_json(object.position);
        item["yaw_deg"] = tidy(object.yaw_deg);
        item["bbox_min"] = vector_json(bounds.min());
        item["bbox_max"] = vector_json(bounds.max());
        item["points"] = visibility[i].points;
        item["points_alone"] = visibility[i].points_alone;
        item["visible_fraction"] = visibility[i].points_alone == 0
                                       ? json(nullptr)
                                       : json(static_cast<double>(visibility[i].points) /
                                              static_cast<double>(visibility[i].points_alone));
        objects.push_back(std::move(item));
    }
    const auto floor_points = scan.points_per_label.find(0);
    return {{"sensor", sensor_to_json(scene.sensor)},
            {"viewpoint",
             {{"origin", {viewpoint.origin.x(), viewpoint.origin.y(), viewpoint.origin.z()}},
              {"orientation_wxyz", {q.w(), q.x(), q.y(), q.z()}}}},
            {"floor", scene.floor},
            {"rays_cast", scan.rays_cast},
            {"points", scan.cloud.size()},
            {"floor_points", floor_points == scan.points_per_label.end() ? 0 : floor_points->second},
            {"objects", std::move(objects)}};
}

double winding_number(const TriangleMesh& mesh, const Eigen::Vector3f& point) {
    // Van Oosterom and Strackee's solid angle of each triangle seen from the point, summed.
    const Eigen::Vector3d p = point.cast<double>();
    double total = 0;
    for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) {
        const Eigen::Vector3d a = mesh.vertices.col(mesh.triangles(0, t)).cast<double>() - p;
        const Eigen::Vector3d b = mesh.vertices.col(mesh.triangles(1, t)).cast<double>() - p;
        const Eigen::Vector3d c = mesh.vertices.col(mesh.triangles(2, t)).cast<double>() - p;
        const double la = a.norm(), lb = b.norm(), lc = c.norm();
        const double numerator = a.dot(b.cross(c));
        const double denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2 * std::atan2(numerator, denominator);
    }
    return total / (4 * std::numbers::pi);
}

}  // namespace vpod::scanner
