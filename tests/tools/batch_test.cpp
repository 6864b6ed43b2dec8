// The batch runner's pieces: listing, sharding, the results file, resume and the parallel run.

#include "vpod/batch.hpp"

#include "../support/scratch_dir.hpp"

#include "vpod/io/error.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using vpod::cli::BatchCounts;
using vpod::cli::BatchItem;
using vpod::cli::BatchOptions;

class Batch : public vpod::test::ScratchDirTest {
protected:
    void write(const fs::path& path, const std::string& text) const {
        std::ofstream(dir_ / path, std::ios::binary) << text;
    }

    std::string read(const fs::path& path) const {
        std::ifstream in(dir_ / path, std::ios::binary);
        std::stringstream text;
        text << in.rdbuf();
        return text.str();
    }

    /// The lines of a results file, sorted: the order of a parallel run varies, its set does not.
    std::vector<std::string> sorted_lines(const fs::path& path) const {
        std::vector<std::string> lines;
        std::istringstream in(read(path));
        for (std::string line; std::getline(in, line);) lines.push_back(line);
        std::sort(lines.begin(), lines.end());
        return lines;
    }

    /// The lines of a results file by their item.
    std::map<std::string, json> by_item(const fs::path& path) const {
        std::map<std::string, json> lines;
        vpod::cli::for_each_result(dir_ / path, [&](const json& line) { lines[line.at("item")] = line; });
        return lines;
    }

};

std::vector<BatchItem> numbered_items(std::size_t count) {
    std::vector<BatchItem> items;
    for (std::size_t k = 0; k < count; ++k) {
        const std::string key = "scan" + std::to_string(1000 + k) + ".pcd";
        items.push_back({key, key});
    }
    return items;
}

/// A work function whose line depends on the item only.
json square(const BatchItem& item) {
    const int n = std::stoi(item.key.substr(4, 4));
    return {{"n", n}, {"square", n * n}};
}

std::vector<std::string> keys(const std::vector<BatchItem>& items) {
    std::vector<std::string> result;
    for (const BatchItem& item : items) result.push_back(item.key);
    return result;
}

TEST_F(Batch, ListsADirectoryByExtensionSorted) {
    for (const char* name : {"b.pcd", "A.PLY", "c.gt.json", "d.json", "e.txt", "f.pcd.bak"}) write(name, "x");
    fs::create_directories(dir_ / "sub.pcd");
    fs::create_symlink(dir_ / "nowhere.pcd", dir_ / "dangling.pcd");

    const std::vector<BatchItem> clouds = vpod::cli::list_directory(dir_, {".pcd", ".ply"});
    EXPECT_EQ(keys(clouds), (std::vector<std::string>{"A.PLY", "b.pcd"}));
    EXPECT_EQ(clouds[1].path, dir_ / "b.pcd");
    EXPECT_EQ(keys(vpod::cli::list_directory(dir_, {".json"}, {".gt.json"})), std::vector<std::string>{"d.json"});
    EXPECT_TRUE(vpod::cli::list_directory(dir_, {".obj"}).empty());
}

TEST(BatchItem, ASceneFileIsAJsonOfAnyCaseAndAScanAnythingElse) {
    for (const char* name : {"office.json", "OFFICE.JSON", "office.Json", "sub/office.json"})
        EXPECT_TRUE((BatchItem{name, name}.is_scene_file())) << name;
    for (const char* name : {"office.pcd", "office.PLY", "office.json.pcd", "json"})
        EXPECT_FALSE((BatchItem{name, name}.is_scene_file())) << name;
}

TEST_F(Batch, ListingAMissingDirectoryNamesIt) {
    try {
        vpod::cli::list_directory(dir_ / "nowhere", {".pcd"});
        FAIL() << "no error";
    } catch (const vpod::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos) << e.what();
    }
    write("file.pcd", "x");
    EXPECT_THROW(vpod::cli::list_directory(dir_ / "file.pcd", {".pcd"}), vpod::IoError);
}

