// vpod info FILE [--json]: what a cloud file holds.

#include "commands.hpp"
#include "detector_options.hpp"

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
    ReadOptions read;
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
    // Positions are reported in the file's frame: a recentred cloud gets its offset back.
    const Eigen::Vector3d& offset = cloud.origin_offset;
    const Eigen::Vector3d origin = cloud.viewpoint.origin + offset;
    const Eigen::Quaterniond& q = cloud.viewpoint.orientation;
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
         {{"origin", {origin.x(), origin.y(), origin.z()}}, {"orientation_wxyz", {q.w(), q.x(), q.y(), q.z()}}}},
        {"origin_offset", {offset.x(), offset.y(), offset.z()}},
    };
    if (bounds.empty()) {
        out["bbox"] = nullptr;
    } else {
        const Eigen::Vector3d min = bounds.min.cast<double>() + offset, max = bounds.max.cast<double>() + offset;
        out["bbox"] = {{"min", {min.x(), min.y(), min.z()}}, {"max", {max.x(), max.y(), max.z()}}};
    }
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
    const Eigen::Vector3d& offset = cloud.origin_offset;
    // Millimetres of a recentred cloud's large coordinates need more than the stream's 6 digits.
    const Eigen::IOFormat row(offset.isZero() ? Eigen::StreamPrecision : 12, Eigen::DontAlignCols, " ", " ", "", "",
                              "(", ")");
    if (bounds.empty()) std::cout << "bbox:       none (no valid point)\n";
    else
        std::cout << "bbox:       " << (bounds.min.cast<double>() + offset).transpose().format(row) << " to "
                  << (bounds.max.cast<double>() + offset).transpose().format(row) << "\n";
    const Viewpoint& vp = cloud.viewpoint;
    std::cout << "viewpoint:  origin " << (vp.origin + offset).transpose().format(row) << ", orientation (w x y z) ("
              << vp.orientation.w() << " " << vp.orientation.x() << " " << vp.orientation.y() << " "
              << vp.orientation.z() << ")\n";
    if (!offset.isZero())
        std::cout << "recentred:  by " << offset.transpose().format(row)
                  << " m (double coordinates, held relative to it so that float keeps 1 mm)\n";
}

}  // namespace

void add_info_command(CLI::App& app) {
    auto options = std::make_shared<InfoOptions>();
    CLI::App* command = app.add_subcommand("info", "Show a cloud file's format, fields, shape, NaN count, bounds "
                                                   "and viewpoint");
    command->add_option("FILE", options->file, "PCD, PLY or XYZ cloud")->required();
    command->add_flag("--json", options->json, "Print one JSON object instead of text");
    add_max_points_option(*command, options->read);
    command->callback([options] {
        const CloudFile loaded = read_cloud_file(options->file, options->read);
        const Bounds bounds = bounds_of_valid_points(loaded.cloud);
        // A file name need not be UTF-8: replace what JSON cannot hold rather than fail.
        if (options->json)
            std::cout << info_json(options->file, loaded, bounds).dump(2, ' ', false, nlohmann::json::error_handler_t::replace)
                      << "\n";
        else print_text(options->file, loaded, bounds);
    });
}

}  // namespace vpod::cli
