#include "vpod/scanner/scanner.hpp"

#include "scanner_random.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod::scanner {

namespace {

constexpr float kDegToRad = std::numbers::pi_v<float> / 180.0f;
// The cloud is allocated for one return per ray: 16 bytes each, 320 MB at this cap.
constexpr double kMaxRays = 2e7;
constexpr float kFloorHalfWidth = 1000.0f;
// Rays per Embree packet; a scan line is cut into packets of neighbouring, coherent rays.
constexpr int kPacket = 16;

// Draw numbers of a ray's random stream (see CounterRng).
// Rejection draws (normal pairs, disc points) use 2 * CounterRng::kTries numbers each.
enum Draw : std::uint32_t {
    kJitter = 0,         // azimuth and tilt jitter
    kProbe = 64,         // where in the beam cone the edge probe goes
    kRangeNoise = 128,
    kDropout = 192,
    kMixed,
    kMixFraction,
};
static_assert(2 * detail::CounterRng::kTries <= kProbe - kJitter);

void require(bool ok, const char* field, const char* condition) {
    if (!ok) throw std::invalid_argument(std::string("sensor: ") + field + " " + condition);
}

struct Grid {
    std::size_t azimuths, lines;
};

// Both ends of each range are included while they fit; the small slack keeps 270 / 0.25 at
// 1081 columns despite float rounding.
std::size_t steps(double span, double step) {
    return static_cast<std::size_t>(std::floor(span / step + 1e-6)) + 1;
}

Grid grid_of(const SensorModel& s) {
    if (s.projection == Projection::pinhole) return {s.columns, s.rows};
    // A full turn would end on its first azimuth again.
    std::size_t azimuths = steps(s.fov_deg, s.step_deg);
    if (s.fov_deg == 360 && azimuths > 1 && double(azimuths - 1) * s.step_deg >= 360 - 1e-4) --azimuths;
    return {azimuths, steps(double(s.tilt_max_deg) - s.tilt_min_deg, s.tilt_step_deg)};
}

void check_embree(RTCDevice device, const char* what) {
    const RTCError error = rtcGetDeviceError(device);
    if (error == RTC_ERROR_NONE) return;
    if (error == RTC_ERROR_OUT_OF_MEMORY) throw std::bad_alloc();
    throw std::runtime_error(std::string("Embree failed to ") + what + " (error " +
                             std::to_string(int(error)) + ")");
}

// VPOD_EMBREE_CONFIG, when set, is Embree's device configuration ("isa=avx2"): CI runs the
// tests on each of Embree's code paths whatever the machine's CPU.
RTCDevice new_embree_device() {
    const char* config = std::getenv("VPOD_EMBREE_CONFIG");
    const RTCDevice device = rtcNewDevice(config);
    if (!device)
        throw std::runtime_error(std::string("Embree failed to create a device") +
                                 (config ? std::string(" (VPOD_EMBREE_CONFIG=") + config + ")" : ""));
    return device;
}

bool within_bounds(const Eigen::Vector3f& p) {
    return p.cwiseAbs().maxCoeff() <= max_scan_coordinate;
}

void fill_lane(RTCRayHit16& packet, int lane, const Eigen::Vector3f& origin,
               const Eigen::Vector3f& direction, float far) {
    RTCRay16& ray = packet.ray;
    ray.org_x[lane] = origin.x();
    ray.org_y[lane] = origin.y();
    ray.org_z[lane] = origin.z();
    ray.dir_x[lane] = direction.x();
    ray.dir_y[lane] = direction.y();
    ray.dir_z[lane] = direction.z();
    ray.tnear[lane] = 0;
    ray.tfar[lane] = far;
    ray.time[lane] = 0;
    ray.mask[lane] = std::numeric_limits<unsigned>::max();
    ray.id[lane] = 0;
    ray.flags[lane] = 0;
    packet.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
    packet.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
}

// A lane past the end of the scan line: a finite ray that every Embree path skips. The valid
// mask alone is not enough: without native 16-wide kernels (AVX2, SSE) Embree splits the packet
// and keeps every lane with tnear <= tfar, and its assertions abort on a lane of garbage.
void mask_lane(RTCRayHit16& packet, int lane, const Eigen::Vector3f& origin) {
    fill_lane(packet, lane, origin, Eigen::Vector3f::UnitX(), -1);
}

}  // namespace

