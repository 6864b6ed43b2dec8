#include "vpod/io/input_file.hpp"

#include "vpod/io/error.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace vpod {
namespace {

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

const char* kind_of(mode_t mode) {
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
    if (S_ISSOCK(mode)) return "a socket";
    return "a special file";
}

}  // namespace

InputFile::InputFile(const std::filesystem::path& path) {
    // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer, before fstat
    // could tell it is one. It changes nothing for the regular files read below.
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) throw IoError(path, errno_text("cannot open"));
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        const std::string problem = errno_text("cannot stat");
        ::close(fd);
        throw IoError(path, problem);
    }
    if (!S_ISREG(st.st_mode)) {
        ::close(fd);
        if (S_ISDIR(st.st_mode)) throw IoError(path, "is a directory");
        throw IoError(path, std::string("not a regular file (") + kind_of(st.st_mode) + ")");
    }
    size_ = static_cast<std::size_t>(st.st_size);
    if (size_ > 0) {
        void* map = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
        if (map == MAP_FAILED) {
            const std::string problem = errno_text("cannot map");
            ::close(fd);
            throw IoError(path, problem);
        }
        data_ = static_cast<const std::byte*>(map);
        ::madvise(map, size_, MADV_WILLNEED);  // readers walk the whole file once
    }
    ::close(fd);
}

InputFile::~InputFile() {
    if (data_ != nullptr) ::munmap(const_cast<std::byte*>(data_), size_);
}

}  // namespace vpod
