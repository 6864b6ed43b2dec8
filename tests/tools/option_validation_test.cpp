// Every numeric option refuses what it cannot mean (NaN, infinity, negative or wrapped whole
// numbers, neighbour counts past the kernels' limits) as a usage error (exit status 1) whose
// message names the option, before any input is read.

#include "../support/run_vpod.hpp"
#include "../support/scratch_dir.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

namespace {

using vpod::test::RunResult;

class OptionValidation : public vpod::test::ScratchDirTest {
protected:
    RunResult run(const std::string& arguments) const { return vpod::test::run_vpod(arguments, dir_); }

    /// `command` followed by each value of `option` is refused, naming the option.
    void expect_refused(const std::string& command, const std::string& option, const std::vector<std::string>& values) {
        for (const std::string& value : values) {
            const RunResult result = run(command + " " + option + " " + value);
            EXPECT_EQ(result.status, 1) << command << " " << option << " " << value << "\n" << result.err;
            EXPECT_NE(result.err.find(option.substr(0, option.find(' '))), std::string::npos)
                << option << " " << value << ": " << result.err;
        }
    }

    /// A small cloud: a 10 x 10 grid 1 cm apart, 10 cm above the floor.
    std::string small_cloud() const {
        const std::string path = (dir_ / "grid.xyz").string();
        std::ofstream out(path);
        for (int i = 0; i < 10; ++i)
            for (int j = 0; j < 10; ++j) out << 0.01 * i << " " << 0.01 * j << " 0.1\n";
        return path;
    }
};

TEST_F(OptionValidation, SegmentRefusesBadNumbers) {
    const std::string segment = "segment absent.pcd --out-json " + (dir_ / "c.json").string();
    expect_refused(segment, "--sor-k", {"1e8", "100000000", "1001", "-1", "4294967296", "2.5"});
    expect_refused(segment, "--ground-z", {"nan", "inf", "-inf", "1e400", "1e39", "+inf"});
    expect_refused(segment, "--leaf", {"nan", "inf", "-0.01"});
    expect_refused(segment, "--tolerance", {"nan", "inf", "0"});
    expect_refused(segment, "--sor-std", {"nan", "-inf"});
    expect_refused(segment, "--min-points", {"-1", "18446744073709551616", "1e3"});
    expect_refused(segment, "--max-points", {"-1", "18446744073709551616"});
    expect_refused(segment, "--min-points 10 --max-points", {"5"});
}

TEST_F(OptionValidation, SegmentAcceptsTheLimitsAndReportsFarPoints) {
    const std::string cloud = small_cloud();
    std::ofstream(cloud, std::ios::app) << "9.2e16 0 1\n3.4e38 3.4e38 3.4e38\n";
    const RunResult result = run("segment " + cloud + " --out-json " + (dir_ / "c.json").string() +
                                 " --sor-k 1000 --min-points 1 --max-points 18446744073709551615 --ground-z -0.5");
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_NE(result.out.find("2 dropped beyond"), std::string::npos) << result.out;
    EXPECT_NE(vpod::test::slurp(dir_ / "c.json").find("\"far_points\": 2"), std::string::npos);
}

TEST_F(OptionValidation, VfhRefusesBadNumbers) {
    const std::string vfh = "vfh absent.pcd --out " + (dir_ / "v.csv").string();
    expect_refused(vfh, "--normal-k", {"1e8", "100000000", "1001", "0", "-3"});
    expect_refused(vfh, "--normal-radius", {"nan", "inf", "0"});
    expect_refused(vfh, "--viewpoint", {"nan 0 0", "0 inf 0"});
}

TEST_F(OptionValidation, SeedsAreWholeNumbersThatFitSixtyFourBits) {
    const std::string out = " --out " + (dir_ / "out").string();
    const std::vector<std::string> bad_seeds{"-1", "18446744073709551616", "1.5", "1e3", "0x10"};
    expect_refused("synth office --json-only" + out, "--seed", bad_seeds);
    expect_refused("synth office --json-only" + out, "--count", {"-1", "1e3", "0", "10001"});
    expect_refused("acquire --builtin chair" + out, "--seed", bad_seeds);
    expect_refused("db build --default --out " + (dir_ / "db.vpod").string(), "--seed", bad_seeds);
    // The largest seed is a seed.
    const RunResult largest = run("synth office --json-only --seed 18446744073709551615" + out);
    EXPECT_EQ(largest.status, 0) << largest.err;
}

TEST_F(OptionValidation, AcquireAndDbRefuseNonFiniteSizes) {
    const std::string out = " --out " + (dir_ / "out").string();
    expect_refused("acquire --mesh absent.obj --class chair" + out, "--scale", {"nan", "inf", "0"});
    expect_refused("acquire --mesh absent.obj --class chair" + out, "--height-m", {"nan", "inf"});
    expect_refused("acquire --builtin chair" + out, "--param", {"seat_height=nan", "seat_height=inf", "seat_height=0.5x"});
    const std::string build = "db build --models absent --out " + (dir_ / "db.vpod").string();
    expect_refused(build, "--step", {"nan", "inf", "0"});
    expect_refused(build, "--min-extent", {"nan", "inf"});
    expect_refused(build, "--max-extent", {"nan", "inf"});
    expect_refused(build, "--normal-radius", {"nan", "inf"});
    expect_refused(build, "--leaf", {"nan", "inf"});
    expect_refused(build, "--min-points", {"-5", "18446744073709551616"});
}

}  // namespace