void validate(const SensorModel& s) {
    require(s.position.allFinite(), "position", "must be finite");
    require(within_bounds(s.position), "position", "must lie within +-1e6 m on each axis");
    require(s.projection == Projection::nodding || s.projection == Projection::spherical ||
                s.projection == Projection::pinhole,
            "projection", "must be nodding, spherical or pinhole");
    const std::array<std::pair<float, const char*>, 20> values{{
        {s.yaw_deg, "yaw_deg"},
        {s.hfov_deg, "hfov_deg"},
        {s.vfov_deg, "vfov_deg"},
        {s.pitch_deg, "pitch_deg"},
        {s.range_noise_quadratic, "range_noise_quadratic"},
        {s.inverse_range_step, "inverse_range_step"},
        {s.fov_deg, "fov_deg"},
        {s.step_deg, "step_deg"},
        {s.tilt_min_deg, "tilt_min_deg"},
        {s.tilt_max_deg, "tilt_max_deg"},
        {s.tilt_step_deg, "tilt_step_deg"},
        {s.min_range, "min_range"},
        {s.max_range, "max_range"},
        {s.range_noise_sigma, "range_noise_sigma"},
        {s.angular_jitter_deg, "angular_jitter_deg"},
        {s.beam_divergence_deg, "beam_divergence_deg"},
        {s.mixed_pixel_probability, "mixed_pixel_probability"},
        {s.mixed_pixel_min_gap, "mixed_pixel_min_gap"},
        {s.dropout_probability, "dropout_probability"},
        {s.max_incidence_deg, "max_incidence_deg"},
    }};
    for (const auto& [value, name] : values) require(std::isfinite(value), name, "must be finite");
    require(s.fov_deg > 0 && s.fov_deg <= 360, "fov_deg", "must be in (0, 360]");
    require(s.step_deg > 0, "step_deg", "must be > 0");
    require(s.tilt_step_deg > 0, "tilt_step_deg", "must be > 0");
    require(s.tilt_min_deg >= -90 && s.tilt_max_deg <= 90, "tilt_min_deg/tilt_max_deg",
            "must lie in [-90, 90]");
    require(s.tilt_min_deg <= s.tilt_max_deg, "tilt_min_deg", "must be <= tilt_max_deg");
    // Beyond 170 deg a pinhole image plane stretches without bound.
    require(s.hfov_deg > 0 && s.hfov_deg <= 170, "hfov_deg", "must be in (0, 170]");
    require(s.vfov_deg > 0 && s.vfov_deg <= 170, "vfov_deg", "must be in (0, 170]");
    require(s.columns >= 1, "columns", "must be >= 1");
    require(s.rows >= 1, "rows", "must be >= 1");
    require(s.pitch_deg >= -90 && s.pitch_deg <= 90, "pitch_deg", "must lie in [-90, 90]");
    require(s.min_range >= 0, "min_range", "must be >= 0");
    require(s.max_range > s.min_range, "max_range", "must be > min_range");
    require(s.range_noise_sigma >= 0, "range_noise_sigma", "must be >= 0");
    require(s.range_noise_quadratic >= 0, "range_noise_quadratic", "must be >= 0");
    require(s.inverse_range_step >= 0, "inverse_range_step", "must be >= 0");
    require(s.angular_jitter_deg >= 0, "angular_jitter_deg", "must be >= 0");
    require(s.beam_divergence_deg >= 0 && s.beam_divergence_deg <= 10, "beam_divergence_deg",
            "must be in [0, 10]");
    require(s.mixed_pixel_probability >= 0 && s.mixed_pixel_probability <= 1,
            "mixed_pixel_probability", "must be in [0, 1]");
    require(s.mixed_pixel_min_gap >= 0, "mixed_pixel_min_gap", "must be >= 0");
    require(s.dropout_probability >= 0 && s.dropout_probability <= 1, "dropout_probability",
            "must be in [0, 1]");
    require(s.max_incidence_deg > 0 && s.max_incidence_deg <= 90, "max_incidence_deg",
            "must be in (0, 90]");
    // Both grids are checked: a camera's laser fields may be anything valid, and the reverse.
    const Grid laser = grid_of([&] {
        SensorModel as_laser = s;
        as_laser.projection = Projection::nodding;
        return as_laser;
    }());
    require(double(laser.azimuths) * double(laser.lines) <= kMaxRays, "step_deg/tilt_step_deg",
            "give more than 20 million rays");
    require(double(s.columns) * double(s.rows) <= kMaxRays, "columns/rows", "give more than 20 million rays");
}

