#include "file_bytes.hpp"

#include "vpod/io/error.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <string>

namespace vpod::detail {
namespace {

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

std::string lowercase_extension(const std::filesystem::path& path) {
    std::string extension = path.extension().string();
    for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return extension;
}

}  // namespace vpod::detail

namespace vpod {

using detail::errno_text;

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
    const std::filesystem::path directory =
        path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
    std::string temp_name = ".";
    temp_name += path.filename().string();
    temp_name += ".tmp-XXXXXX";
    std::string temp = (directory / temp_name).string();
    const int fd = ::mkstemp(temp.data());
    if (fd < 0) throw IoError(path, errno_text("cannot create a temporary file beside it"));

    auto fail = [&](const char* what) {
        const std::string problem = errno_text(what);
        ::close(fd);
        ::unlink(temp.c_str());
        throw IoError(path, problem);
    };
    const mode_t mask = ::umask(0);
    ::umask(mask);
    if (::fchmod(fd, 0666 & ~mask) != 0) fail("cannot set permissions");
    const char* data = contents.data();
    std::size_t left = contents.size();
    while (left > 0) {
        const ssize_t written = ::write(fd, data, left);
        if (written < 0) {
            if (errno == EINTR) continue;
            fail("cannot write");
        }
        data += written;
        left -= static_cast<std::size_t>(written);
    }
    if (::fsync(fd) != 0) fail("cannot flush");
    if (::close(fd) != 0) {
        const std::string problem = errno_text("cannot close");
        ::unlink(temp.c_str());
        throw IoError(path, problem);
    }
    if (::rename(temp.c_str(), path.c_str()) != 0) {
        const std::string problem = errno_text("cannot rename the temporary file onto it");
        ::unlink(temp.c_str());
        throw IoError(path, problem);
    }
}

}  // namespace vpod
