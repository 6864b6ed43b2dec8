#pragma once
// The one exception type of vpod's file layer.

#include <filesystem>
#include <stdexcept>
#include <string>

namespace vpod {

/// A file that cannot be read or written. what() is "<file>: <problem>", ready to show a user.
class IoError : public std::runtime_error {
public:
    IoError(std::filesystem::path file, std::string problem);

    const std::filesystem::path& file() const noexcept { return file_; }
    const std::string& problem() const noexcept { return problem_; }

private:
    std::filesystem::path file_;
    std::string problem_;
};

}  // namespace vpod
