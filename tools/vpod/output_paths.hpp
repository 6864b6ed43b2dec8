#pragma once
// The guard every command runs before it writes: no output may be one of its inputs, and no two
// outputs may be one file (the rename of the second would silently drop the first).

#include <filesystem>
#include <string>
#include <vector>

namespace vpod::cli {

/// A path a command was given, with the option or argument that named it ("--out", "SCAN").
struct NamedPath {
    std::string name;
    std::filesystem::path path;
};

/// Throws CLI::ValidationError (exit status 1) naming both paths and their options when an output
/// is the same file as an input or as another output. Existing files are compared by identity
/// (device and inode: a hard link, a symbolic link or another spelling is the same file), paths
/// not yet there by their canonical form. Empty paths (options not given) are skipped, and so are
/// outputs that are streams (vpod::streams_to: "-", /dev/stdout, /dev/null, a FIFO): many outputs
/// may share one.
void check_output_paths(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs);

}  // namespace vpod::cli
