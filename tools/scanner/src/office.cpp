#include "vpod/scanner/office.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace vpod::scanner {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

std::uint64_t mix(std::uint64_t seed, std::uint64_t index) {
    std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (index + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/// The draws of one item: draw k is a hash of (key, k), so an item's numbers do not depend on
/// how many numbers the items before it used.
class Draws {
public:
    explicit Draws(std::uint64_t key) : key_(key) {}
    double uniform() { return static_cast<double>(mix(key_, next_++) >> 11) * 0x1.0p-53; }
    float range(float lo, float hi) { return lo + static_cast<float>(uniform()) * (hi - lo); }
    int integer(int lo, int hi) { return lo + static_cast<int>(uniform() * (hi - lo + 1)); }
    std::uint64_t seed() { return mix(key_, next_++); }

private:
    std::uint64_t key_;
    std::uint64_t next_ = 0;
};

/// Millimetres and tenths of a degree: what a scene file shows, so the checks run on the
/// values that are written.
float round_to(float value, double step) {
    return static_cast<float>(std::round(static_cast<double>(value) / step) * step);
}

double millimetres(double value) { return std::round(value * 1000.0) / 1000.0; }

/// Yaw in [0, 360), rounded to 0.1 deg.
float tidy_yaw(float yaw_deg) {
    const float yaw = round_to(yaw_deg, 0.1);
    const float wrapped = round_to(yaw - 360.0f * std::floor(yaw / 360.0f), 0.1);
    return wrapped >= 360.0f ? 0.0f : wrapped;
}

Eigen::Vector2f heading(float yaw_deg) {
    const float yaw = yaw_deg * kPi / 180.0f;
    return {std::cos(yaw), std::sin(yaw)};
}

/// Surface occupancy of the room's inside on a 3 cm grid (z up to 2.4 m; anything higher
/// stays clear of everything the office holds). A cell outside the walls counts as taken.
class Occupancy {
public:
    Occupancy(Eigen::Vector2f min, Eigen::Vector2f max) : min_(min) {
        nx_ = static_cast<int>(std::floor((max.x() - min.x()) / kCell));
        ny_ = static_cast<int>(std::floor((max.y() - min.y()) / kCell));
        cells_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_) * kLayers, 0);
    }

    /// Cells of the surface of `mesh` (world frame), from samples at most half a cell apart;
    /// nullopt when a sample falls outside the room.
    std::optional<std::vector<std::size_t>> cells_of(const TriangleMesh& mesh) const {
        std::vector<std::size_t> cells;
        for (Eigen::Index t = 0; t < mesh.triangles.cols(); ++t) {
            const Eigen::Vector3f a = mesh.vertices.col(mesh.triangles(0, t));
            const Eigen::Vector3f ab = mesh.vertices.col(mesh.triangles(1, t)) - a;
            const Eigen::Vector3f ac = mesh.vertices.col(mesh.triangles(2, t)) - a;
            const float longest = std::max({ab.norm(), ac.norm(), (ab - ac).norm()});
            const int n = std::max(1, static_cast<int>(std::ceil(longest / (0.5f * kCell))));
            for (int i = 0; i <= n; ++i)
                for (int j = 0; i + j <= n; ++j) {
                    const Eigen::Vector3f p = a + (static_cast<float>(i) * ab + static_cast<float>(j) * ac) / static_cast<float>(n);
                    const std::optional<std::size_t> cell = index(p);
                    if (!cell) return std::nullopt;
                    if (*cell != kAbove) cells.push_back(*cell);
                }
        }
        std::sort(cells.begin(), cells.end());
        cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
        return cells;
    }

    bool free(const std::vector<std::size_t>& cells) const {
        return std::none_of(cells.begin(), cells.end(), [&](std::size_t c) { return cells_[c] != 0; });
    }

    /// Takes the cells and their x/y neighbours, so that later objects keep a gap of a cell.
    void take(const std::vector<std::size_t>& cells) {
        const std::size_t layer = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
        for (std::size_t c : cells) {
            const int x = static_cast<int>((c % layer) % static_cast<std::size_t>(nx_));
            const int y = static_cast<int>((c % layer) / static_cast<std::size_t>(nx_));
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    if (x + dx >= 0 && x + dx < nx_ && y + dy >= 0 && y + dy < ny_)
                        cells_[c - c % layer + static_cast<std::size_t>((y + dy) * nx_ + x + dx)] = 1;
        }
    }

    /// Every cell within `radius` of a vertical axis: the sensor's mast and robot.
    void take_column(const Eigen::Vector2f& centre, float radius) {
        const std::size_t layer = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
        for (int y = 0; y < ny_; ++y)
            for (int x = 0; x < nx_; ++x) {
                const Eigen::Vector2f p = min_ + kCell * Eigen::Vector2f(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
                if ((p - centre).norm() > radius) continue;
                for (std::size_t z = 0; z < kLayers; ++z) cells_[z * layer + static_cast<std::size_t>(y * nx_ + x)] = 1;
            }
    }

private:
    static constexpr float kCell = 0.03f;
    static constexpr std::size_t kLayers = 80;  // 2.4 m
    static constexpr std::size_t kAbove = std::numeric_limits<std::size_t>::max();

    std::optional<std::size_t> index(const Eigen::Vector3f& p) const {
        const int x = static_cast<int>(std::floor((p.x() - min_.x()) / kCell));
        const int y = static_cast<int>(std::floor((p.y() - min_.y()) / kCell));
        if (x < 0 || x >= nx_ || y < 0 || y >= ny_) return std::nullopt;
        const auto z = static_cast<std::size_t>(std::max(0.0f, std::floor(p.z() / kCell)));
        if (z >= kLayers) return kAbove;
        return (z * static_cast<std::size_t>(ny_) + static_cast<std::size_t>(y)) * static_cast<std::size_t>(nx_) +
               static_cast<std::size_t>(x);
    }

    Eigen::Vector2f min_;
    int nx_ = 0, ny_ = 0;
    std::vector<std::uint8_t> cells_;
};

/// A builtin with every parameter drawn, rounded to 1 mm (whole numbers stay whole).
BuiltinSource random_builtin(const std::string& type, std::uint64_t seed) {
    BuiltinParams params = random_params(type, seed);
    const BuiltinType* spec = find_builtin(type);
    for (const ParamSpec& p : spec->params) {
        double& v = params[p.name];
        v = std::clamp(millimetres(v), p.min, p.max);
    }
    return {type, std::move(params)};
}

struct Candidate {
    SceneObject object;
    TriangleMesh local;  // object frame
};

Candidate make_candidate(const std::string& type, std::uint64_t seed) {
    Candidate candidate;
    BuiltinSource source = random_builtin(type, seed);
    candidate.local = make_builtin(source.type, source.params);
    candidate.object.object_class = find_builtin(type)->object_class;
    candidate.object.source = std::move(source);
    return candidate;
}

/// One layout being built: the occupancy, the objects, and which are furniture.
class Layout {
public:
    explicit Layout(Occupancy occupancy) : occupancy_(std::move(occupancy)) {}

    /// Places `candidate` at (x, y) with `yaw_deg` when that touches nothing; true if placed.
    bool try_place(Candidate& candidate, Eigen::Vector2f xy, float yaw_deg) {
        const std::optional<std::vector<std::size_t>> cells = cells_at(candidate, xy, yaw_deg);
        if (!cells || !occupancy_.free(*cells)) return false;
        occupancy_.take(*cells);
        candidate.object.position = {round_to(xy.x(), 0.001), round_to(xy.y(), 0.001), 0.0f};
        candidate.object.yaw_deg = tidy_yaw(yaw_deg);
        objects.push_back(candidate.object);
        locals.push_back(candidate.local);
        return true;
    }

    bool fits(const Candidate& candidate, Eigen::Vector2f xy, float yaw_deg) const {
        const std::optional<std::vector<std::size_t>> cells = cells_at(candidate, xy, yaw_deg);
        return cells && occupancy_.free(*cells);
    }

    std::vector<SceneObject> objects;
    std::vector<TriangleMesh> locals;

private:
    std::optional<std::vector<std::size_t>> cells_at(const Candidate& candidate, Eigen::Vector2f xy, float yaw_deg) const {
        const Eigen::Vector3f position(round_to(xy.x(), 0.001), round_to(xy.y(), 0.001), 0.0f);
        return occupancy_.cells_of(transformed(candidate.local, object_pose(position, tidy_yaw(yaw_deg))));
    }

    Occupancy occupancy_;
};

/// Half the extent of an object-frame mesh along a horizontal direction of that frame.
float half_extent(const TriangleMesh& local, const Eigen::Vector2f& direction) {
    float extent = 0;
    for (Eigen::Index v = 0; v < local.vertices.cols(); ++v)
        extent = std::max(extent, local.vertices.col(v).head<2>().dot(direction));
    return extent;
}

struct Room {
    Eigen::Vector2f min, max;  // inside faces of the walls
};

/// Four walls around the room, one of them with a door.
void add_walls(std::vector<SceneObject>& objects, const Room& room, Draws& draws) {
    const float thickness = 0.12f;
    const Eigen::Vector2f size = room.max - room.min, centre = 0.5f * (room.min + room.max);
    const int door_wall = draws.integer(0, 3);
    // Wall frame: the wall spans y (width), its face looks along +x. Walls across x carry the
    // corners, the two along x fit between them with 1 mm to spare (touching faces would read as
    // one wall inside the other).
    const struct {
        Eigen::Vector2f position;
        float yaw_deg, width;
    } walls[4] = {
        {{room.min.x() - thickness / 2, centre.y()}, 0, size.y() + 2 * thickness},
        {{room.max.x() + thickness / 2, centre.y()}, 180, size.y() + 2 * thickness},
        {{centre.x(), room.min.y() - thickness / 2}, 90, size.x() - 0.002f},
        {{centre.x(), room.max.y() + thickness / 2}, 270, size.x() - 0.002f},
    };
    for (int w = 0; w < 4; ++w) {
        BuiltinParams params{{"width", millimetres(static_cast<double>(walls[w].width))},
                             {"height", 2.6},
                             {"thickness", 0.12},
                             {"door", w == door_wall ? 1.0 : 0.0}};
        if (w == door_wall) {
            params["door_width"] = millimetres(0.8 + 0.2 * draws.uniform());
            params["door_height"] = 2.0;
            params["door_position"] = millimetres(-0.9 + 1.8 * draws.uniform());
        }
        SceneObject wall;
        wall.source = BuiltinSource{"wall", std::move(params)};
        wall.object_class = ObjectClass::other;
        wall.position = {round_to(walls[w].position.x(), 0.001), round_to(walls[w].position.y(), 0.001), 0};
        wall.yaw_deg = walls[w].yaw_deg;
        objects.push_back(std::move(wall));
    }
}

/// Somewhere in the room at least `margin` from the walls.
Eigen::Vector2f random_spot(const Room& room, float margin, Draws& draws) {
    return {draws.range(room.min.x() + margin, room.max.x() - margin), draws.range(room.min.y() + margin, room.max.y() - margin)};
}

/// Faces the table's centre from one of its sides and slides in while nothing is touched.
bool push_under(Layout& layout, Candidate& chair, std::size_t table, Draws& draws) {
    const SceneObject& t = layout.objects[table];
    const Eigen::Vector2f centre = t.position.head<2>();
    const float side_yaw = t.yaw_deg + 90.0f * static_cast<float>(draws.integer(0, 3)) + draws.range(-10, 10);
    const Eigen::Vector2f out = heading(side_yaw);
    const Eigen::Vector2f local_out = heading(side_yaw - t.yaw_deg);
    const float start = half_extent(layout.locals[table], local_out) + half_extent(chair.local, {1, 0}) + 0.05f;
    const float chair_yaw = side_yaw + 180.0f;
    std::optional<float> deepest;
    for (float d = start; d > 0.0f; d -= 0.02f) {
        if (!layout.fits(chair, centre + d * out, chair_yaw)) break;
        deepest = d;
    }
    // Pushed under means the seat's front edge has passed the table's edge.
    const float table_edge = half_extent(layout.locals[table], local_out);
    if (!deepest || *deepest - half_extent(chair.local, {1, 0}) > table_edge - 0.05f) return false;
    return layout.try_place(chair, centre + *deepest * out, chair_yaw);
}

/// Beyond the table as the sensor sees it, so the table hides the chair's lower part.
bool behind(Layout& layout, Candidate& chair, std::size_t table, const Eigen::Vector2f& sensor, Draws& draws) {
    const SceneObject& t = layout.objects[table];
    const Eigen::Vector2f centre = t.position.head<2>();
    const Eigen::Vector2f away = (centre - sensor).normalized();
    const Eigen::Vector2f local_away = heading(std::atan2(away.y(), away.x()) * 180.0f / kPi - t.yaw_deg);
    const float gap = half_extent(layout.locals[table], local_away) + draws.range(0.3f, 0.6f);
    const Eigen::Vector2f side(-away.y(), away.x());
    const float yaw = std::atan2(-away.y(), -away.x()) * 180.0f / kPi + draws.range(-40, 40);
    for (float extra = 0; extra < 0.6f; extra += 0.05f)
        if (layout.try_place(chair, centre + (gap + extra) * away + draws.range(-0.3f, 0.3f) * side, yaw)) return true;
    return false;
}

bool anywhere(Layout& layout, Candidate& candidate, const Room& room, Draws& draws) {
    for (int tries = 0; tries < 40; ++tries)
        if (layout.try_place(candidate, random_spot(room, 0.3f, draws), draws.range(0, 360))) return true;
    return false;
}

/// Shelves and boards stand with their back to a wall, facing into the room.
bool against_wall(Layout& layout, Candidate& candidate, const Room& room, Draws& draws) {
    for (int tries = 0; tries < 40; ++tries) {
        const int wall = draws.integer(0, 3);
        const float yaw = std::array{0.0f, 180.0f, 90.0f, 270.0f}[static_cast<std::size_t>(wall)];
        const float depth = half_extent(candidate.local, {-1, 0}) + 0.04f;
        Eigen::Vector2f xy = random_spot(room, 0.6f, draws);
        if (wall == 0) xy.x() = room.min.x() + depth;
        if (wall == 1) xy.x() = room.max.x() - depth;
        if (wall == 2) xy.y() = room.min.y() + depth;
        if (wall == 3) xy.y() = room.max.y() - depth;
        if (layout.try_place(candidate, xy, yaw)) return true;
    }
    return false;
}

/// Between the sensor and a piece of furniture, to hide part of it.
bool in_front_of(Layout& layout, Candidate& candidate, const Eigen::Vector2f& target, const Eigen::Vector2f& sensor,
                 Draws& draws) {
    const Eigen::Vector2f side = Eigen::Vector2f(sensor.y() - target.y(), target.x() - sensor.x()).normalized();
    for (int tries = 0; tries < 20; ++tries) {
        const Eigen::Vector2f xy = sensor + draws.range(0.55f, 0.8f) * (target - sensor) + draws.range(-0.2f, 0.2f) * side;
        const float yaw = std::atan2(sensor.y() - xy.y(), sensor.x() - xy.x()) * 180.0f / kPi + draws.range(-30, 30);
        if (layout.try_place(candidate, xy, yaw)) return true;
    }
    return false;
}

const std::string& pick(const std::vector<std::string>& types, Draws& draws) {
    return types[static_cast<std::size_t>(draws.integer(0, static_cast<int>(types.size()) - 1))];
}

/// One attempt: the room, then tables, chairs and clutter, each drawn from its own key.
Scene layout_office(std::uint64_t seed, std::uint64_t attempt, const OfficeConfig& config) {
    const std::uint64_t key = mix(seed, attempt);
    Draws room_draws(mix(key, 0));
    const Eigen::Vector2f sensor = config.sensor.position.head<2>();
    const Eigen::Vector2f ahead = heading(config.sensor.yaw_deg);
    // The room is axis-aligned; the sensor stands 0.7-1.1 m in from the wall behind it.
    Room room;
    const Eigen::Vector2f size(round_to(room_draws.range(config.room_min, config.room_max), 0.01),
                               round_to(room_draws.range(config.room_min, config.room_max), 0.01));
    const float back = room_draws.range(0.7f, 1.1f), across = room_draws.range(-0.25f, 0.25f) * size.y();
    const Eigen::Vector2f near_centre = sensor + (0.5f * size.x() - back) * ahead;
    room.min = {round_to(near_centre.x() - 0.5f * size.x(), 0.001), round_to(near_centre.y() - 0.5f * size.y() + across, 0.001)};
    room.max = room.min + size;

    Scene scene;
    scene.sensor = config.sensor;
    scene.sensor.seed = mix(key, 1);
    scene.comment = "random_office(seed " + std::to_string(seed) + "), attempt " + std::to_string(attempt);
    add_walls(scene.objects, room, room_draws);

    Occupancy occupancy(room.min, room.max);
    occupancy.take_column(sensor, 0.45f);
    Layout layout(std::move(occupancy));

    std::vector<std::size_t> tables;
    Draws count_draws(mix(key, 2));
    const int table_count = count_draws.integer(1, config.max_tables);
    const int chair_count = count_draws.integer(std::min(2, config.max_chairs), config.max_chairs);
    const int clutter_count = count_draws.integer(config.min_clutter, config.max_clutter);
    std::uint64_t item = 100;
    for (int t = 0; t < table_count; ++t) {
        Draws draws(mix(key, item++));
        Candidate table = make_candidate(pick(config.table_types, draws), draws.seed());
        for (int tries = 0; tries < 40; ++tries) {
            const Eigen::Vector2f xy = sensor + draws.range(1.4f, 3.4f) * heading(config.sensor.yaw_deg + draws.range(-60, 60));
            if (layout.try_place(table, xy, 90.0f * static_cast<float>(draws.integer(0, 3)) + draws.range(-15, 15))) {
                tables.push_back(layout.objects.size() - 1);
                break;
            }
        }
    }
    // Chair types are dealt from a shuffled list so that the chairs differ while types last.
    std::vector<std::string> chair_types = config.chair_types;
    Draws deal(mix(key, 3));
    for (std::size_t i = chair_types.size(); i > 1; --i)
        std::swap(chair_types[i - 1], chair_types[static_cast<std::size_t>(deal.integer(0, static_cast<int>(i) - 1))]);
    for (int c = 0; c < chair_count; ++c) {
        Draws draws(mix(key, item++));
        Candidate chair = make_candidate(chair_types[static_cast<std::size_t>(c) % chair_types.size()], draws.seed());
        // The first chair goes under a table, the second behind one, the rest as they fall.
        const int mode = c < 2 ? c : draws.integer(0, 2);
        bool placed = false;
        if (!tables.empty() && mode == 0) placed = push_under(layout, chair, tables[static_cast<std::size_t>(draws.integer(0, static_cast<int>(tables.size()) - 1))], draws);
        if (!tables.empty() && mode == 1) placed = behind(layout, chair, tables[static_cast<std::size_t>(draws.integer(0, static_cast<int>(tables.size()) - 1))], sensor, draws);
        if (!placed) anywhere(layout, chair, room, draws);
    }
    const std::size_t furniture = layout.objects.size();
    for (int k = 0; k < clutter_count; ++k) {
        Draws draws(mix(key, item++));
        // The first item hides part of a chair or table: something low, so that it does not
        // hide all of it, when the clutter types have one.
        std::vector<std::string> low;
        for (const std::string& t : config.clutter_types)
            if (t != "person" && t != "shelf") low.push_back(t);
        const bool occluder = k == 0 && furniture > 0;
        const std::string& type = pick(occluder && !low.empty() ? low : config.clutter_types, draws);
        Candidate clutter = make_candidate(type, draws.seed());
        bool placed = false;
        if (occluder) {
            const Eigen::Vector2f target = layout.objects[static_cast<std::size_t>(draws.integer(0, static_cast<int>(furniture) - 1))].position.head<2>();
            placed = in_front_of(layout, clutter, target, sensor, draws);
        }
        if (!placed && (type == "shelf" || type == "board")) placed = against_wall(layout, clutter, room, draws);
        if (!placed) anywhere(layout, clutter, room, draws);
    }
    for (SceneObject& object : layout.objects) scene.objects.push_back(std::move(object));
    return scene;
}

/// The smallest visible fraction of a chair or table that the sensor could see alone.
double least_visible_furniture(const Scene& scene, const std::vector<LabeledMesh>& world) {
    const Scan full = scan(ScanWorld(world, scene.floor), scene.sensor);
    std::vector<LabeledMesh> furniture;
    for (std::size_t i = 0; i < world.size(); ++i)
        if (scene.objects[i].object_class != ObjectClass::other) furniture.push_back(world[i]);
    double least = std::numeric_limits<double>::infinity();
    for (const ObjectVisibility& v : object_visibility(furniture, scene.floor, full, scene.sensor))
        if (v.points_alone >= 200)
            least = std::min(least, static_cast<double>(v.points) / static_cast<double>(v.points_alone));
    return least;
}

void check_types(const std::vector<std::string>& types, const char* what) {
    if (types.empty()) throw std::invalid_argument(std::string("random_office: no ") + what + " types");
    for (const std::string& type : types)
        if (find_builtin(type) == nullptr) throw std::invalid_argument("random_office: unknown builtin type '" + type + "'");
}

}  // namespace

std::uint64_t office_scene_seed(std::uint64_t seed, std::uint64_t index) { return mix(seed, index); }

Scene random_office(std::uint64_t seed, const OfficeConfig& config) {
    check_types(config.chair_types, "chair");
    check_types(config.table_types, "table");
    check_types(config.clutter_types, "clutter");
    if (config.max_chairs < 1 || config.max_tables < 1 || config.min_clutter < 0 || config.max_clutter < config.min_clutter ||
        config.max_attempts < 1 || !(config.room_min >= 3.0f) || !(config.room_max >= config.room_min))
        throw std::invalid_argument("random_office: counts must be >= 1, clutter min <= max, rooms >= 3 m");
    validate(config.sensor);

    Scene best;
    double best_fraction = std::numeric_limits<double>::infinity();
    for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
        Scene scene = layout_office(seed, static_cast<std::uint64_t>(attempt), config);
        const double fraction = least_visible_furniture(scene, build_world(scene, "random_office"));
        if (fraction < best_fraction || attempt == 0) {
            best = std::move(scene);
            best_fraction = fraction;
        }
        if (best_fraction <= config.max_visible_fraction) break;
    }
    return best;
}

}  // namespace vpod::scanner
