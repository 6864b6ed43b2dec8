#pragma once
// A temporary folder for benchmark files, removed when the benchmark program exits.

#include <unistd.h>

#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

namespace vpod::bench {

class ScratchDir {
public:
    explicit ScratchDir(std::string_view prefix)
        : path_(std::filesystem::temp_directory_path() / (std::string(prefix) + std::to_string(::getpid()))) {
        std::filesystem::create_directories(path_);
    }
    ~ScratchDir() {
        std::error_code ignored;
        std::filesystem::remove_all(path_, ignored);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;

    const std::filesystem::path& path() const noexcept { return path_; }

private:
    std::filesystem::path path_;
};

}  // namespace vpod::bench