std::size_t ray_count(const SensorModel& sensor) {
    const Grid grid = grid_of(sensor);
    return grid.azimuths * grid.lines;
}

float sample_spacing_m(const SensorModel& sensor, float range_m) {
    const bool pinhole = sensor.projection == Projection::pinhole;
    const float across = pinhole ? sensor.hfov_deg / static_cast<float>(sensor.columns) : sensor.step_deg;
    const float along = pinhole ? sensor.vfov_deg / static_cast<float>(sensor.rows) : sensor.tilt_step_deg;
    constexpr float kRadiansPerDegree = std::numbers::pi_v<float> / 180;
    return range_m * std::sqrt(across * along) * kRadiansPerDegree;
}

std::string_view projection_name(Projection projection) {
    switch (projection) {
        case Projection::nodding: return "nodding";
        case Projection::spherical: return "spherical";
        case Projection::pinhole: return "pinhole";
    }
    return "nodding";
}

std::optional<Projection> parse_projection(std::string_view name) {
    for (const Projection p : {Projection::nodding, Projection::spherical, Projection::pinhole})
        if (projection_name(p) == name) return p;
    return std::nullopt;
}

struct ScanWorld::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    std::vector<std::uint32_t> labels;  // by Embree geometry id
    std::size_t triangles = 0;

    Impl() {
        device = new_embree_device();
        scene = rtcNewScene(device);
        check_embree(device, "create a scene");
        rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
        // Watertight triangle tests: a ray through a shared edge or vertex of a closed mesh
        // must not leak through to what lies behind it.
        rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    }
    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        rtcReleaseDevice(device);
    }
    Impl(const Impl&) = delete;
    Impl& operator=(const Impl&) = delete;

    void add(const Eigen::Matrix3Xf& vertices,
             const Eigen::Matrix<std::uint32_t, 3, Eigen::Dynamic>& triangle_indices,
             std::uint32_t label) {
        const RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        check_embree(device, "create a geometry");
        auto* vertex_buffer = static_cast<float*>(
            rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                    3 * sizeof(float), static_cast<std::size_t>(vertices.cols())));
        auto* index_buffer = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
            geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t),
            static_cast<std::size_t>(triangle_indices.cols())));
        if (!vertex_buffer || !index_buffer) {
            rtcReleaseGeometry(geometry);
            check_embree(device, "allocate a mesh buffer");
            throw std::bad_alloc();
        }
        std::copy_n(vertices.data(), vertices.size(), vertex_buffer);
        std::copy_n(triangle_indices.data(), triangle_indices.size(), index_buffer);
        rtcCommitGeometry(geometry);
        rtcAttachGeometryByID(scene, geometry, static_cast<unsigned>(labels.size()));
        rtcReleaseGeometry(geometry);
        check_embree(device, "add a mesh");
        labels.push_back(label);
        triangles += static_cast<std::size_t>(triangle_indices.cols());
    }
};

ScanWorld::ScanWorld(std::span<const LabeledMesh> objects, bool with_floor)
    : impl_(std::make_unique<Impl>()) {
    for (std::size_t i = 0; i < objects.size(); ++i) {
        const TriangleMesh& mesh = objects[i].mesh;
        const std::string which = "ScanWorld: object " + std::to_string(i);
        if (!mesh.vertices.allFinite())
            throw std::invalid_argument(which + ": a vertex is not finite");
        if (mesh.vertex_count() > 0 && mesh.vertices.cwiseAbs().maxCoeff() > max_scan_coordinate)
            throw std::invalid_argument(which + ": a vertex lies beyond +-1e6 m");
        if (mesh.triangle_count() == 0) continue;
        if (mesh.triangles.maxCoeff() >= mesh.vertex_count())
            throw std::invalid_argument(which + ": a triangle index is outside the vertex list");
        impl_->add(mesh.vertices, mesh.triangles, objects[i].label);
    }
    if (with_floor) {
        const float w = kFloorHalfWidth;
        Eigen::Matrix3Xf corners(3, 4);
        corners << -w, w, w, -w, -w, -w, w, w, 0, 0, 0, 0;
        Eigen::Matrix<std::uint32_t, 3, Eigen::Dynamic> quad(3, 2);
        quad << 0, 0, 1, 2, 2, 3;
        impl_->add(corners, quad, 0);
    }
    rtcCommitScene(impl_->scene);
    check_embree(impl_->device, "build the scene");
}

