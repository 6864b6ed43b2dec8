#include "vpod/kernels/occlusion.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod {
namespace {

// Rays per task: ~1 us of tracing per 16-ray packet, so 1,024 rays keep tasks near 60 us.
constexpr std::size_t kRayGrain = 1024;
constexpr std::size_t kPacket = 16;
// Instance mask bits: bit 0 is the background, clusters share bits 1..31 by id mod 31.
constexpr unsigned kMaskBits = 31;
constexpr std::size_t kMaxClusters = std::size_t{1} << 24;

bool within_bounds(const Eigen::Vector3f& p) { return p.cwiseAbs().maxCoeff() <= max_occlusion_coordinate; }

void check_params(const OcclusionParams& params, const Eigen::Vector3f& viewpoint, const char* who) {
    if (!(params.cone_half_angle_deg > 0.0f && params.cone_half_angle_deg <= 10.0f))
        throw std::invalid_argument(std::string(who) + ": cone_half_angle_deg must be in (0, 10], got " +
                                    std::to_string(params.cone_half_angle_deg));
    if (!(params.min_gap >= 0.0f) || !std::isfinite(params.min_gap))
        throw std::invalid_argument(std::string(who) + ": min_gap must be finite and >= 0");
    if (!viewpoint.allFinite()) throw std::invalid_argument(std::string(who) + ": the viewpoint is not finite");
    if (!within_bounds(viewpoint))
        throw std::invalid_argument(std::string(who) + ": the viewpoint lies beyond +-1e6 m");
}

/// Finite world points must lie within the bounds (NaN columns are skipped everywhere).
void check_world(const Points& world, const char* who) {
    for (Eigen::Index i = 0; i < world.cols(); ++i)
        if (world.col(i).allFinite() && !within_bounds(world.col(i)))
            throw std::invalid_argument(std::string(who) + ": world point " + std::to_string(i) +
                                        " lies beyond +-1e6 m");
}

/// The cluster of each world point (no_cluster for background), checking the lists.
std::vector<std::uint32_t> cluster_of_points(const Points& world, std::span<const Indices> clusters, const char* who) {
    if (clusters.size() > kMaxClusters) throw std::invalid_argument(std::string(who) + ": more than 2^24 clusters");
    std::vector<std::uint32_t> owner(static_cast<std::size_t>(world.cols()), no_cluster);
    for (std::size_t c = 0; c < clusters.size(); ++c)
        for (const std::uint32_t i : clusters[c]) {
            if (i >= world.cols())
                throw std::invalid_argument(std::string(who) + ": cluster " + std::to_string(c) + " has index " +
                                            std::to_string(i) + " out of range");
            if (owner[i] != no_cluster)
                throw std::invalid_argument(std::string(who) + ": point " + std::to_string(i) + " is in two clusters");
            owner[i] = static_cast<std::uint32_t>(c);
        }
    return owner;
}

void check_output(const Points& model, std::size_t clusters, std::span<const std::uint32_t> excluded,
                  std::span<std::uint8_t> out, const char* who) {
    if (out.size() != static_cast<std::size_t>(model.cols()))
        throw std::invalid_argument(std::string(who) + ": the output has " + std::to_string(out.size()) +
                                    " entries for " + std::to_string(model.cols()) + " model points");
    for (const std::uint32_t c : excluded)
        if (c >= clusters)
            throw std::invalid_argument(std::string(who) + ": excluded cluster " + std::to_string(c) + " does not exist");
}

bool is_excluded(std::span<const std::uint32_t> excluded, std::size_t cluster) {
    return std::find(excluded.begin(), excluded.end(), cluster) != excluded.end();
}

std::uint32_t cluster_mask(std::size_t cluster) { return 1u << (1 + cluster % kMaskBits); }

// VPOD_EMBREE_CONFIG, when set, is Embree's device configuration ("isa=avx2"): CI runs the
// tests on each of Embree's code paths whatever the machine's CPU.
RTCDevice new_embree_device() {
    const char* config = std::getenv("VPOD_EMBREE_CONFIG");
    const RTCDevice device = rtcNewDevice(config);
    if (device == nullptr)
        throw std::runtime_error(std::string("OcclusionScene: Embree failed to create a device") +
                                 (config ? std::string(" (VPOD_EMBREE_CONFIG=") + config + ")" : ""));
    return device;
}

}  // namespace

