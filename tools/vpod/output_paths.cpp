#include "output_paths.hpp"

#include "vpod/io/atomic_file.hpp"

#include <CLI/CLI.hpp>

#include <sys/stat.h>

#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace vpod::cli {
namespace {

namespace fs = std::filesystem;

/// What makes two paths one file.
struct Identity {
    bool exists = false;
    dev_t device = 0;
    ino_t inode = 0;
    fs::path canonical;  ///< for a path not there yet

    bool operator==(const Identity& other) const {
        if (exists != other.exists) return false;
        return exists ? device == other.device && inode == other.inode : canonical == other.canonical;
    }
};

Identity identity_of(const fs::path& path) {
    Identity identity;
    struct stat info {};
    if (::stat(path.c_str(), &info) == 0) {
        identity.exists = true;
        identity.device = info.st_dev;
        identity.inode = info.st_ino;
        return identity;
    }
    std::error_code error;
    identity.canonical = fs::weakly_canonical(path, error);
    if (error) identity.canonical = fs::absolute(path, error).lexically_normal();
    return identity;
}

std::string quoted(const NamedPath& named) { return named.name + " (" + named.path.string() + ")"; }

}  // namespace

void check_output_paths(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs) {
    std::vector<std::pair<const NamedPath*, Identity>> inputs_seen, outputs_seen;
    for (const NamedPath& input : inputs)
        if (!input.path.empty()) inputs_seen.emplace_back(&input, identity_of(input.path));
    for (const NamedPath& output : outputs) {
        if (output.path.empty() || streams_to(output.path)) continue;
        const Identity identity = identity_of(output.path);
        for (const auto& [input, other] : inputs_seen)
            if (other.exists && identity == other)
                throw CLI::ValidationError("output " + quoted(output) + " is the same file as input " + quoted(*input) +
                                           ": writing it would destroy the input");
        for (const auto& [earlier, other] : outputs_seen)
            if (identity == other)
                throw CLI::ValidationError("outputs " + quoted(*earlier) + " and " + quoted(output) +
                                           " are the same file: one would be lost");
        outputs_seen.emplace_back(&output, identity);
    }
}

}  // namespace vpod::cli
