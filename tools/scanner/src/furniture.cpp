#include "vpod/scanner/furniture.hpp"

#include "vpod/scanner/mesh_ops.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <span>
#include <sstream>
#include <stdexcept>

namespace vpod::scanner {
namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// Round parts use a multiple of four segments so that their extents along x and y are exact.
constexpr int kRound = 32;
constexpr int kSmallRound = 16;

double radians(double degrees) { return degrees * std::numbers::pi / 180.0; }

// A union of closed solids. Parts never share vertices, so every part is watertight on its own
// and touching or overlapping parts need no boolean operations (a ray caster only needs the
// surfaces).
class Solids {
public:
    // Corner i = x + 2y + 4z of a deformed cube whose (x, y, z) edges form a right-handed frame.
    void hexahedron(const std::array<Vec3, 8>& corners) {
        static constexpr std::array<std::array<std::uint32_t, 3>, 12> kFaces{{
            {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5},  // -x, +x
            {0, 1, 5}, {0, 5, 4}, {2, 6, 7}, {2, 7, 3},  // -y, +y
            {0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6},  // -z, +z
        }};
        const auto base = static_cast<std::uint32_t>(vertices_.size());
        vertices_.insert(vertices_.end(), corners.begin(), corners.end());
        for (const auto& face : kFaces) triangles_.push_back({base + face[0], base + face[1], base + face[2]});
    }