TEST_F(Batch, ReadsAManifestRelativeToItself) {
    fs::create_directories(dir_ / "lists");
    write("lists/set.txt", "# office scans\n\n  one.pcd  \nsub/../two.ply\r\n/abs/three.pcd\n   # indented comment\n");
    const std::vector<BatchItem> items = vpod::cli::read_manifest(dir_ / "lists/set.txt");
    EXPECT_EQ(keys(items), (std::vector<std::string>{"one.pcd", "two.ply", "/abs/three.pcd"}));
    EXPECT_EQ(items[0].path, dir_ / "lists" / "one.pcd");
    EXPECT_EQ(items[2].path, fs::path("/abs/three.pcd"));
}

TEST_F(Batch, ManifestErrorsNameTheFileAndLine) {
    write("set.txt", "a.pcd\nb.pcd\n# c\n./a.pcd\n");
    try {
        vpod::cli::read_manifest(dir_ / "set.txt");
        FAIL() << "no error";
    } catch (const vpod::IoError& e) {
        const std::string message = e.what();
        EXPECT_NE(message.find("set.txt: line 4: a.pcd is listed twice"), std::string::npos) << message;
    }
    EXPECT_THROW(vpod::cli::read_manifest(dir_ / "missing.txt"), vpod::IoError);
}

TEST(Shard, ParsesZeroBasedSlices) {
    const vpod::cli::Shard shard = vpod::cli::parse_shard("2/8");
    EXPECT_EQ(shard.index, 2u);
    EXPECT_EQ(shard.count, 8u);
    EXPECT_EQ(vpod::cli::parse_shard("0/1").count, 1u);
    for (const char* bad : {"8/8", "1/0", "a/2", "1/", "/2", "1/2/3", "-1/2", "", "3", " 1/2", "1/2x"}) {
        try {
            vpod::cli::parse_shard(bad);
            ADD_FAILURE() << "accepted \"" << bad << '"';
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find('"' + std::string(bad) + '"'), std::string::npos) << e.what();
        }
    }
}

TEST(Shard, SlicesPartitionTheItemsByIndexModN) {
    const std::vector<BatchItem> items = numbered_items(23);
    std::multiset<std::string> seen;
    for (std::size_t i = 0; i < 4; ++i) {
        const std::vector<BatchItem> slice = vpod::cli::shard_slice(items, {i, 4});
        EXPECT_EQ(slice.size(), i < 3 ? 6u : 5u);
        for (std::size_t j = 0; j < slice.size(); ++j) EXPECT_EQ(slice[j].key, items[i + 4 * j].key);
        EXPECT_EQ(keys(slice), keys(vpod::cli::shard_slice(items, {i, 4})));  // stable
        for (const BatchItem& item : slice) seen.insert(item.key);
    }
    EXPECT_EQ(seen.size(), items.size());
    EXPECT_EQ(std::set<std::string>(seen.begin(), seen.end()).size(), items.size());
    EXPECT_EQ(vpod::cli::shard_slice(items, {25, 30}).size(), 0u);
}

TEST_F(Batch, WritesOneLinePerItemTheSameForOneAndTwoThreads) {
    const std::vector<BatchItem> items = numbered_items(40);
    const BatchCounts one = vpod::cli::run_batch(items, square, dir_ / "one.jsonl", {.threads = 1});
    const BatchCounts two = vpod::cli::run_batch(items, square, dir_ / "two.jsonl", {.threads = 2});
    EXPECT_EQ(one.done, 40u);
    EXPECT_EQ(one.failed + one.skipped, 0u);
    EXPECT_EQ(two.done, 40u);

    const std::vector<std::string> lines = sorted_lines("one.jsonl");
    ASSERT_EQ(lines.size(), 40u);
    EXPECT_EQ(lines, sorted_lines("two.jsonl"));
    EXPECT_EQ(json::parse(lines[7]), (json{{"item", "scan1007.pcd"}, {"n", 1007}, {"square", 1007 * 1007}}));
}

