// vpod vfh IN --out vfh.csv: the 308-bin Viewpoint Feature Histogram of one cluster's cloud.

#include "commands.hpp"
#include "detector_options.hpp"
#include "option_checks.hpp"
#include "output_paths.hpp"

#include "vpod/io/atomic_file.hpp"
#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "vpod/kernels/normals.hpp"
#include "vpod/kernels/vfh.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace vpod::cli {
namespace {

struct VfhOptions {
    std::string input;
    std::string output;
    float normal_radius = 0.03f;
    std::size_t normal_k = 0;
    bool use_file_normals = false;
    std::vector<float> viewpoint;
    ReadOptions read;
};

std::string histogram_csv(const VfhHistogram& histogram) {
    std::string line;
    char value[32];
    for (std::size_t bin = 0; bin < histogram.size(); ++bin) {
        std::snprintf(value, sizeof value, "%.9g", static_cast<double>(histogram[bin]));
        if (bin > 0) line += ',';
        line += value;
    }
    return line + "\n";
}

void run_vfh(const VfhOptions& options) {
    check_output_paths({{"IN", options.input}}, {{"--out", options.output}});
    const PointCloud cloud = read_cloud(options.input, options.read);
    // The sensor position: --viewpoint, else the file's VIEWPOINT origin.
    const Eigen::Vector3f viewpoint = options.viewpoint.empty()
                                          ? cloud.viewpoint.origin.cast<float>()
                                          : Eigen::Vector3f(options.viewpoint[0], options.viewpoint[1], options.viewpoint[2]);
    Eigen::Matrix3Xf normals;
    if (options.use_file_normals) {
        if (!cloud.has_normals()) throw IoError(options.input, "--use-file-normals, but the file has no normals");
        normals = cloud.normals;
    } else {
        normals = estimate_normals(cloud.points, {options.normal_k, options.normal_radius, viewpoint}).normals;
    }
    VfhParams params;
    params.viewpoint = viewpoint;
    VfhHistogram histogram;
    try {
        histogram = compute_vfh(cloud.points, normals, params);
    } catch (const std::invalid_argument& error) {
        throw IoError(options.input, error.what());
    }
    write_file_atomically(options.output, histogram_csv(histogram));
    std::cout << "wrote the VFH of " << cloud.size() << " points to " << options.output << "\n";
}

}  // namespace

void add_vfh_command(CLI::App& app) {
    auto options = std::make_shared<VfhOptions>();
    CLI::App* command = app.add_subcommand("vfh", "Compute the 308-bin VFH of a cluster (as pcl::VFHEstimation)");
    command->add_option("IN", options->input, "The cluster's points (PCD, PLY or XYZ)")->required();
    command->add_option("--out", options->output, "CSV file: 308 values on one line")->required();
    auto* radius = command->add_option("--normal-radius", options->normal_radius, "Normals from neighbours within R metres")
                       ->capture_default_str()->check(CLI::PositiveNumber)->check(kFinite);
    auto* k = command->add_option("--normal-k", options->normal_k, "Normals from the K nearest neighbours")
                  ->check(whole_number<std::size_t>())->check(CLI::Range(std::size_t{1}, kMaxNormalNeighbors));
    radius->excludes(k);
    command->add_flag("--use-file-normals", options->use_file_normals, "Use the file's normal_x/y/z")
        ->excludes(radius)->excludes(k);
    command->add_option("--viewpoint", options->viewpoint, "Sensor position X Y Z (default: the file's VIEWPOINT)")
        ->expected(3)->check(kFinite);
    add_max_points_option(*command, options->read);
    threaded_callback(*command, [options] { run_vfh(*options); });
}

}  // namespace vpod::cli