struct OcclusionScene::Impl {
    RTCDevice device = nullptr;
    RTCScene top = nullptr;
    std::vector<RTCScene> clusters;  // one sub-scene per cluster, instanced in `top`
    Eigen::Vector3f viewpoint;
    OcclusionParams params;

    ~Impl() {
        for (RTCScene s : clusters)
            if (s) rtcReleaseScene(s);
        if (top) rtcReleaseScene(top);
        if (device) rtcReleaseDevice(device);
    }

    void check(const char* what) const {
        const RTCError error = rtcGetDeviceError(device);
        if (error != RTC_ERROR_NONE)
            throw std::runtime_error(std::string("OcclusionScene: Embree failed to ") + what + " (error " +
                                     std::to_string(static_cast<int>(error)) + ")");
    }

    /// Discs of radius range * tan(theta) facing the ray (Embree's DISC_POINT always does).
    void add_discs(RTCScene scene, const std::vector<Eigen::Vector4f>& discs, unsigned mask) const {
        if (discs.empty()) return;
        RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_DISC_POINT);
        auto* buffer = static_cast<Eigen::Vector4f*>(rtcSetNewGeometryBuffer(
            geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, sizeof(Eigen::Vector4f), discs.size()));
        if (buffer == nullptr) {
            rtcReleaseGeometry(geometry);
            check("allocate a vertex buffer");
            throw std::runtime_error("OcclusionScene: Embree returned no vertex buffer");
        }
        std::copy(discs.begin(), discs.end(), buffer);
        rtcSetGeometryMask(geometry, mask);
        rtcCommitGeometry(geometry);
        rtcAttachGeometry(scene, geometry);
        rtcReleaseGeometry(geometry);
    }

    /// Traces one packet; lanes still visible afterwards keep valid[k] == -1.
    void occlude(RTCScene scene, int* valid, RTCRay16& rays, unsigned mask) const {
        for (std::size_t k = 0; k < kPacket; ++k) {
            rays.mask[k] = mask;
        }
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        rtcOccluded16(valid, scene, &context, &rays);
        // An occluded ray comes back with tfar = -inf.
        for (std::size_t k = 0; k < kPacket; ++k)
            if (valid[k] != 0 && rays.tfar[k] == -std::numeric_limits<float>::infinity()) valid[k] = 0;
    }
};

OcclusionScene::OcclusionScene(const Points& world, std::span<const Indices> clusters, const Eigen::Vector3f& viewpoint,
                               const OcclusionParams& params)
    : impl_(std::make_unique<Impl>()) {
    check_params(params, viewpoint, "OcclusionScene");
    check_world(world, "OcclusionScene");
    const std::vector<std::uint32_t> owner = cluster_of_points(world, clusters, "OcclusionScene");
    Impl& s = *impl_;
    s.viewpoint = viewpoint;
    s.params = params;
    s.device = new_embree_device();

    const float tangent = std::tan(params.cone_half_angle_deg * std::numbers::pi_v<float> / 180.0f);
    std::vector<std::vector<Eigen::Vector4f>> discs(clusters.size() + 1);  // last: background
    for (Eigen::Index i = 0; i < world.cols(); ++i) {
        const auto w = world.col(i);
        if (!w.allFinite()) continue;
        const std::uint32_t c = owner[static_cast<std::size_t>(i)];
        discs[c == no_cluster ? clusters.size() : c].emplace_back(w.x(), w.y(), w.z(), (w - viewpoint).norm() * tangent);
    }

    s.top = rtcNewScene(s.device);
    s.add_discs(s.top, discs.back(), 1u);
    s.clusters.assign(clusters.size(), nullptr);
    for (std::size_t c = 0; c < clusters.size(); ++c) {
        s.clusters[c] = rtcNewScene(s.device);
        s.add_discs(s.clusters[c], discs[c], ~0u);
        rtcCommitScene(s.clusters[c]);
        if (discs[c].empty()) continue;
        RTCGeometry instance = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_INSTANCE);
        rtcSetGeometryInstancedScene(instance, s.clusters[c]);
        const float identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
        rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity);
        rtcSetGeometryMask(instance, cluster_mask(c));
        rtcCommitGeometry(instance);
        rtcAttachGeometry(s.top, instance);
        rtcReleaseGeometry(instance);
    }
    rtcCommitScene(s.top);
    s.check("build the scene");
}