TEST_F(Batch, AThrowingItemBecomesAnErrorLineAndTheRunGoesOn) {
    const std::vector<BatchItem> items = numbered_items(5);
    const auto work = [](const BatchItem& item) -> json {
        if (item.key == "scan1001.pcd") throw vpod::IoError(item.path, "truncated file");
        if (item.key == "scan1003.pcd") return json::array();
        return square(item);
    };
    const BatchCounts counts = vpod::cli::run_batch(items, work, dir_ / "r.jsonl", {.threads = 2});
    EXPECT_EQ(counts.done, 3u);
    EXPECT_EQ(counts.failed, 2u);

    std::map<std::string, json> lines = by_item("r.jsonl");
    ASSERT_EQ(lines.size(), 5u);
    EXPECT_EQ(lines["scan1001.pcd"], (json{{"item", "scan1001.pcd"}, {"error", "scan1001.pcd: truncated file"}}));
    EXPECT_EQ(lines["scan1003.pcd"],
              (json{{"item", "scan1003.pcd"}, {"error", "the work function returned array, not an object"}}));
    EXPECT_EQ(lines["scan1004.pcd"]["square"], 1004 * 1004);
}

TEST_F(Batch, ResumeSkipsExactlyTheDoneItemsAndDropsATornLine) {
    const std::vector<BatchItem> items = numbered_items(6);
    // A killed run: three whole lines (one failed) and a torn fourth.
    write("r.jsonl", "{\"item\":\"scan1004.pcd\",\"n\":4}\n{\"item\":\"scan1001.pcd\",\"error\":\"x\"}\n"
                     "{\"item\":\"elsewhere.pcd\"}\n{\"item\":\"scan10");
    std::mutex mutex;
    std::set<std::string> ran;
    const auto work = [&](const BatchItem& item) {
        const std::lock_guard lock(mutex);
        ran.insert(item.key);
        return square(item);
    };
    const BatchCounts counts = vpod::cli::run_batch(items, work, dir_ / "r.jsonl", {.threads = 2, .resume = true});
    EXPECT_EQ(ran, (std::set<std::string>{"scan1000.pcd", "scan1002.pcd", "scan1003.pcd", "scan1005.pcd"}));
    EXPECT_EQ(counts.done, 4u);
    EXPECT_EQ(counts.skipped, 2u);  // elsewhere.pcd is not among the items
    EXPECT_EQ(counts.failed, 0u);

    const std::vector<std::string> lines = sorted_lines("r.jsonl");
    ASSERT_EQ(lines.size(), 7u);
    for (const std::string& line : lines) EXPECT_TRUE(json::parse(line, nullptr, false).is_object()) << line;
    EXPECT_EQ(vpod::cli::done_items(dir_ / "r.jsonl").size(), 7u);

    // Nothing left to do: a second resume runs nothing and keeps the file.
    ran.clear();
    const BatchCounts again = vpod::cli::run_batch(items, work, dir_ / "r.jsonl", {.resume = true});
    EXPECT_TRUE(ran.empty());
    EXPECT_EQ(again.skipped, 6u);
    EXPECT_EQ(sorted_lines("r.jsonl"), lines);
}

TEST_F(Batch, ResumeWithoutAResultsFileRunsEverything) {
    const BatchCounts counts = vpod::cli::run_batch(numbered_items(3), square, dir_ / "new.jsonl", {.resume = true});
    EXPECT_EQ(counts.done, 3u);
    EXPECT_EQ(counts.skipped, 0u);
}

TEST_F(Batch, WithoutResumeTheResultsFileStartsOver) {
    write("r.jsonl", "{\"item\":\"scan1000.pcd\",\"stale\":true}\n");
    vpod::cli::run_batch(numbered_items(2), square, dir_ / "r.jsonl", {});
    const std::vector<std::string> lines = sorted_lines("r.jsonl");
    ASSERT_EQ(lines.size(), 2u);
    EXPECT_FALSE(json::parse(lines[0]).contains("stale"));
}

