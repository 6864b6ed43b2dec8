// What the batch runner reads: hostile manifests and results files.

#include "vpod/batch.hpp"

#include "../support/scratch_dir.hpp"

#include "vpod/io/error.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class BatchInput : public vpod::test::ScratchDirTest {
protected:
    fs::path write(const std::string& name, const std::string& contents) const {
        std::ofstream(dir_ / name, std::ios::binary) << contents;
        return dir_ / name;
    }

    /// The IoError message `read` throws, checked to name `file`.
    static std::string refusal(const std::function<void()>& read, const fs::path& file) {
        try {
            read();
        } catch (const vpod::IoError& error) {
            EXPECT_EQ(error.file(), file) << error.what();
            return error.what();
        }
        ADD_FAILURE() << file << " was accepted";
        return "";
    }

    std::string manifest_refusal(const std::string& contents) const {
        const fs::path manifest = write("set.txt", contents);
        return refusal([&] { vpod::cli::read_manifest(manifest); }, manifest);
    }
};

// Two spellings of one scan counted it twice.
TEST_F(BatchInput, AManifestListingOneFileUnderTwoSpellingsIsRefused) {
    write("a.pcd", "x");
    fs::create_directories(dir_ / "sub");
    fs::create_symlink(dir_ / "a.pcd", dir_ / "sub" / "link.pcd");
    EXPECT_NE(manifest_refusal("a.pcd\n" + (dir_ / "a.pcd").string() + "\n").find("line 2: "), std::string::npos);
    EXPECT_NE(manifest_refusal("sub/link.pcd\nsub/../a.pcd\n").find("line 2: a.pcd is listed twice (line 1: sub/link.pcd)"),
              std::string::npos);
    // Files that do not exist yet are compared by their canonical path.
    EXPECT_NE(manifest_refusal("sub/../b.pcd\n" + (dir_ / "b.pcd").string() + "\n").find("is listed twice"),
              std::string::npos);
    write("b.pcd", "x");
    EXPECT_EQ(vpod::cli::read_manifest(write("ok.txt", "a.pcd\nb.pcd\n")).size(), 2u);
}

TEST_F(BatchInput, AManifestIsRefusedForNulBytesHugeLinesAndNoEntries) {
    // A NUL byte cut the path short, so another file was read.
    EXPECT_NE(manifest_refusal("a.pcd\nb.pcd" + std::string(1, '\0') + "x\n").find("line 2 holds a NUL byte"),
              std::string::npos);
    // A 300 MB line once took 3.3 GB.
    EXPECT_NE(manifest_refusal("a.pcd\n" + std::string(5000, 'x') + "\n").find("line 2 is longer than 4096 bytes"),
              std::string::npos);
    // An empty folder is an error; so is an empty manifest.
    EXPECT_NE(manifest_refusal("# nothing yet\n\n").find("lists no scans or scene files"), std::string::npos);
    EXPECT_NE(manifest_refusal("").find("lists no scans"), std::string::npos);
    const fs::path fifo = dir_ / "fifo.txt";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_NE(refusal([&] { vpod::cli::read_manifest(fifo); }, fifo).find("not a regular file (a FIFO)"),
              std::string::npos);
}

// `eval --resume` overflowed the stack printing a 100,000-deep line that had no "item".
TEST_F(BatchInput, DeeplyNestedResultsLinesAreRefusedWithTheirLineNumber) {
    const fs::path results = write("r.jsonl", "{\"item\":\"a\"}\n{\"x\":" + std::string(100000, '[') +
                                                  std::string(100000, ']') + "}\n");
    EXPECT_NE(refusal([&] { vpod::cli::done_items(results); }, results).find("line 2: nests deeper than 64"),
              std::string::npos);
    const fs::path shallow = write("s.jsonl", "{\"item\":\"a\",\"v\":[[[1]]]}\n");
    EXPECT_EQ(vpod::cli::done_items(shallow).size(), 1u);
    const fs::path fifo = dir_ / "fifo.jsonl";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_NE(refusal([&] { vpod::cli::for_each_result(fifo, [](const json&) {}); }, fifo).find("not a regular file"),
              std::string::npos);
}

}  // namespace