    // The box spanned by two opposite corners, in `pose`'s frame.
    void box(const Vec3& a, const Vec3& b, const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) {
        const Vec3 lo = a.cwiseMin(b), hi = a.cwiseMax(b);
        std::array<Vec3, 8> corners;
        for (int i = 0; i < 8; ++i) {
            corners[i] = pose * Vec3((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
        }
        hexahedron(corners);
    }

    // A horizontal beam of square-ish section from a to b (same height), centred on the segment.
    void beam(const Vec3& a, const Vec3& b, double half_width, double half_height) {
        const Vec3 along = (b - a).normalized();
        const Vec3 side = Vec3::UnitZ().cross(along) * half_width;
        const Vec3 up = Vec3::UnitZ() * half_height;
        std::array<Vec3, 8> corners;
        for (int i = 0; i < 8; ++i) {
            corners[i] = ((i & 1) ? b : a) + ((i & 2) ? side : -side) + ((i & 4) ? up : -up);
        }
        hexahedron(corners);
    }

    // A leg with horizontal square ends (so it stands flat on the floor however it is splayed),
    // one side facing `radial`.
    void strut(const Vec3& bottom, const Vec3& top, const Vec2& radial, double half_size) {
        const Vec3 dx(radial.x() * half_size, radial.y() * half_size, 0);
        const Vec3 dy(-radial.y() * half_size, radial.x() * half_size, 0);
        std::array<Vec3, 8> corners;
        for (int i = 0; i < 8; ++i) {
            corners[i] = ((i & 4) ? top : bottom) + ((i & 1) ? dx : -dx) + ((i & 2) ? dy : -dy);
        }
        hexahedron(corners);
    }

    // A board leaning back (towards -x) by `tilt` about the y axis: its front face contains the
    // horizontal line through `pivot`, it extends `length` up that face and `thickness` behind it.
    void leaning_board(const Vec3& pivot, double half_width, double thickness, double length, double tilt) {
        const Eigen::Isometry3d pose = Eigen::Translation3d(pivot) * Eigen::AngleAxisd(-tilt, Vec3::UnitY());
        box(Vec3(-thickness, -half_width, 0), Vec3(0, half_width, length), pose);
    }

    // Surface of revolution about the vertical line through `axis`, of a profile (r, z) that
    // starts and ends on the axis (r = 0) and is traced bottom first, so the normals face out.
    void lathe(std::span<const Vec2> profile, int segments, const Vec2& axis = Vec2::Zero()) {
        std::vector<std::uint32_t> ring_start;
        for (const Vec2& point : profile) {
            ring_start.push_back(static_cast<std::uint32_t>(vertices_.size()));
            const int count = point.x() == 0 ? 1 : segments;
            for (int j = 0; j < count; ++j) {
                const double angle = 2 * std::numbers::pi * j / segments;
                vertices_.emplace_back(axis.x() + point.x() * std::cos(angle), axis.y() + point.x() * std::sin(angle),
                                       point.y());
            }
        }
        const auto n = static_cast<std::uint32_t>(segments);
        for (std::size_t i = 0; i + 1 < profile.size(); ++i) {
            const bool pole_below = profile[i].x() == 0, pole_above = profile[i + 1].x() == 0;
            for (std::uint32_t j = 0; j < n; ++j) {
                const std::uint32_t k = (j + 1) % n;
                const std::uint32_t a = ring_start[i] + (pole_below ? 0 : j), b = ring_start[i] + (pole_below ? 0 : k);
                const std::uint32_t c = ring_start[i + 1] + (pole_above ? 0 : k);
                const std::uint32_t d = ring_start[i + 1] + (pole_above ? 0 : j);
                if (!pole_below) triangles_.push_back({a, b, c});
                if (!pole_above) triangles_.push_back({a, c, d});
            }
        }
    }

    void cylinder(const Vec2& axis, double z0, double z1, double radius, int segments = kRound) {
        const std::array<Vec2, 4> profile{Vec2(0, z0), Vec2(radius, z0), Vec2(radius, z1), Vec2(0, z1)};
        lathe(profile, segments, axis);
    }

    void ellipsoid(const Vec3& centre, double radius_xy, double radius_z, int segments = kSmallRound) {
        const int rings = segments / 2;
        std::vector<Vec2> profile;
        for (int i = 0; i <= rings; ++i) {
            const double polar = std::numbers::pi * i / rings;
            const double r = (i == 0 || i == rings) ? 0.0 : radius_xy * std::sin(polar);
            profile.emplace_back(r, centre.z() - radius_z * std::cos(polar));
        }
        lathe(profile, segments, centre.head<2>());
    }

    TriangleMesh mesh() const {
        TriangleMesh out;
        out.vertices.resize(3, static_cast<Eigen::Index>(vertices_.size()));
        for (std::size_t i = 0; i < vertices_.size(); ++i) {
            out.vertices.col(static_cast<Eigen::Index>(i)) = vertices_[i].cast<float>();
        }
        out.triangles.resize(3, static_cast<Eigen::Index>(triangles_.size()));
        for (std::size_t i = 0; i < triangles_.size(); ++i) {
            const auto& t = triangles_[i];
            out.triangles.col(static_cast<Eigen::Index>(i)) << t[0], t[1], t[2];
        }
        return out;
    }

private:
    std::vector<Vec3> vertices_;
    std::vector<std::array<std::uint32_t, 3>> triangles_;
};

// Resolved parameter values (defaults filled in) of one make_builtin call.
class Values {
public:
    explicit Values(const BuiltinParams& values) : values_(values) {}
    double operator[](std::string_view name) const {
        const auto it = values_.find(name);
        if (it == values_.end()) {
            throw std::logic_error("furniture: generator reads undeclared parameter " + std::string(name));
        }
        return it->second;
    }
    bool flag(std::string_view name) const { return (*this)[name] != 0; }

private:
    const BuiltinParams& values_;
};

// Office swivel chair: five-star base on casters, gas column, seat, reclined back, armrests.
void office_chair(Solids& s, const Values& p) {
    const double h = p["seat_height"], w = p["seat_width"], d = p["seat_depth"], t = p["seat_thickness"];
    const double tilt = radians(p["back_tilt_deg"]), radius = p["base_radius"];
    constexpr double kCaster = 0.025;
    for (int k = 0; k < 5; ++k) {
        const double angle = 2 * std::numbers::pi * k / 5;
        const Vec2 dir(std::cos(angle), std::sin(angle));
        s.ellipsoid(Vec3(radius * dir.x(), radius * dir.y(), kCaster), kCaster, kCaster);
        s.beam(Vec3(0, 0, 0.06), Vec3(radius * dir.x(), radius * dir.y(), 0.06), 0.02, 0.015);
    }
    s.cylinder(Vec2::Zero(), 0.04, 0.10, 0.045, kSmallRound);
    const double under_seat = h - t - 0.04;
    s.cylinder(Vec2::Zero(), 0.09, under_seat, 0.025, kSmallRound);
    s.box(Vec3(-0.10, -0.10, under_seat), Vec3(0.10, 0.10, h - t));
    s.box(Vec3(-d / 2, -w / 2, h - t), Vec3(d / 2, w / 2, h));

    // The back's front face runs through the seat's rear top edge; the support follows the same
    // line down into the seat.
    constexpr double kGap = 0.05;
    const Vec3 pivot(-d / 2 + 0.02, 0, h + kGap);
    s.leaning_board(pivot, p["back_width"] / 2, 0.05, (p["back_height"] - kGap) / std::cos(tilt), tilt);
    const double drop = t + kGap;
    s.leaning_board(pivot + Vec3(drop * std::tan(tilt), 0, -drop), 0.03, 0.02, drop + 0.15, tilt);

    if (p.flag("armrests")) {
        for (const double side : {-1.0, 1.0}) {
            s.box(Vec3(-0.05, side * (w / 2 - 0.08), h - t - 0.02), Vec3(0.0, side * (w / 2 + 0.035), h - t));
            s.box(Vec3(-0.05, side * (w / 2 + 0.005), h - t - 0.02), Vec3(0.0, side * (w / 2 + 0.035), h + 0.21));
            s.box(Vec3(-0.16, side * (w / 2 - 0.005), h + 0.20), Vec3(0.10, side * (w / 2 + 0.055), h + 0.23));
        }
    }
}

// Four-legged chair with side stretchers, two rear posts and a back board between them.
void four_leg_chair(Solids& s, const Values& p) {
    const double h = p["seat_height"], w = p["seat_width"], d = p["seat_depth"], t = p["seat_thickness"];
    const double leg = p["leg_size"], back = p["back_height"], tilt = radians(p["back_tilt_deg"]);
    s.box(Vec3(-d / 2, -w / 2, h - t), Vec3(d / 2, w / 2, h));
    for (const double y : {-w / 2, w / 2 - leg}) {
        for (const double x : {-d / 2, d / 2 - leg}) s.box(Vec3(x, y, 0), Vec3(x + leg, y + leg, h - t));
        s.box(Vec3(-d / 2 + leg, y + 0.2 * leg, 0.15), Vec3(d / 2 - leg, y + 0.8 * leg, 0.17));
        s.leaning_board(Vec3(-d / 2 + leg, y + leg / 2, h), leg / 2, leg, back / std::cos(tilt), tilt);
    }
    const double board_start = 0.5 * back;
    s.leaning_board(Vec3(-d / 2 + leg - board_start * std::tan(tilt), 0, h + board_start), w / 2 - leg, 0.02,
                    (back - board_start) / std::cos(tilt), tilt);
}

// Round stool on splayed legs with an optional ring of footrest bars.
void stool(Solids& s, const Values& p) {
    const double h = p["seat_height"], r = p["seat_diameter"] / 2, t = p["seat_thickness"];
    const auto legs = static_cast<int>(p["leg_count"]);
    const double top_radius = 0.7 * r, spread = (h - t) * std::tan(radians(p["splay_deg"]));
    s.cylinder(Vec2::Zero(), h - t, h, r);
    auto direction = [&](int k) {
        const double angle = 2 * std::numbers::pi * k / legs;
        return Vec2(std::cos(angle), std::sin(angle));
    };
    auto leg_point = [&](int k, double z) {
        const Vec2 xy = (top_radius + spread * (1 - z / (h - t))) * direction(k);
        return Vec3(xy.x(), xy.y(), z);
    };
    for (int k = 0; k < legs; ++k) s.strut(leg_point(k, 0), leg_point(k, h - t), direction(k), p["leg_size"] / 2);
    if (p.flag("footrest")) {
        const double z = 0.35 * (h - t);
        for (int k = 0; k < legs; ++k) s.beam(leg_point(k, z), leg_point(k + 1, z), 0.01, 0.01);
    }
}

// Upholstered armchair: seat block, full-width back and two arm blocks on short legs.
void armchair(Solids& s, const Values& p) {
    const double w = p["width"], d = p["depth"], lh = p["leg_height"], aw = p["arm_width"];
    for (const double x : {-d / 2 + 0.06, d / 2 - 0.06}) {
        for (const double y : {-w / 2 + 0.06, w / 2 - 0.06}) s.cylinder(Vec2(x, y), 0, lh + 0.01, 0.025, kSmallRound);
    }
    s.box(Vec3(-d / 2, -w / 2 + aw, lh), Vec3(d / 2, w / 2 - aw, p["seat_height"]));
    s.box(Vec3(-d / 2, -w / 2, lh), Vec3(-d / 2 + 0.2, w / 2, p["height"]));
    for (const double y : {-w / 2, w / 2 - aw}) s.box(Vec3(-d / 2, y, lh), Vec3(d / 2, y + aw, p["arm_height"]));
}

// Rectangular table: top, four square legs set in from the edges, optional apron.
void four_leg_table(Solids& s, const Values& p) {
    const double h = p["height"], length = p["length"], width = p["width"], top = h - p["top_thickness"];
    const double leg = p["leg_size"], inset = p["leg_inset"];
    const double lx = width / 2 - inset, ly = length / 2 - inset;
    s.box(Vec3(-width / 2, -length / 2, top), Vec3(width / 2, length / 2, h));
    for (const double x : {-lx, lx - leg}) {
        for (const double y : {-ly, ly - leg}) s.box(Vec3(x, y, 0), Vec3(x + leg, y + leg, top));
    }
    if (p.flag("apron")) {
        constexpr double kApron = 0.08, kBoard = 0.02;
        for (const double side : {-1.0, 1.0}) {
            s.box(Vec3(side * lx, -ly + leg, top - kApron), Vec3(side * (lx - kBoard), ly - leg, top));
            s.box(Vec3(-lx + leg, side * ly, top - kApron), Vec3(lx - leg, side * (ly - kBoard), top));
        }
    }
}

// Office desk: top on two full-height side panels, optional modesty panel and drawer pedestal.
void desk(Solids& s, const Values& p) {
    const double h = p["height"], w = p["width"], d = p["depth"], top = h - p["top_thickness"];
    const double panel = p["panel_thickness"];
    s.box(Vec3(-d / 2, -w / 2, top), Vec3(d / 2, w / 2, h));
    for (const double y : {-w / 2, w / 2 - panel}) s.box(Vec3(-d / 2 + 0.02, y, 0), Vec3(d / 2 - 0.02, y + panel, top));
    if (p.flag("modesty_panel")) {
        s.box(Vec3(-d / 2 + 0.05, -w / 2 + panel, top - 0.40), Vec3(-d / 2 + 0.05 + panel, w / 2 - panel, top));
    }
    if (p.flag("drawers")) {
        s.box(Vec3(-d / 2 + 0.10, w / 2 - panel - 0.42, 0.02), Vec3(d / 2 - 0.03, w / 2 - panel, top));
    }
}

// Round pedestal table, one solid of revolution: foot disc, flare, column and top.
void round_table(Solids& s, const Values& p) {
    const double h = p["height"], r = p["diameter"] / 2, top = h - p["top_thickness"];
    const double column = p["column_diameter"] / 2, foot = p["base_diameter"] / 2;
    const std::array<Vec2, 8> profile{Vec2(0, 0),          Vec2(foot, 0),  Vec2(foot, 0.015), Vec2(column, 0.06),
                                      Vec2(column, top), Vec2(r, top), Vec2(r, h),        Vec2(0, h)};
    s.lathe(profile, kRound);
}

// Wall segment along y, optionally with a door: a real opening between two jambs and a lintel.
void wall(Solids& s, const Values& p) {
    const double w = p["width"], h = p["height"], t = p["thickness"];
    if (!p.flag("door")) {
        s.box(Vec3(-t / 2, -w / 2, 0), Vec3(t / 2, w / 2, h));
        return;
    }
    constexpr double kMargin = 0.1;
    const double door = p["door_width"], centre = p["door_position"] * (w / 2 - kMargin - door / 2);
    const double left = centre - door / 2, right = centre + door / 2;
    s.box(Vec3(-t / 2, -w / 2, 0), Vec3(t / 2, left, h));
    s.box(Vec3(-t / 2, right, 0), Vec3(t / 2, w / 2, h));
    s.box(Vec3(-t / 2, left, p["door_height"]), Vec3(t / 2, right, h));
}

void box(Solids& s, const Values& p) {
    s.box(Vec3(-p["length"] / 2, -p["width"] / 2, 0), Vec3(p["length"] / 2, p["width"] / 2, p["height"]));
}

// A flat board the size of a chair back, standing or leaning: the classic VFH false positive.
void board(Solids& s, const Values& p) {
    s.leaning_board(Vec3::Zero(), p["width"] / 2, p["thickness"], p["height"], radians(p["lean_deg"]));
}

// Open shelf: two sides, evenly spaced boards (the lowest on the floor, the highest on top).
void shelf(Solids& s, const Values& p) {
    const double w = p["width"], d = p["depth"], h = p["height"], t = p["board_thickness"];
    const auto boards = static_cast<int>(p["boards"]);
    constexpr double kBack = 0.008;
    const double front_of_back = p.flag("back_panel") ? -d / 2 + kBack : -d / 2;
    for (const double y : {-w / 2, w / 2 - t}) s.box(Vec3(-d / 2, y, 0), Vec3(d / 2, y + t, h));
    for (int i = 0; i < boards; ++i) {
        const double z = (h - t) * i / (boards - 1);
        s.box(Vec3(front_of_back, -w / 2 + t, z), Vec3(d / 2, w / 2 - t, z + t));
    }
    if (p.flag("back_panel")) s.box(Vec3(-d / 2, -w / 2 + t, 0), Vec3(-d / 2 + kBack, w / 2 - t, h));
}

// Standing person of simple solids, proportions scaled to the height, facing +x.
void person(Solids& s, const Values& p) {
    const double h = p["height"], half_shoulders = p["shoulder_width"] / 2, depth = p["body_depth"];
    constexpr double kArm = 0.04;
    for (const double y : {-0.08, 0.08}) {
        s.box(Vec3(-0.06, y - 0.05, 0), Vec3(0.20, y + 0.05, 0.07));
        s.cylinder(Vec2(0, y), 0.05, 0.50 * h, 0.06, kSmallRound);
    }
    const double half_torso = half_shoulders - 2 * kArm;
    s.box(Vec3(-depth / 2, -half_torso, 0.47 * h), Vec3(depth / 2, half_torso, 0.82 * h));
    for (const double y : {-(half_shoulders - kArm), half_shoulders - kArm}) {
        s.cylinder(Vec2(0, y), 0.44 * h, 0.81 * h, kArm, kSmallRound);
    }
    const double head = 0.065 * h;
    s.cylinder(Vec2::Zero(), 0.81 * h, h - 1.5 * head, 0.05, kSmallRound);
    s.ellipsoid(Vec3(0, 0, h - head), 0.09, head);
}

// Hollow open-top bin: a tapered shell with a floor, one solid of revolution.
void waste_bin(Solids& s, const Values& p) {
    const double h = p["height"], t = p["wall_thickness"];
    const double top = p["top_diameter"] / 2, bottom = p["bottom_diameter"] / 2;
    const std::array<Vec2, 6> profile{Vec2(0, 0),           Vec2(bottom, 0),   Vec2(top, h),
                                      Vec2(top - t, h), Vec2(bottom - t, t), Vec2(0, t)};
    s.lathe(profile, kRound);
}

// Tapered pot filled with soil, a stem and an ellipsoid of foliage.
void plant_pot(Solids& s, const Values& p) {
    const double h = p["pot_height"], top = p["pot_diameter"] / 2, bottom = 0.75 * top;
    constexpr double kRim = 0.01, kSoil = 0.03;
    const double soil_radius = top - kRim - kSoil * (top - bottom) / h;
    const std::array<Vec2, 6> profile{Vec2(0, 0),           Vec2(bottom, 0),           Vec2(top, h),
                                      Vec2(top - kRim, h), Vec2(soil_radius, h - kSoil), Vec2(0, h - kSoil)};
    s.lathe(profile, kRound);
    const double plant = p["plant_height"], crown = 0.4 * plant, centre = h + plant - crown;
    s.cylinder(Vec2::Zero(), h - kSoil - 0.01, centre, 0.012, kSmallRound);
    s.ellipsoid(Vec3(0, 0, centre), p["foliage_diameter"] / 2, crown, kRound);
}

struct Param {
    ParamSpec spec;
    bool whole = false;  // a switch (0/1) or a count
};

Param length(std::string name, double value, double min, double max, std::string description) {
    return {{std::move(name), value, min, max, std::move(description)}, false};
}
Param whole(std::string name, double value, double min, double max, std::string description) {
    return {{std::move(name), value, min, max, std::move(description)}, true};
}

struct Generator {
    BuiltinType type;
    std::vector<bool> whole;
    std::function<void(Solids&, const Values&)> build;
};

Generator generator(std::string name, ObjectClass object_class, std::string description, std::vector<Param> params,
                    std::function<void(Solids&, const Values&)> build) {
    Generator g{{std::move(name), object_class, std::move(description), {}}, {}, std::move(build)};
    for (Param& param : params) {
        g.type.params.push_back(std::move(param.spec));
        g.whole.push_back(param.whole);
    }
    return g;
}

// Ranges are chosen so that every combination inside them builds (e.g. the widest door fits
// the narrowest wall), which is what lets random_params draw each parameter independently.
const std::vector<Generator>& generators() {
    static const std::vector<Generator> table = [] {
        using C = ObjectClass;
        std::vector<Generator> g;
        g.push_back(generator(
            "office_chair", C::chair, "swivel chair: five-star wheeled base, gas column, seat, reclined back",
            {length("seat_height", 0.47, 0.40, 0.55, "top of the seat above the floor (m)"),
             length("seat_width", 0.50, 0.42, 0.56, "seat width (m)"),
             length("seat_depth", 0.47, 0.40, 0.52, "seat depth, front to back (m)"),
             length("seat_thickness", 0.07, 0.05, 0.10, "seat cushion thickness (m)"),
             length("back_height", 0.55, 0.35, 0.75, "top of the back above the seat (m)"),
             length("back_width", 0.46, 0.36, 0.52, "back width (m)"),
             length("back_tilt_deg", 10, 0, 20, "backward lean of the back (deg)"),
             length("base_radius", 0.32, 0.26, 0.36, "centre of the base to a caster (m)"),
             whole("armrests", 1, 0, 1, "1 for armrests")},
            office_chair));
        g.push_back(generator(
            "four_leg_chair", C::chair, "four square legs with side stretchers, seat, back on two posts",
            {length("seat_height", 0.46, 0.42, 0.50, "top of the seat above the floor (m)"),
             length("seat_width", 0.44, 0.38, 0.50, "seat width (m)"),
             length("seat_depth", 0.44, 0.38, 0.50, "seat depth, front to back (m)"),
             length("seat_thickness", 0.03, 0.02, 0.06, "seat thickness (m)"),
             length("back_height", 0.42, 0.35, 0.55, "top of the back above the seat (m)"),
             length("back_tilt_deg", 6, 0, 15, "backward lean of the back (deg)"),
             length("leg_size", 0.035, 0.025, 0.05, "leg cross-section side (m)")},
            four_leg_chair));
        g.push_back(generator(
            "stool", C::chair, "round seat on splayed legs, optional footrest ring",
            {length("seat_height", 0.65, 0.45, 0.80, "top of the seat above the floor (m)"),
             length("seat_diameter", 0.34, 0.30, 0.40, "seat diameter (m)"),
             length("seat_thickness", 0.04, 0.03, 0.06, "seat thickness (m)"),
             whole("leg_count", 4, 3, 4, "number of legs"),
             length("leg_size", 0.03, 0.025, 0.04, "leg cross-section side (m)"),
             length("splay_deg", 5, 0, 10, "outward lean of the legs (deg)"),
             whole("footrest", 1, 0, 1, "1 for footrest bars between the legs")},
            stool));
        g.push_back(generator(
            "armchair", C::chair, "upholstered armchair: seat block, back and arms on short legs",
            {length("seat_height", 0.42, 0.38, 0.48, "top of the seat above the floor (m)"),
             length("width", 0.80, 0.65, 0.95, "overall width (m)"),
             length("depth", 0.78, 0.65, 0.90, "overall depth (m)"),
             length("height", 0.80, 0.70, 0.95, "top of the back above the floor (m)"),
             length("arm_height", 0.62, 0.55, 0.70, "top of the arms above the floor (m)"),
             length("arm_width", 0.15, 0.10, 0.22, "width of each arm (m)"),
             length("leg_height", 0.08, 0.03, 0.15, "height of the legs under the body (m)")},
            armchair));
        g.push_back(generator(
            "four_leg_table", C::table, "rectangular table on four square legs, optional apron",
            {length("height", 0.75, 0.70, 0.78, "top surface above the floor (m)"),
             length("length", 1.40, 0.80, 2.40, "long side, along y (m)"),
             length("width", 0.80, 0.60, 1.20, "short side, along x (m)"),
             length("top_thickness", 0.03, 0.02, 0.05, "table top thickness (m)"),
             length("leg_size", 0.05, 0.04, 0.08, "leg cross-section side (m)"),
             length("leg_inset", 0.04, 0.0, 0.15, "legs set in from the edges (m)"),
             whole("apron", 1, 0, 1, "1 for an apron frame under the top")},
            four_leg_table));
        g.push_back(generator(
            "desk", C::table, "office desk: top on two side panels, modesty panel, drawer pedestal",
            {length("height", 0.74, 0.72, 0.76, "top surface above the floor (m)"),
             length("width", 1.40, 1.00, 1.80, "width, along y (m)"),
             length("depth", 0.70, 0.60, 0.80, "depth, along x (m)"),
             length("top_thickness", 0.025, 0.02, 0.04, "desk top thickness (m)"),
             length("panel_thickness", 0.025, 0.018, 0.04, "side panel thickness (m)"),
             whole("modesty_panel", 1, 0, 1, "1 for a panel across the back"),
             whole("drawers", 0, 0, 1, "1 for a drawer pedestal on the +y side")},
            desk));
        g.push_back(generator(
            "round_table", C::table, "round top on a single column and foot disc",
            {length("height", 0.74, 0.70, 0.78, "top surface above the floor (m)"),
             length("diameter", 0.90, 0.60, 1.20, "top diameter (m)"),
             length("top_thickness", 0.03, 0.02, 0.05, "top thickness (m)"),
             length("column_diameter", 0.09, 0.06, 0.14, "column diameter (m)"),
             length("base_diameter", 0.50, 0.35, 0.60, "foot disc diameter (m)")},
            round_table));
        g.push_back(generator(
            "wall", C::other, "wall segment along y, optionally with a door opening",
            {length("width", 4.0, 1.2, 12.0, "length along y (m)"),
             length("height", 2.6, 2.2, 3.5, "height (m)"),
             length("thickness", 0.12, 0.08, 0.30, "thickness along x (m)"),
             whole("door", 0, 0, 1, "1 for a door opening"),
             length("door_width", 0.9, 0.7, 1.0, "door opening width (m)"),
             length("door_height", 2.0, 1.9, 2.1, "door opening height (m)"),
             length("door_position", 0, -1, 1, "door centre: -1 at the -y end, 0 centred, 1 at the +y end")},
            wall));
        g.push_back(generator("box", C::other, "closed cuboid (carton, cabinet, crate)",
                              {length("length", 0.5, 0.1, 1.5, "size along x (m)"),
                               length("width", 0.4, 0.1, 1.5, "size along y (m)"),
                               length("height", 0.4, 0.05, 1.5, "height (m)")},
                              box));
        g.push_back(generator("board", C::other, "flat board the size of a chair back, standing or leaning",
                              {length("width", 0.45, 0.35, 0.55, "width along y (m)"),
                               length("height", 0.50, 0.35, 0.70, "length up the board (m)"),
                               length("thickness", 0.02, 0.01, 0.05, "thickness (m)"),
                               length("lean_deg", 0, 0, 20, "backward lean (deg)")},
                              board));
        g.push_back(generator("shelf", C::other, "open shelf: two sides, evenly spaced boards, back panel",
                              {length("width", 0.8, 0.4, 1.6, "width along y (m)"),
                               length("depth", 0.35, 0.25, 0.45, "depth along x (m)"),
                               length("height", 1.8, 0.8, 2.2, "height (m)"),
                               whole("boards", 4, 2, 6, "horizontal boards, floor and top included"),
                               length("board_thickness", 0.018, 0.015, 0.03, "board thickness (m)"),
                               whole("back_panel", 1, 0, 1, "1 for a thin back panel")},
                              shelf));
        g.push_back(generator("person", C::other, "standing person of simple solids, facing +x",
                              {length("height", 1.75, 1.50, 1.95, "height (m)"),
                               length("shoulder_width", 0.44, 0.36, 0.50, "shoulder width (m)"),
                               length("body_depth", 0.24, 0.20, 0.32, "torso depth (m)")},
                              person));
        g.push_back(generator("waste_bin", C::other, "hollow open-top tapered bin",
                              {length("height", 0.35, 0.25, 0.70, "height (m)"),
                               length("top_diameter", 0.30, 0.20, 0.45, "diameter at the rim (m)"),
                               length("bottom_diameter", 0.25, 0.15, 0.45, "diameter at the floor (m)"),
                               length("wall_thickness", 0.008, 0.003, 0.02, "wall and floor thickness (m)")},
                              waste_bin));
        g.push_back(generator("plant_pot", C::other, "tapered pot with soil, stem and foliage",
                              {length("pot_height", 0.30, 0.15, 0.50, "pot height (m)"),
                               length("pot_diameter", 0.30, 0.15, 0.50, "pot diameter at the rim (m)"),
                               length("plant_height", 0.60, 0.20, 1.50, "top of the foliage above the rim (m)"),
                               length("foliage_diameter", 0.50, 0.20, 0.90, "foliage diameter (m)")},
                              plant_pot));
        return g;
    }();
    return table;
}

const Generator& find_generator(std::string_view type) {
    for (const Generator& g : generators()) {
        if (g.type.name == type) return g;
    }
    std::ostringstream message;
    message << "unknown builtin type '" << type << "' (known:";
    for (const Generator& g : generators()) message << ' ' << g.type.name;
    message << ')';
    throw std::invalid_argument(message.str());
}

std::string number(double value) {
    std::ostringstream out;
    out << value;
    return out.str();
}

// splitmix64: a counter-based stream, so each parameter's draw depends only on (seed, type, index).
std::uint64_t mix(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ULL;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
    return x ^ (x >> 31);
}

std::uint64_t name_hash(std::string_view name) {
    std::uint64_t hash = 0xCBF29CE484222325ULL;  // FNV-1a
    for (const char c : name) hash = (hash ^ static_cast<unsigned char>(c)) * 0x100000001B3ULL;
    return hash;
}

}  // namespace

std::string_view class_name(ObjectClass object_class) {
    switch (object_class) {
        case ObjectClass::chair: return "chair";
        case ObjectClass::table: return "table";
        case ObjectClass::other: return "other";
    }
    return "other";
}

std::optional<ObjectClass> parse_object_class(std::string_view text) {
    for (const ObjectClass c : {ObjectClass::chair, ObjectClass::table, ObjectClass::other}) {
        if (class_name(c) == text) return c;
    }
    return std::nullopt;
}

const std::vector<BuiltinType>& builtin_types() {
    static const std::vector<BuiltinType> types = [] {
        std::vector<BuiltinType> out;
        for (const Generator& g : generators()) out.push_back(g.type);
        return out;
    }();
    return types;
}

const BuiltinType* find_builtin(std::string_view name) {
    for (const BuiltinType& type : builtin_types()) {
        if (type.name == name) return &type;
    }
    return nullptr;
}

TriangleMesh make_builtin(std::string_view type, const BuiltinParams& params) {
    const Generator& g = find_generator(type);
    for (const auto& param : params) {
        // Named copies rather than a structured binding: clang 14 cannot capture bindings in lambdas.
        const std::string& name = param.first;
        const double value = param.second;
        const auto& specs = g.type.params;
        const auto spec = std::find_if(specs.begin(), specs.end(), [&](const ParamSpec& s) { return s.name == name; });
        if (spec == specs.end()) {
            std::string known;
            for (const ParamSpec& s : specs) known += " " + s.name;
            throw std::invalid_argument(g.type.name + ": unknown parameter '" + name + "' (parameters:" + known + ")");
        }
        const std::string what = g.type.name + ": parameter '" + name + "' = " + number(value);
        if (!std::isfinite(value) || value < spec->min || value > spec->max) {
            throw std::invalid_argument(what + " is outside [" + number(spec->min) + ", " + number(spec->max) + "]");
        }
        if (g.whole[static_cast<std::size_t>(spec - specs.begin())] && value != std::round(value)) {
            throw std::invalid_argument(what + " must be a whole number");
        }
    }
    BuiltinParams resolved = params;
    for (const ParamSpec& spec : g.type.params) resolved.emplace(spec.name, spec.default_value);
    Solids solids;
    g.build(solids, Values(resolved));
    return place_mesh(solids.mesh(), MeshPlacement{});
}

BuiltinParams random_params(std::string_view type, std::uint64_t seed) {
    const Generator& g = find_generator(type);
    const std::uint64_t stream = mix(seed) ^ name_hash(type);
    BuiltinParams out;
    for (std::size_t i = 0; i < g.type.params.size(); ++i) {
        const ParamSpec& spec = g.type.params[i];
        const double u = static_cast<double>(mix(stream + i) >> 11) * 0x1.0p-53;  // [0, 1)
        double value;
        if (g.whole[i]) {
            value = std::floor(spec.min + u * (spec.max - spec.min + 1));
        } else {
            // Millimetre (or millidegree) steps keep scene files readable.
            value = std::round((spec.min + u * (spec.max - spec.min)) * 1000) / 1000;
        }
        out.emplace(spec.name, std::clamp(value, spec.min, spec.max));
    }
    return out;
}

}  // namespace vpod::scanner
