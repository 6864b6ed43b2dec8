// vpod convert IN OUT [--format F]: rewrites a cloud in another format, atomically.

#include "commands.hpp"

#include "vpod/io/cloud_io.hpp"

#include <algorithm>
#include <cctype>
#include <iostream>
#include <memory>
#include <string>

namespace vpod::cli {
namespace {

struct ConvertOptions {
    std::string input;
    std::string output;
    std::string format;
};

/// The format OUT's extension implies when --format is not given: PCD files default to
/// binary_compressed, PLY to binary.
CloudFormat format_for_extension(const std::string& path) {
    std::string extension = std::filesystem::path(path).extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (extension == ".pcd") return CloudFormat::PcdCompressed;
    if (extension == ".ply") return CloudFormat::PlyBinary;
    if (extension == ".xyz" || extension == ".txt" || extension == ".csv") return CloudFormat::Xyz;
    throw CLI::ValidationError("OUT", "cannot tell the format from '" + path + "': give --format");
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
    command->callback([options] {
        const CloudFormat format =
            options->format.empty() ? format_for_extension(options->output) : parse_format_name(options->format);
        const PointCloud cloud = read_cloud(options->input);
        write_cloud(options->output, cloud, format);
        std::cout << "wrote " << options->output << " (" << format_name(format) << ", " << cloud.size()
                  << " points)\n";
    });
}

}  // namespace vpod::cli