OcclusionScene::~OcclusionScene() = default;
OcclusionScene::OcclusionScene(OcclusionScene&&) noexcept = default;
OcclusionScene& OcclusionScene::operator=(OcclusionScene&&) noexcept = default;

std::size_t OcclusionScene::cluster_count() const noexcept { return impl_->clusters.size(); }
const Eigen::Vector3f& OcclusionScene::viewpoint() const noexcept { return impl_->viewpoint; }
const OcclusionParams& OcclusionScene::params() const noexcept { return impl_->params; }

void OcclusionScene::visible(const Points& model, std::span<const std::uint32_t> excluded_clusters,
                             std::span<std::uint8_t> visible_out) const {
    const Impl& s = *impl_;
    check_output(model, s.clusters.size(), excluded_clusters, visible_out, "OcclusionScene::visible");
    // The excluded clusters' instance bits are off; the other clusters sharing those bits are
    // traced directly afterwards (only with more than 31 clusters).
    unsigned mask = ~0u;
    for (const std::uint32_t c : excluded_clusters) mask &= ~cluster_mask(c);
    std::vector<std::uint32_t> sharing;
    for (std::size_t c = 0; c < s.clusters.size(); ++c)
        if ((cluster_mask(c) & mask) == 0 && !is_excluded(excluded_clusters, c))
            sharing.push_back(static_cast<std::uint32_t>(c));

    const Eigen::Index n = model.cols();
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, kRayGrain), [&](const auto& range) {
        alignas(64) RTCRay16 rays;
        alignas(64) int valid[kPacket];
        for (Eigen::Index first = range.begin(); first < range.end(); first += kPacket) {
            const Eigen::Index last = std::min<Eigen::Index>(first + kPacket, range.end());
            // Every lane a finite ray, the untraced ones with tnear > tfar: without native 16-wide
            // kernels (AVX2, SSE) Embree ignores the valid mask and traces each lane with
            // tnear <= tfar, and its assertions abort on a lane of garbage.
            for (std::size_t k = 0; k < kPacket; ++k) {
                valid[k] = 0;
                rays.org_x[k] = s.viewpoint.x();
                rays.org_y[k] = s.viewpoint.y();
                rays.org_z[k] = s.viewpoint.z();
                rays.tnear[k] = 0;
                rays.time[k] = 0;
                rays.id[k] = 0;
                rays.flags[k] = 0;
                rays.dir_x[k] = rays.dir_y[k] = 0;
                rays.dir_z[k] = 1;
                rays.tfar[k] = -1;
                const Eigen::Index i = first + static_cast<Eigen::Index>(k);
                if (i >= last) continue;
                const bool valid_point = model.col(i).allFinite() && within_bounds(model.col(i));
                visible_out[static_cast<std::size_t>(i)] = valid_point ? 1 : 0;
                if (!valid_point) continue;
                const Eigen::Vector3f d = model.col(i) - s.viewpoint;
                const float range_to_point = d.norm();
                // Nothing can lie min_gap in front of a point nearer than min_gap: visible.
                if (!(range_to_point > s.params.min_gap)) continue;
                // Unit directions: Embree's t is in units of the direction's length.
                const Eigen::Vector3f u = d / range_to_point;
                rays.dir_x[k] = u.x();
                rays.dir_y[k] = u.y();
                rays.dir_z[k] = u.z();
                rays.tfar[k] = range_to_point - s.params.min_gap;
                valid[k] = -1;
            }
            s.occlude(s.top, valid, rays, mask);
            for (const std::uint32_t c : sharing) s.occlude(s.clusters[c], valid, rays, ~0u);
            for (std::size_t k = 0; k < kPacket; ++k) {
                const Eigen::Index i = first + static_cast<Eigen::Index>(k);
                if (i < last && rays.tfar[k] == -std::numeric_limits<float>::infinity())
                    visible_out[static_cast<std::size_t>(i)] = 0;
            }
        }
    });
}

