#include "file_bytes.hpp"

#include <cctype>
#include <string>

namespace vpod::detail {

std::string lowercase_extension(const std::filesystem::path& path) {
    std::string extension = path.extension().string();
    for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return extension;
}

}  // namespace vpod::detail
