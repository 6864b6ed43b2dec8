#include "vpod/io/error.hpp"

#include <utility>

namespace vpod {

IoError::IoError(std::filesystem::path file, std::string problem)
    : std::runtime_error(file.string() + ": " + problem),
      file_(std::move(file)),
      problem_(std::move(problem)) {}

}  // namespace vpod
