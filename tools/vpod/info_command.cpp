// vpod info FILE [--json]: what a cloud file holds.

#include "commands.hpp"

#include "vpod/io/cloud_io.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <string>

namespace vpod::cli {
namespace {

struct InfoOptions {
    std::string file;
    bool json = false;
};

struct Bounds {
    Eigen::Vector3f min = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
    Eigen::Vector3f max = Eigen::Vector3f::Constant(-std::numeric_limits<float>::infinity());
    bool empty() const { return min.x() > max.x(); }
};

Bounds bounds_of_valid_points(const PointCloud& cloud) {
    Bounds bounds;
    for (Eigen::Index i = 0; i < cloud.points.cols(); ++i) {
        if (cloud.points.col(i).hasNaN()) continue;
        bounds.min = bounds.min.cwiseMin(cloud.points.col(i));
        bounds.max = bounds.max.cwiseMax(cloud.points.col(i));
    }
    return bounds;
}

std::string field_text(const FieldInfo& field) {
    return field.name + " " + static_cast<char>(field.kind) + std::to_string(field.size) +
           (field.count > 1 ? "x" + std::to_string(field.count) : "");
}

nlohmann::json info_json(const std::string& file, const CloudFile& loaded, const Bounds& bounds) {
    const PointCloud& cloud = loaded.cloud;
    nlohmann::json fields = nlohmann::json::array();
    for (const FieldInfo& field : loaded.fields)
        fields.push_back({{"name", field.name},
                          {"type", std::string(1, static_cast<char>(field.kind))},
                          {"size", field.size},
                          {"count", field.count}});
    const Viewpoint& vp = cloud.viewpoint;
    nlohmann::json out = {
        {"file", file},
        {"format", format_name(loaded.format)},
        {"fields", fields},
        {"width", cloud.width},
        {"height", cloud.height},
        {"organized", cloud.is_organized()},
        {"points", cloud.size()},
        {"nan_points", cloud.invalid_point_count()},
        {"viewpoint",
         {{"origin", {vp.origin.x(), vp.origin.y(), vp.origin.z()}},
          {"orientation_wxyz", {vp.orientation.w(), vp.orientation.x(), vp.orientation.y(), vp.orientation.z()}}}},
    };
    if (bounds.empty()) out["bbox"] = nullptr;
    else
        out["bbox"] = {{"min", {bounds.min.x(), bounds.min.y(), bounds.min.z()}},
                       {"max", {bounds.max.x(), bounds.max.y(), bounds.max.z()}}};
    return out;
}

void print_text(const std::string& file, const CloudFile& loaded, const Bounds& bounds) {
    const PointCloud& cloud = loaded.cloud;
    std::cout << "file:       " << file << "\n"
              << "format:     " << format_name(loaded.format) << "\n"
              << "fields:    ";
    for (const FieldInfo& field : loaded.fields) std::cout << " " << field_text(field);
    std::cout << "\nshape:      " << cloud.width << " x " << cloud.height
              << (cloud.is_organized() ? " (organized)" : " (unorganized)") << "\n"
              << "points:     " << cloud.size() << " (" << cloud.invalid_point_count() << " NaN)\n";
    const Eigen::IOFormat row(Eigen::StreamPrecision, Eigen::DontAlignCols, " ", " ", "", "", "(", ")");
    if (bounds.empty()) std::cout << "bbox:       none (no valid point)\n";
    else
        std::cout << "bbox:       " << bounds.min.transpose().format(row) << " to "
                  << bounds.max.transpose().format(row) << "\n";
    const Viewpoint& vp = cloud.viewpoint;
    std::cout << "viewpoint:  origin " << vp.origin.transpose().format(row) << ", orientation (w x y z) ("
              << vp.orientation.w() << " " << vp.orientation.x() << " " << vp.orientation.y() << " "
              << vp.orientation.z() << ")\n";
}

}  // namespace

void add_info_command(CLI::App& app) {
    auto options = std::make_shared<InfoOptions>();
    CLI::App* command = app.add_subcommand("info", "Show a cloud file's format, fields, shape, NaN count, bounds "
                                                   "and viewpoint");
    command->add_option("FILE", options->file, "PCD, PLY or XYZ cloud")->required();
    command->add_flag("--json", options->json, "Print one JSON object instead of text");
    command->callback([options] {
        const CloudFile loaded = read_cloud_file(options->file);
        const Bounds bounds = bounds_of_valid_points(loaded.cloud);
        if (options->json) std::cout << info_json(options->file, loaded, bounds).dump(2) << "\n";
        else print_text(options->file, loaded, bounds);
    });
}

}  // namespace vpod::cli