TEST_F(Batch, AFolderLockedByOneRunIsRefusedToAnotherNamingItsPid) {
    std::optional<vpod::cli::FolderLock> first(std::in_place, dir_ / "out");
    try {
        vpod::cli::FolderLock second(dir_ / "out");
        FAIL() << "no error";
    } catch (const vpod::IoError& e) {
        EXPECT_EQ(e.file(), dir_ / "out");
        EXPECT_NE(e.problem().find("in use by another vpod run (pid " + std::to_string(::getpid()) + ")"), std::string::npos)
            << e.what();
    }
    // A RunFolder takes the same lock, whatever it would do with earlier results.
    EXPECT_THROW(vpod::cli::RunFolder(dir_ / "out", {"r.jsonl"}, vpod::cli::RunFolder::Existing::resume), vpod::IoError);
    first.reset();
    EXPECT_NO_THROW(vpod::cli::FolderLock(dir_ / "out"));
}

TEST_F(Batch, ARunFolderRefusesEarlierResultsUnlessToldWhatToDoWithThem) {
    using vpod::cli::RunFolder;
    fs::create_directories(dir_ / "out");
    write("out/other.txt", "not ours");
    {
        const RunFolder fresh(dir_ / "out", {"r.jsonl", "summary.json"}, RunFolder::Existing::refuse);
        EXPECT_EQ(fresh.results(), dir_ / "out" / "r.jsonl");
    }
    write("out/summary.json", "{}");
    try {
        RunFolder(dir_ / "out", {"r.jsonl", "summary.json"}, RunFolder::Existing::refuse);
        FAIL() << "no error";
    } catch (const vpod::IoError& e) {
        EXPECT_EQ(e.file(), dir_ / "out");
        EXPECT_NE(e.problem().find("summary.json"), std::string::npos) << e.what();
        EXPECT_NE(e.problem().find("--overwrite"), std::string::npos) << e.what();
    }
    const RunFolder resumed(dir_ / "out", {"r.jsonl", "summary.json"}, RunFolder::Existing::resume);
    EXPECT_EQ(resumed.results(), dir_ / "out" / "r.jsonl");
}

TEST_F(Batch, AnOverwritingRunReplacesTheResultsOnlyWhenItCommits) {
    using vpod::cli::RunFolder;
    fs::create_directories(dir_ / "out");
    write("out/r.jsonl", "{\"item\":\"old\"}\n");
    {
        // A run that ends without commit (it threw, or was stopped) leaves the old results whole.
        const RunFolder folder(dir_ / "out", {"r.jsonl"}, RunFolder::Existing::overwrite);
        ASSERT_NE(folder.results(), dir_ / "out" / "r.jsonl");
        vpod::cli::run_batch(numbered_items(2), square, folder.results(), {});
        EXPECT_EQ(read("out/r.jsonl"), "{\"item\":\"old\"}\n");
    }
    EXPECT_EQ(read("out/r.jsonl"), "{\"item\":\"old\"}\n");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_ / "out"), fs::directory_iterator()), 2);  // r.jsonl, the lock

    RunFolder folder(dir_ / "out", {"r.jsonl"}, RunFolder::Existing::overwrite);
    vpod::cli::run_batch(numbered_items(2), square, folder.results(), {});
    folder.commit();
    EXPECT_EQ(folder.results(), dir_ / "out" / "r.jsonl");
    EXPECT_EQ(by_item("out/r.jsonl").size(), 2u);
    EXPECT_EQ(by_item("out/r.jsonl").count("old"), 0u);
}

