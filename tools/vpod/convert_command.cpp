// vpod convert IN OUT [--format F]: rewrites a cloud in another format, atomically.

#include "commands.hpp"
#include "detector_options.hpp"
#include "output_paths.hpp"

#include "vpod/io/cloud_io.hpp"

#include <iostream>
#include <memory>
#include <string>

namespace vpod::cli {
namespace {

struct ConvertOptions {
    std::string input;
    std::string output;
    std::string format;
    ReadOptions read;
};

CloudFormat output_format(const ConvertOptions& options) {
    if (!options.format.empty()) return parse_format_name(options.format);
    if (const std::optional<CloudFormat> format = format_for_extension(options.output)) return *format;
    throw CLI::ValidationError("OUT", "cannot tell the format from '" + options.output + "': give --format");
}

}  // namespace

void add_convert_command(CLI::App& app) {
    auto options = std::make_shared<ConvertOptions>();
    CLI::App* command =
        app.add_subcommand("convert", "Convert a cloud between PCD, PLY and XYZ; OUT is replaced atomically");
    command->add_option("IN", options->input, "Cloud to read")->required();
    command->add_option("OUT", options->output, "Cloud to write")->required();
    command->add_option("--format", options->format, "Output format (default: from OUT's extension)")
        ->check(CLI::IsMember({"pcd-ascii", "pcd-binary", "pcd-compressed", "ply", "ply-ascii", "xyz"}));
    add_max_points_option(*command, options->read);
    command->callback([options] {
        const CloudFormat format = output_format(*options);
        check_output_paths({{"IN", options->input}}, {{"OUT", options->output}});
        const PointCloud cloud = read_cloud(options->input, options->read);
        write_cloud(options->output, cloud, format);
        std::cout << "wrote " << options->output << " (" << format_name(format) << ", " << cloud.size()
                  << " points)\n";
    });
}

}  // namespace vpod::cli
