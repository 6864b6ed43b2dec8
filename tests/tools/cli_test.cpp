// Runs the vpod program as a user would and checks its output and exit status.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

struct RunResult {
    int status = -1;
    std::string out;
    std::string err;
};

std::string slurp(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

class VpodCli : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = std::filesystem::temp_directory_path() /
               ("vpod_cli_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        std::filesystem::remove_all(dir_);
        std::filesystem::create_directories(dir_);
    }
    void TearDown() override { std::filesystem::remove_all(dir_); }

    RunResult run(const std::string& arguments) const {
        const std::string command = std::string(VPOD_EXE) + " " + arguments + " > " + (dir_ / "out.txt").string() +
                                    " 2> " + (dir_ / "err.txt").string();
        const int raw = std::system(command.c_str());
        return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(dir_ / "out.txt"), slurp(dir_ / "err.txt")};
    }

    static std::string data(const std::string& name) { return std::string(VPOD_DATA_DIR) + "/" + name; }

    std::filesystem::path dir_;
};

TEST_F(VpodCli, InfoReportsAnOrganizedScan) {
    const RunResult result = run("info --json " + data("pcl/office1.pcd"));
    ASSERT_EQ(result.status, 0) << result.err;
    const nlohmann::json info = nlohmann::json::parse(result.out);
    EXPECT_EQ(info["format"], "pcd-compressed");
    EXPECT_EQ(info["width"], 640);
    EXPECT_EQ(info["height"], 480);
    EXPECT_EQ(info["points"], 307200);
    EXPECT_GT(info["nan_points"].get<int>(), 0);
    EXPECT_LT(info["nan_points"].get<int>(), 307200);
    ASSERT_EQ(info["fields"].size(), 4u);
    EXPECT_EQ(info["fields"][3]["name"], "rgb");
    EXPECT_EQ(info["fields"][3]["type"], "F");
    EXPECT_EQ(info["viewpoint"]["orientation_wxyz"], nlohmann::json::array({0.0, 1.0, 0.0, 0.0}));

    const RunResult text = run("info " + data("pcl/office1.pcd"));
    ASSERT_EQ(text.status, 0);
    EXPECT_NE(text.out.find("640 x 480 (organized)"), std::string::npos) << text.out;
}

TEST_F(VpodCli, BadInputExitsWithStatusTwoAndNamesTheFile) {
    std::ofstream(dir_ / "truncated.pcd") << "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 5\nDATA binary\nabc";
    const RunResult result = run("info " + (dir_ / "truncated.pcd").string());
    EXPECT_EQ(result.status, 2);
    EXPECT_NE(result.err.find((dir_ / "truncated.pcd").string()), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("truncated"), std::string::npos) << result.err;

    const RunResult missing = run("info " + (dir_ / "absent.pcd").string());
    EXPECT_EQ(missing.status, 2);
    EXPECT_NE(missing.err.find("absent.pcd: cannot open"), std::string::npos) << missing.err;
}

TEST_F(VpodCli, ConvertRoundTripsThroughEveryFormat) {
    const std::string source = data("pcl/milk_color.pcd");
    const nlohmann::json original = nlohmann::json::parse(run("info --json " + source).out);
    for (const char* format : {"pcd-ascii", "pcd-binary", "pcd-compressed", "ply", "ply-ascii"}) {
        const std::string out = (dir_ / (std::string("milk.") + format)).string();
        const RunResult converted = run("convert " + source + " " + out + " --format " + format);
        ASSERT_EQ(converted.status, 0) << format << ": " << converted.err;
        const RunResult info = run("info --json " + out);
        ASSERT_EQ(info.status, 0) << format << ": " << info.err;
        const nlohmann::json copy = nlohmann::json::parse(info.out);
        EXPECT_EQ(copy["points"], original["points"]) << format;
        EXPECT_EQ(copy["bbox"], original["bbox"]) << format;
        EXPECT_EQ(copy["nan_points"], original["nan_points"]) << format;
    }
}

TEST_F(VpodCli, FailedConvertLeavesTheExistingOutputAlone) {
    const std::filesystem::path out = dir_ / "kept.pcd";
    ASSERT_EQ(run("convert " + data("pcl/octants.pcd") + " " + out.string()).status, 0);
    const std::string before = slurp(out);
    std::ofstream(dir_ / "bad.pcd") << "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\n1 2 3\n";
    EXPECT_EQ(run("convert " + (dir_ / "bad.pcd").string() + " " + out.string()).status, 2);
    EXPECT_EQ(slurp(out), before);
}

TEST_F(VpodCli, UsageErrorsExitWithStatusOne) {
    EXPECT_EQ(run("convert " + data("pcl/octants.pcd") + " " + (dir_ / "out.unknown").string()).status, 1);
    EXPECT_EQ(run("convert a.pcd b.pcd --format tiff").status, 1);
    EXPECT_EQ(run("").status, 1);
    EXPECT_EQ(run("--help").status, 0);
}

}  // namespace