TEST_F(Batch, ReadersIgnoreATornLastLineAndNameABadOne) {
    write("r.jsonl", "{\"item\":\"a\",\"v\":1}\n\n{\"item\":\"b\",\"v\":2}\n{\"item\":\"c\",\"v\"");
    std::vector<int> values;
    vpod::cli::for_each_result(dir_ / "r.jsonl", [&](const json& line) { values.push_back(line["v"]); });
    EXPECT_EQ(values, (std::vector<int>{1, 2}));
    EXPECT_EQ(vpod::cli::done_items(dir_ / "r.jsonl"), (std::unordered_set<std::string>{"a", "b"}));
    EXPECT_TRUE(vpod::cli::done_items(dir_ / "missing.jsonl").empty());

    write("bad.jsonl", "{\"item\":\"a\"}\n{\"item\":\"b\",\n{\"item\":\"c\"}\n");
    try {
        vpod::cli::for_each_result(dir_ / "bad.jsonl", [](const json&) {});
        FAIL() << "no error";
    } catch (const vpod::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.jsonl: line 2: not a JSON object"), std::string::npos) << e.what();
    }
    write("nokey.jsonl", "{\"scan\":\"a\"}\n");
    EXPECT_THROW(vpod::cli::done_items(dir_ / "nokey.jsonl"), vpod::IoError);
    EXPECT_THROW(vpod::cli::for_each_result(dir_ / "missing.jsonl", [](const json&) {}), vpod::IoError);
}

TEST_F(Batch, LongLinesFromManyThreadsStayWhole) {
    const std::vector<BatchItem> items = numbered_items(200);
    const auto work = [](const BatchItem& item) { return json{{"payload", std::string(20000, item.key[7])}}; };
    EXPECT_EQ(vpod::cli::run_batch(items, work, dir_ / "r.jsonl", {.threads = 2}).done, 200u);
    const std::vector<std::string> lines = sorted_lines("r.jsonl");
    ASSERT_EQ(lines.size(), 200u);
    for (const std::string& line : lines) ASSERT_EQ(json::parse(line)["payload"].get<std::string>().size(), 20000u);
}

TEST_F(Batch, AResultsFileThatCannotBeOpenedIsNamed) {
    try {
        vpod::cli::run_batch(numbered_items(1), square, dir_ / "no" / "r.jsonl", {});
        FAIL() << "no error";
    } catch (const vpod::IoError& e) {
        EXPECT_NE(std::string(e.what()).find((dir_ / "no" / "r.jsonl").string()), std::string::npos) << e.what();
    }
    EXPECT_THROW(vpod::cli::run_batch(numbered_items(1), square, dir_ / "r.jsonl", {.threads = -1}),
                 std::invalid_argument);
}

TEST_F(Batch, PlainProgressPrintsALinePerTenPercent) {
    std::ostringstream out;
    BatchOptions options{.threads = 1, .progress = {&out, false, "scans"}};
    vpod::cli::run_batch(numbered_items(20), square, dir_ / "r.jsonl", options);
    std::vector<std::string> lines;
    std::istringstream in(out.str());
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    ASSERT_EQ(lines.size(), 11u) << out.str();
    EXPECT_EQ(lines[0], "20 scans to run, threads: 1");
    EXPECT_EQ(lines[1].rfind("2/20 scans (10 %)", 0), 0u) << lines[1];
    EXPECT_EQ(lines[10].rfind("20/20 scans (100 %), ", 0), 0u) << lines[10];
    EXPECT_NE(lines[10].find("scans/s, ETA 0s"), std::string::npos) << lines[10];
}

TEST_F(Batch, TerminalProgressRewritesOneLine) {
    std::ostringstream out;
    BatchOptions options{.threads = 2, .progress = {&out, true, "scans"}};
    const auto work = [](const BatchItem& item) {
        if (item.key == "scan1002.pcd") throw std::runtime_error("unreadable");
        return square(item);
    };
    vpod::cli::run_batch(numbered_items(5), work, dir_ / "r.jsonl", options);
    const std::string text = out.str();
    ASSERT_FALSE(text.empty());
    EXPECT_EQ(text.front(), '\r');
    EXPECT_EQ(text.back(), '\n');
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1);
    EXPECT_NE(text.find("[##############################] 5/5 scans (100 %), 1 failed, "), std::string::npos) << text;
}

}  // namespace
