// write_file_atomically and write_files_atomically: regular files are replaced by a rename in
// their real folder, devices and pipes are streamed to and stay what they are.

#include "vpod/io/atomic_file.hpp"
#include "vpod/io/error.hpp"
#include "../support/run_vpod.hpp"
#include "../support/scratch_dir.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace vpod {
namespace {

namespace fs = std::filesystem;
using test::slurp;

class AtomicFile : public test::ScratchDirTest {
protected:
    /// The names in the scratch folder, to see that no temporary is left behind.
    std::vector<std::string> names(const fs::path& dir) const {
        std::vector<std::string> found;
        for (const auto& entry : fs::directory_iterator(dir)) found.push_back(entry.path().filename().string());
        std::sort(found.begin(), found.end());
        return found;
    }
};

TEST_F(AtomicFile, ReplacesARegularFileAndLeavesNoTemporary) {
    std::ofstream(dir_ / "out.txt") << "old";
    write_file_atomically(dir_ / "out.txt", "new");
    EXPECT_EQ(slurp(dir_ / "out.txt"), "new");
    EXPECT_EQ(names(dir_), std::vector<std::string>{"out.txt"});
}

TEST_F(AtomicFile, ReplacesTheTargetOfASymbolicLinkAndKeepsTheLink) {
    fs::create_directories(dir_ / "real");
    std::ofstream(dir_ / "real" / "target.txt") << "old";
    fs::create_symlink("real/target.txt", dir_ / "link.txt");
    write_file_atomically(dir_ / "link.txt", "new");
    EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir_ / "link.txt")));
    EXPECT_EQ(slurp(dir_ / "real" / "target.txt"), "new");
    EXPECT_EQ(names(dir_ / "real"), std::vector<std::string>{"target.txt"});

    // A link to a file not there yet creates the file, in the link's target folder.
    fs::create_symlink("real/later.txt", dir_ / "dangling.txt");
    write_file_atomically(dir_ / "dangling.txt", "made");
    EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir_ / "dangling.txt")));
    EXPECT_EQ(slurp(dir_ / "real" / "later.txt"), "made");
}

TEST_F(AtomicFile, StreamsToAFifoAndKeepsIt) {
    const fs::path fifo = dir_ / "pipe";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    // A reader that does not block, so that the writer can open the pipe; the bytes wait in the pipe.
    const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(reader, 0);
    write_file_atomically(fifo, "through the pipe\n");
    char buffer[64] = {};
    const ssize_t got = ::read(reader, buffer, sizeof buffer);
    ::close(reader);
    EXPECT_EQ(std::string(buffer, static_cast<std::size_t>(std::max<ssize_t>(got, 0))), "through the pipe\n");
    EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
    EXPECT_EQ(names(dir_), std::vector<std::string>{"pipe"});
}

TEST_F(AtomicFile, StreamsToCharacterDevicesAndKeepsThem) {
    write_file_atomically("/dev/null", "discarded");
    EXPECT_TRUE(fs::is_character_file("/dev/null"));
    // A device that fails (a full disk) names itself.
    try {
        write_file_atomically("/dev/full", "too much");
        ADD_FAILURE() << "no error";
    } catch (const IoError& error) {
        EXPECT_EQ(error.file(), "/dev/full");
        EXPECT_NE(error.problem().find("cannot write"), std::string::npos) << error.what();
    }
    EXPECT_TRUE(fs::is_character_file("/dev/full"));
}

TEST_F(AtomicFile, RefusesAFolder) {
    fs::create_directories(dir_ / "sub");
    EXPECT_THROW(write_file_atomically(dir_ / "sub", "x"), IoError);
    EXPECT_TRUE(fs::is_directory(dir_ / "sub"));
}

TEST_F(AtomicFile, SeveralFilesAreAllKeptWhenOneCannotBeWritten) {
    std::ofstream(dir_ / "a.txt") << "old a";
    const std::vector<FileContents> missing_folder{{dir_ / "a.txt", "new a"}, {dir_ / "none" / "b.txt", "new b"}};
    EXPECT_THROW(write_files_atomically(missing_folder), IoError);
    const std::vector<FileContents> full_device{{dir_ / "a.txt", "new a"}, {"/dev/full", "new b"}};
    EXPECT_THROW(write_files_atomically(full_device), IoError);
    EXPECT_EQ(slurp(dir_ / "a.txt"), "old a");
    EXPECT_EQ(names(dir_), std::vector<std::string>{"a.txt"});

    const std::vector<FileContents> both{{dir_ / "a.txt", "new a"}, {dir_ / "b.txt", "new b"}};
    write_files_atomically(both);
    EXPECT_EQ(slurp(dir_ / "a.txt"), "new a");
    EXPECT_EQ(slurp(dir_ / "b.txt"), "new b");
}

}  // namespace
}  // namespace vpod