void visible_brute_force(const Points& world, std::span<const Indices> clusters, const Eigen::Vector3f& viewpoint,
                         const OcclusionParams& params, const Points& model,
                         std::span<const std::uint32_t> excluded_clusters, std::span<std::uint8_t> visible_out) {
    check_params(params, viewpoint, "visible_brute_force");
    check_world(world, "visible_brute_force");
    const std::vector<std::uint32_t> owner = cluster_of_points(world, clusters, "visible_brute_force");
    check_output(model, clusters.size(), excluded_clusters, visible_out, "visible_brute_force");
    // The occluders, structure of arrays: offsets from the viewpoint and ranges.
    std::vector<float> x, y, z, range;
    for (Eigen::Index i = 0; i < world.cols(); ++i) {
        const Eigen::Vector3f d = world.col(i) - viewpoint;
        const std::uint32_t c = owner[static_cast<std::size_t>(i)];
        if (!d.allFinite() || (c != no_cluster && is_excluded(excluded_clusters, c))) continue;
        x.push_back(d.x());
        y.push_back(d.y());
        z.push_back(d.z());
        range.push_back(d.norm());
    }
    // angle(w, p) <= theta  <=>  w . p > 0 and |w x p|^2 <= tan^2(theta) (w . p)^2: the cross
    // product keeps the angle's precision where a dot product of unit vectors would not.
    const double theta = params.cone_half_angle_deg * std::numbers::pi / 180.0;
    const float tan2 = static_cast<float>(std::tan(theta) * std::tan(theta));
    constexpr std::size_t kChunk = 256;  // occluders tested without a branch, then one exit test
    tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, model.cols(), 64), [&](const auto& r) {
        for (Eigen::Index i = r.begin(); i != r.end(); ++i) {
            const Eigen::Vector3f p = model.col(i) - viewpoint;
            if (!model.col(i).allFinite() || !within_bounds(model.col(i))) {
                visible_out[static_cast<std::size_t>(i)] = 0;
                continue;
            }
            const float limit = p.norm() - params.min_gap;
            bool hidden = false;
            for (std::size_t begin = 0; begin < x.size() && !hidden; begin += kChunk) {
                const std::size_t end = std::min(x.size(), begin + kChunk);
                int any = 0;
                for (std::size_t j = begin; j < end; ++j) {
                    const float dot = x[j] * p.x() + y[j] * p.y() + z[j] * p.z();
                    const float cx = y[j] * p.z() - z[j] * p.y(), cy = z[j] * p.x() - x[j] * p.z(),
                                cz = x[j] * p.y() - y[j] * p.x();
                    any |= static_cast<int>(dot > 0.0f) & static_cast<int>(cx * cx + cy * cy + cz * cz <= tan2 * dot * dot) &
                           static_cast<int>(range[j] <= limit);
                }
                hidden = any != 0;
            }
            visible_out[static_cast<std::size_t>(i)] = hidden ? 0 : 1;
        }
    });
}

}  // namespace vpod
