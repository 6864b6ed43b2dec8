#include "vpod/io/point_cloud.hpp"

#include <cmath>

namespace vpod {

PointCloud PointCloud::unorganized(std::size_t point_count) {
    PointCloud cloud;
    cloud.points = Eigen::Matrix3Xf::Zero(3, static_cast<Eigen::Index>(point_count));
    cloud.width = static_cast<std::uint32_t>(point_count);
    cloud.height = 1;
    return cloud;
}

std::size_t PointCloud::invalid_point_count() const {
    std::size_t invalid = 0;
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        invalid += points.col(i).hasNaN() ? 1 : 0;
    return invalid;
}

std::string PointCloud::inconsistency() const {
    const std::size_t n = size();
    if (static_cast<std::size_t>(width) * height != n)
        return "width x height (" + std::to_string(width) + " x " + std::to_string(height) +
               ") does not equal the point count " + std::to_string(n);
    auto check = [n](std::size_t channel_size, const char* name) -> std::string {
        if (channel_size == 0 || channel_size == n) return {};
        return std::string(name) + " has " + std::to_string(channel_size) + " entries for " +
               std::to_string(n) + " points";
    };
    for (const std::string& problem :
         {check(static_cast<std::size_t>(normals.cols()), "normals"), check(curvature.size(), "curvature"),
          check(rgba.size(), "rgba"), check(intensity.size(), "intensity"), check(label.size(), "label")})
        if (!problem.empty()) return problem;
    if (!origin_offset.allFinite()) return "origin_offset is not finite";
    for (const ExtraField& extra : extra_fields) {
        const std::size_t point_bytes = std::size_t{extra.info.size} * extra.info.count;
        if (point_bytes == 0 || extra.values.size() != n * point_bytes)
            return "extra field '" + extra.info.name + "' holds " + std::to_string(extra.values.size()) +
                   " bytes, not " + std::to_string(n * point_bytes);
    }
    return {};
}

std::vector<FieldInfo> PointCloud::fields() const {
    const std::uint8_t coordinate_size = origin_offset.isZero() ? 4 : 8;
    std::vector<FieldInfo> out = {{"x", ScalarKind::Float, coordinate_size, 1},
                                  {"y", ScalarKind::Float, coordinate_size, 1},
                                  {"z", ScalarKind::Float, coordinate_size, 1}};
    if (has_normals()) out.insert(out.end(), {{"normal_x"}, {"normal_y"}, {"normal_z"}});
    if (has_curvature()) out.push_back({"curvature"});
    if (has_rgba()) out.push_back({rgba_has_alpha ? "rgba" : "rgb", ScalarKind::Unsigned, 4, 1});
    if (has_intensity()) out.push_back({"intensity"});
    if (has_label()) out.push_back({"label", ScalarKind::Unsigned, 4, 1});
    for (const ExtraField& extra : extra_fields) out.push_back(extra.info);
    return out;
}

}  // namespace vpod
