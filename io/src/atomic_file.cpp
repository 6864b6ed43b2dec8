#include "vpod/io/atomic_file.hpp"

#include "vpod/io/error.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace vpod {
namespace {

namespace fs = std::filesystem;

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

/// The open descriptor of this process that `path` names ("-" is standard output), or -1. Such
/// an output is written through the descriptor itself: a rename beside it would replace the file
/// behind it, and reopening it would not share its offset (with a redirected standard output,
/// what the program prints next would overwrite it).
int descriptor_of(const fs::path& path) {
    const std::string text = path.lexically_normal().string();
    if (text == "-" || text == "/dev/stdout") return STDOUT_FILENO;
    if (text == "/dev/stderr") return STDERR_FILENO;
    for (const std::string_view prefix : {"/dev/fd/", "/proc/self/fd/", "/proc/thread-self/fd/"}) {
        if (!text.starts_with(prefix)) continue;
        const std::string_view digits = std::string_view(text).substr(prefix.size());
        int fd = -1;
        const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), fd);
        if (error == std::errc() && end == digits.data() + digits.size() && !digits.empty()) return fd;
    }
    return -1;
}

/// What a rename must replace: `path` with every symbolic link in its last component followed
/// (a dangling one too), so that the link survives and its target is the file replaced.
fs::path rename_target(const fs::path& path) {
    fs::path current = path;
    for (int hops = 0; hops < 40; ++hops) {
        struct stat info {};
        if (::lstat(current.c_str(), &info) != 0 || !S_ISLNK(info.st_mode)) return current;
        std::error_code error;
        const fs::path next = fs::read_symlink(current, error);
        if (error) throw IoError(path, "cannot read the symbolic link: " + error.message());
        current = next.is_absolute() ? next : current.parent_path() / next;
    }
    throw IoError(path, "too many levels of symbolic links");
}

enum class Kind { descriptor, stream, replace };

Kind kind_of(const fs::path& path) {
    if (descriptor_of(path) >= 0) return Kind::descriptor;
    struct stat info {};
    if (::stat(path.c_str(), &info) != 0) {
        if (errno == ENOENT) return Kind::replace;
        throw IoError(path, errno_text("cannot examine"));
    }
    if (S_ISREG(info.st_mode)) return Kind::replace;
    if (S_ISCHR(info.st_mode) || S_ISFIFO(info.st_mode)) return Kind::stream;
    if (S_ISDIR(info.st_mode)) throw IoError(path, "is a folder, not a file");
    throw IoError(path, "not a regular file, character device or FIFO: vpod does not write to it");
}

/// Writes all of `contents` to `fd`; false (errno set) on failure.
bool write_all(int fd, std::string_view contents) {
    const char* data = contents.data();
    std::size_t left = contents.size();
    while (left > 0) {
        const ssize_t written = ::write(fd, data, left);
        if (written < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        data += written;
        left -= static_cast<std::size_t>(written);
    }
    return true;
}

void stream_to(const fs::path& path, Kind kind, std::string_view contents) {
    // What this process printed before goes first, wherever the stream leads.
    std::fflush(stdout);
    if (kind == Kind::descriptor) {
        if (!write_all(descriptor_of(path), contents)) throw IoError(path, errno_text("cannot write"));
        return;
    }
    // No O_TRUNC and no O_CREAT: a device or pipe is written to, never replaced.
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) throw IoError(path, errno_text("cannot open for writing"));
    const bool written = write_all(fd, contents);
    const std::string problem = written ? std::string() : errno_text("cannot write");
    if (::close(fd) != 0 && written) throw IoError(path, errno_text("cannot write"));
    if (!written) throw IoError(path, problem);
}

/// A regular output staged in a temporary file beside its target until commit(); removed again
/// if it is never committed.
class StagedFile {
public:
    StagedFile(const fs::path& path, std::string_view contents) : path_(path), target_(rename_target(path)) {
        const fs::path directory = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
        std::string name = ".";  // appended, not operator+: GCC 12 warns falsely (-Wrestrict) on "." + string
        name += target_.filename().string();
        name += ".tmp-XXXXXX";
        temp_ = (directory / name).string();
        const int fd = ::mkstemp(temp_.data());
        if (fd < 0) {
            temp_.clear();
            throw IoError(path, errno_text("cannot create a temporary file beside it"));
        }
        // A throwing constructor runs no destructor: the temporary is removed here.
        auto fail = [&](const char* what, bool close) {
            const std::string problem = errno_text(what);
            if (close) ::close(fd);
            ::unlink(temp_.c_str());
            throw IoError(path, problem);
        };
        const mode_t mask = ::umask(0);
        ::umask(mask);
        if (::fchmod(fd, 0666 & ~mask) != 0) fail("cannot set permissions", true);
        if (!write_all(fd, contents)) fail("cannot write", true);
        if (::fsync(fd) != 0) fail("cannot flush", true);
        if (::close(fd) != 0) fail("cannot close", false);
    }
    ~StagedFile() {
        if (!temp_.empty()) ::unlink(temp_.c_str());
    }
    StagedFile(const StagedFile&) = delete;
    StagedFile& operator=(const StagedFile&) = delete;

    void commit() {
        if (::rename(temp_.c_str(), target_.c_str()) != 0)
            throw IoError(path_, errno_text("cannot rename the temporary file onto it"));
        temp_.clear();
    }

private:
    fs::path path_, target_;
    std::string temp_;
};

}  // namespace

bool streams_to(const fs::path& path) {
    if (descriptor_of(path) >= 0) return true;
    struct stat info {};
    return ::stat(path.c_str(), &info) == 0 && (S_ISCHR(info.st_mode) || S_ISFIFO(info.st_mode));
}

void write_files_atomically(std::span<const FileContents> files) {
    // Every output is judged before any byte is written, so a path that cannot be written to
    // fails the command with nothing touched.
    std::vector<Kind> kinds;
    for (const FileContents& file : files) kinds.push_back(kind_of(file.path));
    std::vector<std::unique_ptr<StagedFile>> staged;
    for (std::size_t i = 0; i < files.size(); ++i)
        if (kinds[i] == Kind::replace) staged.push_back(std::make_unique<StagedFile>(files[i].path, files[i].contents));
    for (std::size_t i = 0; i < files.size(); ++i)
        if (kinds[i] != Kind::replace) stream_to(files[i].path, kinds[i], files[i].contents);
    for (const std::unique_ptr<StagedFile>& file : staged) file->commit();
}

void write_file_atomically(const fs::path& path, std::string_view contents) {
    const FileContents file{path, contents};
    write_files_atomically({&file, 1});
}

}  // namespace vpod