ScanWorld::~ScanWorld() = default;
ScanWorld::ScanWorld(ScanWorld&&) noexcept = default;
ScanWorld& ScanWorld::operator=(ScanWorld&&) noexcept = default;

std::size_t ScanWorld::triangle_count() const noexcept { return impl_ ? impl_->triangles : 0; }

std::optional<RayHit> ScanWorld::first_hit(const Eigen::Vector3f& origin,
                                           const Eigen::Vector3f& direction, float min_range,
                                           float max_range) const {
    if (!impl_) throw std::invalid_argument("ScanWorld::first_hit: the world was moved from");
    if (!origin.allFinite() || !direction.allFinite() || direction.squaredNorm() == 0)
        throw std::invalid_argument("ScanWorld::first_hit: origin and direction must be finite "
                                    "and the direction non-zero");
    if (!within_bounds(origin))
        throw std::invalid_argument("ScanWorld::first_hit: the origin lies beyond +-1e6 m");
    if (!(min_range >= 0) || !(max_range >= min_range))
        throw std::invalid_argument("ScanWorld::first_hit: need 0 <= min_range <= max_range");
    // Unit direction: Embree's t is then the range in metres.
    const Eigen::Vector3f d = direction.normalized();
    RTCRayHit query{};
    query.ray = {origin.x(), origin.y(), origin.z(), min_range,
                 d.x(),      d.y(),      d.z(),      0,
                 max_range,  std::numeric_limits<unsigned>::max(), 0, 0};
    query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    query.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcIntersect1(impl_->scene, &context, &query);
    if (query.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    return RayHit{query.ray.tfar, impl_->labels[query.hit.geomID]};
}

Viewpoint sensor_viewpoint(const SensorModel& sensor) {
    Viewpoint viewpoint;
    viewpoint.origin = sensor.position.cast<double>();
    const double pitch = sensor.projection == Projection::pinhole ? double(sensor.pitch_deg) : 0.0;
    // Looking down (negative pitch) turns +x towards -z: a positive turn about y.
    viewpoint.orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(double(sensor.yaw_deg) * std::numbers::pi / 180.0,
                                             Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(-pitch * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()));
    return viewpoint;
}

namespace {

// sin and cos of a small angle (jitter, beam offsets) by Taylor series: error below 1e-12 for
// |x| < 0.05 rad, where a libm call per ray would cost more than the ray cast itself.
void small_sincos(float x, float& sine, float& cosine) {
    if (std::abs(x) >= 0.05f) {
        sine = std::sin(x);
        cosine = std::cos(x);
        return;
    }
    const float x2 = x * x;
    sine = x * (1 - x2 / 6 * (1 - x2 / 20));
    cosine = 1 - x2 / 2 * (1 - x2 / 12 * (1 - x2 / 30));
}

// The unit vector at (nominal + offset) angles, from the nominal angles' sines and cosines.
struct Angle {
    float cos, sin;
    Angle turned(float offset) const {
        float s, c;
        small_sincos(offset, s, c);
        return {cos * c - sin * s, sin * c + cos * s};
    }
};

Eigen::Vector3f turned_by(const Eigen::Vector3f& v, Angle yaw) {
    return {v.x() * yaw.cos - v.y() * yaw.sin, v.x() * yaw.sin + v.y() * yaw.cos, v.z()};
}

Angle angle(double degrees) {
    const double radians = degrees * std::numbers::pi / 180.0;
    return {float(std::cos(radians)), float(std::sin(radians))};
}

// What the rays of one sweep share.
struct Sweep {
    RTCScene scene;
    const std::vector<std::uint32_t>& labels;
    const SensorModel& sensor;
    std::size_t columns;          // rays per scan line
    std::vector<Angle> azimuths;  // lasers: nominal azimuth per column
    std::vector<float> image_y;   // pinhole: image-plane y (left) per column, at unit focal length
    Angle yaw, pitch;
    float jitter, cone, min_cos_incidence;
    bool probe;
};

// The nominal elevation of one scan line: the lasers' tilt, or a camera row's image-plane z.
struct Line {
    Angle tilt;
    float image_z;
};

Line line_of(const SensorModel& s, std::size_t line) {
    if (s.projection != Projection::pinhole)
        return {angle(double(s.tilt_min_deg) + double(line) * s.tilt_step_deg), 0};
    const double half = std::tan(0.5 * double(s.vfov_deg) * std::numbers::pi / 180.0);
    return {{1, 0}, float(half * (1 - 2 * (double(line) + 0.5) / s.rows))};
}

// A ray's unit direction in the world frame, offset by small angles from its nominal one
// (radians: along the azimuth, along the tilt), and the measured value per metre of range:
// 1 for the lasers, the cosine to the optical axis for a camera (its depth per range).
struct Ray {
    Eigen::Vector3f direction;
    float measure_per_range;
};

Ray ray(const Sweep& sweep, const Line& line, std::size_t column, float along_azimuth, float along_tilt) {
    switch (sweep.sensor.projection) {
        case Projection::nodding: {
            // The horizontal line direction (cos a, sin a, 0) pitched about the sensor's y axis.
            const Angle a = sweep.azimuths[column].turned(along_azimuth), t = line.tilt.turned(along_tilt);
            return {turned_by({a.cos * t.cos, a.sin, a.cos * t.sin}, sweep.yaw), 1};
        }
        case Projection::spherical: {
            const Angle a = sweep.azimuths[column].turned(along_azimuth), t = line.tilt.turned(along_tilt);
            return {turned_by({t.cos * a.cos, t.cos * a.sin, t.sin}, sweep.yaw), 1};
        }
        case Projection::pinhole: break;
    }
    // Camera frame x forward, y left, z up; pitched about y, then turned by the heading.
    const Eigen::Vector3f camera(1, sweep.image_y[column] + along_azimuth, line.image_z + along_tilt);
    const float length = camera.norm();
    const Angle p = sweep.pitch;
    const Eigen::Vector3f pitched(camera.x() * p.cos - camera.z() * p.sin, camera.y(),
                                  camera.x() * p.sin + camera.z() * p.cos);
    return {turned_by(pitched / length, sweep.yaw), 1 / length};
}

// A coherent 16-ray packet, then each ray that missed once more on its own. Embree 3.13.5's
// coherent packet traversal loses a few rays that rtcIntersect1 hits (a closed room leaked 5
// of 174,041 near +-90 deg azimuth); incoherent packets are exact but 1.7x slower here.
void intersect(RTCScene scene, RTCIntersectContext& coherent,
               const std::array<int, kPacket>& valid, RTCRayHit16& packet) {
    rtcIntersect16(valid.data(), scene, &coherent, &packet);
    RTCIntersectContext single;
    rtcInitIntersectContext(&single);
    for (std::size_t lane = 0; lane < kPacket; ++lane) {
        if (!valid[lane] || packet.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID) continue;
        RTCRayHit ray = rtcGetRayHitFromRayHitN(reinterpret_cast<RTCRayHitN*>(&packet), kPacket,
                                                unsigned(lane));
        rtcIntersect1(scene, &single, &ray);
        if (ray.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        packet.ray.tfar[lane] = ray.ray.tfar;
        packet.hit.Ng_x[lane] = ray.hit.Ng_x;
        packet.hit.Ng_y[lane] = ray.hit.Ng_y;
        packet.hit.Ng_z[lane] = ray.hit.Ng_z;
        packet.hit.geomID[lane] = ray.hit.geomID;
    }
}

// Casts one scan line and writes its returns, in azimuth order, from points (3 floats each)
// and labels; returns how many. Each ray: the main beam and (when mixed pixels are on) an
// edge probe inside the beam cone, both in 16-wide packets; then dropout, the incidence cut,
// mixing, range noise and the range gate. Rays start at the sensor, not at min_range: a
// surface too close blinds the laser rather than letting it see through.
std::size_t scan_line(const Sweep& sweep, std::size_t line, float* points,
                      std::uint32_t* labels) {
    const SensorModel& s = sweep.sensor;
    const std::size_t columns = sweep.columns;
    const Line nominal = line_of(s, line);
    const Eigen::Vector3f origin = s.position;

    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;

    std::size_t written = 0;
    for (std::size_t first = 0; first < columns; first += kPacket) {
        const int lanes = int(std::min<std::size_t>(kPacket, columns - first));
        RTCRayHit16 main_rays, probe_rays;
        alignas(64) std::array<int, kPacket> valid{};
        std::array<Eigen::Vector3f, kPacket> directions;
        std::array<float, kPacket> measure_per_range;
        for (int lane = 0; lane < lanes; ++lane) {
            const std::size_t column = first + std::size_t(lane);
            const detail::CounterRng rng(s.seed, line * columns + column);
            float jitter_azimuth = 0, jitter_tilt = 0;
            if (sweep.jitter > 0) {
                rng.normal_pair(kJitter, jitter_azimuth, jitter_tilt);
                jitter_azimuth *= sweep.jitter;
                jitter_tilt *= sweep.jitter;
            }
            const Ray main = ray(sweep, nominal, column, jitter_azimuth, jitter_tilt);
            directions[std::size_t(lane)] = main.direction;
            measure_per_range[std::size_t(lane)] = main.measure_per_range;
            // A camera's far gate is on depth: its rays off the axis reach farther.
            const float far = s.max_range / main.measure_per_range;
            fill_lane(main_rays, lane, origin, main.direction, far);
            valid[std::size_t(lane)] = -1;
            if (sweep.probe) {
                float u, v;
                rng.disc_point(kProbe, u, v);
                fill_lane(probe_rays, lane, origin,
                          ray(sweep, nominal, column, jitter_azimuth + sweep.cone * u,
                              jitter_tilt + sweep.cone * v)
                              .direction,
                          far);
            }
        }
        for (int lane = lanes; lane < kPacket; ++lane) {
            mask_lane(main_rays, lane, origin);
            if (sweep.probe) mask_lane(probe_rays, lane, origin);
        }
        intersect(sweep.scene, context, valid, main_rays);
        if (sweep.probe) intersect(sweep.scene, context, valid, probe_rays);

        for (int lane = 0; lane < lanes; ++lane) {
            const unsigned geometry = main_rays.hit.geomID[lane];
            if (geometry == RTC_INVALID_GEOMETRY_ID) continue;
            const std::size_t column = first + std::size_t(lane);
            const detail::CounterRng rng(s.seed, line * columns + column);
            if (rng.uniform(kDropout) < s.dropout_probability) continue;
            const Eigen::Vector3f& d = directions[std::size_t(lane)];
            const Eigen::Vector3f normal(main_rays.hit.Ng_x[lane], main_rays.hit.Ng_y[lane],
                                         main_rays.hit.Ng_z[lane]);
            if (std::abs(d.dot(normal)) < sweep.min_cos_incidence * normal.norm()) continue;

            float range = main_rays.ray.tfar[lane];
            std::uint32_t label = sweep.labels[geometry];
            if (sweep.probe && probe_rays.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID) {
                const float background = probe_rays.ray.tfar[lane];
                if (std::abs(background - range) > s.mixed_pixel_min_gap &&
                    rng.uniform(kMixed) < s.mixed_pixel_probability) {
                    const float mixed = range + rng.uniform(kMixFraction) * (background - range);
                    if (std::abs(mixed - background) < std::abs(mixed - range))
                        label = sweep.labels[probe_rays.hit.geomID[lane]];
                    range = mixed;
                }
            }
            const float per_range = measure_per_range[std::size_t(lane)];
            float measured = range * per_range;
            const float sigma = s.range_noise_sigma + s.range_noise_quadratic * measured * measured;
            if (sigma > 0) {
                float noise, unused;
                rng.normal_pair(kRangeNoise, noise, unused);
                measured += sigma * noise;
            }
            if (s.inverse_range_step > 0 && measured > 0) {
                const float steps = std::round(1 / (measured * s.inverse_range_step));
                if (steps < 1) continue;  // beyond the farthest depth the steps can tell
                measured = 1 / (steps * s.inverse_range_step);
            }
            if (measured < s.min_range || measured > s.max_range) continue;
            const Eigen::Vector3f point = origin + (measured / per_range) * d;
            std::copy_n(point.data(), 3, points + 3 * written);
            labels[written++] = label;
        }
    }
    return written;
}

}  // namespace

Scan scan(const ScanWorld& world, const SensorModel& sensor) {
    if (!world.impl_) throw std::invalid_argument("scan: the world was moved from");
    validate(sensor);
    const Grid grid = grid_of(sensor);
    const ScanWorld::Impl& impl = *world.impl_;
    Sweep sweep{impl.scene,
                impl.labels,
                sensor,
                grid.azimuths,
                {},
                {},
                angle(sensor.yaw_deg),
                angle(sensor.pitch_deg),
                sensor.angular_jitter_deg * kDegToRad,
                0.5f * sensor.beam_divergence_deg * kDegToRad,
                std::cos(sensor.max_incidence_deg * kDegToRad),
                sensor.mixed_pixel_probability > 0 && sensor.beam_divergence_deg > 0};
    if (sensor.projection == Projection::pinhole) {
        // Pixel centres, the image's left edge (+y) first; the edges lie at +-hfov/2.
        const double half = std::tan(0.5 * double(sensor.hfov_deg) * std::numbers::pi / 180.0);
        sweep.image_y.reserve(grid.azimuths);
        for (std::size_t column = 0; column < grid.azimuths; ++column)
            sweep.image_y.push_back(float(half * (1 - 2 * (double(column) + 0.5) / sensor.columns)));
    } else {
        sweep.azimuths.reserve(grid.azimuths);
        for (std::size_t column = 0; column < grid.azimuths; ++column)
            sweep.azimuths.push_back(angle(-0.5 * sensor.fov_deg + double(column) * sensor.step_deg));
    }

    // Each line writes into its own slice of the cloud (room for a return per ray); the
    // slices are then closed up in line order, so the cloud is the same on any number of
    // threads. Pages of rays without a return are never touched: fresh memory is costly here.
    Scan result;
    result.rays_cast = grid.azimuths * grid.lines;
    PointCloud& cloud = result.cloud;
    cloud.points.resize(3, Eigen::Index(result.rays_cast));
    cloud.label.resize(result.rays_cast);
    std::vector<std::size_t> counts(grid.lines);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, grid.lines),
                      [&](const tbb::blocked_range<std::size_t>& lines) {
                          for (std::size_t line = lines.begin(); line != lines.end(); ++line) {
                              const std::size_t slot = line * grid.azimuths;
                              counts[line] = scan_line(sweep, line, cloud.points.data() + 3 * slot,
                                                       cloud.label.data() + slot);
                          }
                      });
    std::size_t total = 0;
    for (std::size_t line = 0; line < grid.lines; ++line) {
        const std::size_t slot = line * grid.azimuths;
        std::memmove(cloud.points.data() + 3 * total, cloud.points.data() + 3 * slot,
                     sizeof(float) * 3 * counts[line]);
        std::memmove(cloud.label.data() + total, cloud.label.data() + slot,
                     sizeof(std::uint32_t) * counts[line]);
        total += counts[line];
    }
    // Shrinking keeps the storage in place (Eigen reallocs, and realloc shrinks in place).
    cloud.points.conservativeResize(3, Eigen::Index(total));
    cloud.label.resize(total);
    cloud.label.shrink_to_fit();
    cloud.width = static_cast<std::uint32_t>(total);
    cloud.height = 1;
    cloud.viewpoint = sensor_viewpoint(sensor);

    // Labels come in long runs along a line: one map update per run.
    const std::vector<std::uint32_t>& labels = cloud.label;
    for (std::size_t i = 0, run = 0; i < total; i = run) {
        for (run = i + 1; run < total && labels[run] == labels[i];) ++run;
        result.points_per_label[labels[i]] += run - i;
    }
    return result;
}

}  // namespace vpod::scanner
