// vpod eval and vpod eval merge from the command line, on two tiny scenes and the chairs-only
// database of the engine tests.

#include "../support/chair_scenes.hpp"
#include "../support/run_vpod.hpp"
#include "../support/scratch_dir.hpp"

#include "vpod/batch.hpp"
#include "vpod/engine/database_file.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace vpod {
namespace {

using test::run_vpod;
using test::slurp;

class EvalCli : public test::ScratchDirTest {
protected:
    void SetUp() override {
        ScratchDirTest::SetUp();
        std::filesystem::create_directories(dir_ / "scenes");
        db_ = (dir_ / "chairs.vpod").string();
        save_database(test::chair_database(), db_);
        // A lone chair (found by every method) and a board like a chair back (fools VFH only).
        std::ofstream(dir_ / "scenes" / "a_chair.json")
            << R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [{"builtin": "four_leg_chair", "class": "chair",
                   "position": [2.2, 0.6, 0], "yaw_deg": 200}]})";
        std::ofstream(dir_ / "scenes" / "b_board.json")
            << R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [{"builtin": "board", "params": {"width": 0.44,
                   "height": 0.45}, "position": [2.0, -0.3, 0], "yaw_deg": 180}]})";
    }
    test::RunResult run(const std::string& arguments) const { return run_vpod(arguments, dir_); }
    std::string eval(const std::string& out, const std::string& more = "") const {
        return "eval --scenes " + (dir_ / "scenes").string() + " --db " + db_ + " --out " + (dir_ / out).string() + " " +
               more;
    }
    nlohmann::json summary(const std::string& out) const {
        return nlohmann::json::parse(slurp(dir_ / out / "summary.json"));
    }
    std::vector<std::string> lines(const std::string& out) const {
        std::istringstream text(slurp(dir_ / out / "results.jsonl"));
        std::vector<std::string> found;
        for (std::string line; std::getline(text, line);) found.push_back(line);
        return found;
    }

    std::string db_;
};

TEST_F(EvalCli, ScoresEachMethodAndWritesEveryOutput) {
    const test::RunResult result = run(eval("all", "--threads 1"));
    ASSERT_EQ(result.status, 0) << result.err;
    const nlohmann::json s = summary("all");
    EXPECT_EQ(s["scans"], 2);
    EXPECT_EQ(s["failed_scans"], 0);
    EXPECT_EQ(s["max_possible_tpr"], 1.0);
    EXPECT_EQ(s["methods"]["vpod_two_way"]["best_tpr"], 1.0);
    EXPECT_EQ(s["methods"]["vpod_two_way"]["fpr_at_best_tpr"], 0.0);
    EXPECT_EQ(s["clusters"]["furniture"], 1);
    EXPECT_EQ(s["clusters"]["other"], 1);
    for (const char* method : {"vfh_full", "vfh_full_prefilter", "vfh_partial", "vpod", "vpod_two_way"})
        for (const char* key : {"best_tpr", "fpr_at_best_tpr", "tpr_at_fpr_5", "auc"})
            EXPECT_TRUE(s["methods"][method][key].is_number()) << method << " " << key;
    for (const char* method : {"vpod", "vpod_two_way"}) {
        const nlohmann::json& objects = s["objects"][method];
        EXPECT_EQ(objects["recall"], 1.0) << method;
        EXPECT_EQ(objects["found"], 1) << method;
        EXPECT_EQ(objects["seen"], 1) << method;
        EXPECT_EQ(objects["total"], 1) << method;
        EXPECT_EQ(objects["false_furniture"], 0) << method;  // the board fools no VPOD
        EXPECT_EQ(objects["false_furniture_per_scan"], 0.0) << method;
        EXPECT_EQ(objects["scans"], 2) << method;
        EXPECT_EQ(objects["by_class"]["chair"]["found"], 1) << method;
        EXPECT_TRUE(objects["by_class"]["table"]["recall"].is_null()) << method;  // no table seen
        EXPECT_EQ(objects["by_type"], nlohmann::json::parse(R"([{"class": "chair", "type": "four_leg_chair",
                                                                 "recall": 1.0, "found": 1, "seen": 1, "total": 1}])"))
            << method;
    }
    EXPECT_EQ(s["furniture_objects"]["total"], 1);
    // The chair's cluster is the one furniture cluster, and a chairs-only database ranks a chair first.
    const nlohmann::json all_depths = nlohmann::json::parse(R"({"1": 1.0, "4": 1.0, "8": 1.0, "16": 1.0, "32": 1.0})");
    const nlohmann::json chair = {{"clusters", 1}, {"no_descriptor", 0}, {"at", all_depths}};
    EXPECT_EQ(s["candidate_recall"], nlohmann::json({{"depth", 32}, {"clusters", 1}, {"no_descriptor", 0},
                                                     {"at", all_depths}, {"by_type", {{"four_leg_chair", chair}}}}));
    EXPECT_EQ(lines("all").size(), 2u);
    const std::string csv = slurp(dir_ / "all" / "roc.csv");
    EXPECT_EQ(csv.rfind("method,threshold,true_positives,false_positives,positives,negatives,tpr,fpr\n", 0), 0u);
    // The board is a chair to every plain VFH once the threshold lets it in, never to VPOD.
    for (const std::string method : {"vfh_full", "vfh_full_prefilter", "vfh_partial", "vpod", "vpod_two_way"}) {
        const std::size_t last = csv.rfind("\n" + method + ",");
        ASSERT_NE(last, std::string::npos) << method;
        const std::string row = csv.substr(last + 1, csv.find('\n', last + 1) - last - 1);
        EXPECT_EQ(row.substr(row.find(',', method.size() + 1) + 1),
                  method.starts_with("vpod") ? "1,0,1,1,1.000000,0.000000" : "1,1,1,1,1.000000,1.000000")
            << row;
    }
    EXPECT_NE(slurp(dir_ / "all" / "report.md").find("| vpod_two_way | 100.0 %"), std::string::npos);
    EXPECT_EQ(slurp(dir_ / "all" / "roc.png").substr(1, 3), "PNG");
    EXPECT_NE(slurp(dir_ / "all" / "roc.svg").find("<svg"), std::string::npos);
}

TEST_F(EvalCli, TheReportAndSummaryLeadWithObjectRecallThenCandidateRecall) {
    const test::RunResult result = run(eval("all", "--threads 1"));
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_NE(result.out.find("vpod_two_way object recall 1.000 (1 of 1 chairs and tables seen), 0.00 false furniture per scan"),
              std::string::npos)
        << result.out;
    EXPECT_NE(result.out.find("candidate recall@1/4/8/16/32: 100.0 % / 100.0 % / 100.0 % / 100.0 % / 100.0 % of 1 "
                              "furniture clusters (0 without a VFH)\n"),
              std::string::npos)
        << result.out;
    const std::string report = slurp(dir_ / "all" / "report.md");
    const std::size_t first = report.find("\n## ");
    ASSERT_NE(first, std::string::npos) << report;
    const std::size_t second = report.find("\n## ", first + 1);
    const std::string section = report.substr(first + 1, second - first);
    EXPECT_EQ(section.rfind("## Objects found\n", 0), 0u) << report;
    EXPECT_NE(section.find("**Object recall 100.0 %** (1 of 1 chairs and tables seen), **0.00 false furniture per scan**"),
              std::string::npos)
        << section;
    EXPECT_NE(section.find("| vpod_two_way | 100.0 % | 1 / 1 | 0.00 | 0 | 0 | 0 | 0 | 0 |"), std::string::npos) << section;
    EXPECT_NE(section.find("| chair | four_leg_chair | 1 / 1 | 1 / 1 (100.0 %) | 1 / 1 (100.0 %) |"), std::string::npos)
        << section;
    const std::size_t third = report.find("\n## ", second + 1);
    const std::string recall = report.substr(second + 1, third - second);
    EXPECT_EQ(recall.rfind("## Candidate recall\n", 0), 0u) << report;
    EXPECT_NE(recall.find("| k | all (1) | four_leg_chair (1) |\n|---|---|---|\n| 1 | 100.0 % | 100.0 % |\n"),
              std::string::npos)
        << recall;
    EXPECT_NE(recall.find("| 32 | 100.0 % | 100.0 % |\n"), std::string::npos) << recall;
    EXPECT_EQ(report.substr(third + 1).rfind("## Clusters: the paper's ROC", 0), 0u) << report;
    // summary.json too: the object level is its first key, candidate recall next, the paper's ROC after them.
    const nlohmann::ordered_json s = nlohmann::ordered_json::parse(slurp(dir_ / "all" / "summary.json"));
    ASSERT_GE(s.size(), 2u);
    EXPECT_EQ(s.begin().key(), "objects");
    EXPECT_EQ(std::next(s.begin()).key(), "candidate_recall");
    EXPECT_EQ(s["objects"].begin().key(), "vpod_two_way");
}

TEST_F(EvalCli, AMeshObjectCountsUnderItsFilesNameFromASceneOrAScan) {
    // A tetrahedron table no database entry resembles, beside the chair.
    const std::filesystem::path meshes = dir_ / "mesh_scenes" / "meshes";
    std::filesystem::create_directories(meshes);
    std::ofstream(meshes / "tetra.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::ofstream(dir_ / "mesh_scenes" / "tetra.json")
        << R"({"sensor": {"position": [0, 0, 1.5]}, "objects": [{"mesh": "meshes/tetra.obj", "scale": 0.6, "class": "table",
               "position": [2.5, -0.8, 0]}]})";
    const std::string expected = R"([{"class": "table", "type": "tetra", "recall": 0.0, "found": 0, "seen": 1, "total": 1}])";
    test::RunResult result = run("eval --scenes " + (dir_ / "mesh_scenes").string() + " --db " + db_ + " --out " +
                                 (dir_ / "from_scene").string());
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_EQ(summary("from_scene")["objects"]["vpod_two_way"]["by_type"], nlohmann::json::parse(expected));

    std::filesystem::create_directories(dir_ / "scans");
    result = run("scan " + (dir_ / "mesh_scenes" / "tetra.json").string() + " --out " + (dir_ / "scans" / "tetra.pcd").string());
    ASSERT_EQ(result.status, 0) << result.err;
    result = run("eval --scenes " + (dir_ / "scans").string() + " --db " + db_ + " --out " + (dir_ / "from_scan").string());
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_EQ(summary("from_scan")["objects"]["vpod_two_way"]["by_type"], nlohmann::json::parse(expected));
}

TEST_F(EvalCli, MergedShardsGiveTheUnshardedReport) {
    ASSERT_EQ(run(eval("all", "--threads 1")).status, 0);
    for (const char* shard : {"0/2", "1/2"}) {
        const test::RunResult result = run(eval(std::string("shard") + shard[0], std::string("--threads 2 --shard ") + shard));
        ASSERT_EQ(result.status, 0) << result.err;
        EXPECT_EQ(lines(std::string("shard") + shard[0]).size(), 1u);
    }
    const test::RunResult merged =
        run("eval merge " + (dir_ / "shard0").string() + " " + (dir_ / "shard1").string() + " --out " + (dir_ / "merged").string());
    ASSERT_EQ(merged.status, 0) << merged.err;
    for (const char* file : {"summary.json", "roc.csv", "report.md"})
        EXPECT_EQ(slurp(dir_ / "merged" / file), slurp(dir_ / "all" / file)) << file;
    // One thread or two, sharded or not: the same lines.
    std::vector<std::string> all = lines("all"), sharded = lines("shard0");
    sharded.push_back(lines("shard1").at(0));
    std::sort(all.begin(), all.end());
    std::sort(sharded.begin(), sharded.end());
    EXPECT_EQ(all, sharded);

    // A scan in two shards would count twice: refused, naming the file.
    const test::RunResult twice =
        run("eval merge " + (dir_ / "all").string() + " " + (dir_ / "shard1").string() + " --out " + (dir_ / "twice").string());
    EXPECT_EQ(twice.status, 2);
    EXPECT_NE(twice.err.find("shard1/results.jsonl"), std::string::npos) << twice.err;
}

TEST_F(EvalCli, AnUnreadableSceneIsReportedAndTheRunGoesOn) {
    std::ofstream(dir_ / "scenes" / "c_broken.json") << R"({"sensor": {"position": [0, 0]}, "objects": []})";
    const test::RunResult result = run(eval("out", "--threads 2"));
    EXPECT_EQ(result.status, 11) << result.err;  // 10 + one failed scan
    // stderr names the scan and why, not only how many failed.
    EXPECT_NE(result.err.find("vpod: failed: c_broken.json: "), std::string::npos) << result.err;
    const nlohmann::json s = summary("out");
    EXPECT_EQ(s["scans"], 2);
    EXPECT_EQ(s["failed_scans"], 1);
    bool error_line = false;
    for (const std::string& line : lines("out")) {
        const nlohmann::json json = nlohmann::json::parse(line);
        if (json.contains("error")) {
            error_line = true;
            EXPECT_EQ(json["item"], "c_broken.json");
            EXPECT_NE(json["error"].get<std::string>().find("c_broken.json"), std::string::npos) << json.dump();
        }
    }
    EXPECT_TRUE(error_line);
    EXPECT_NE(slurp(dir_ / "out" / "report.md").find("c_broken.json"), std::string::npos);

    // Resuming skips all three (the failure is an outcome too) and reports the same.
    const std::string before = slurp(dir_ / "out" / "summary.json");
    const test::RunResult resumed = run(eval("out", "--resume"));
    EXPECT_EQ(resumed.status, 11);
    EXPECT_NE(resumed.out.find("3 skipped"), std::string::npos) << resumed.out;
    EXPECT_EQ(slurp(dir_ / "out" / "summary.json"), before);
}

TEST_F(EvalCli, AnOutputFolderInUseByAnotherRunIsLeftAlone) {
    // This process stands in for a first run still going: it holds the folder's lock.
    std::filesystem::create_directories(dir_ / "busy");
    std::ofstream(dir_ / "busy" / "results.jsonl") << "{\"item\":\"a_chair.json\",\"running\":true}\n";
    const std::string before = slurp(dir_ / "busy" / "results.jsonl");
    const cli::FolderLock first(dir_ / "busy");
    for (const char* more : {"", "--resume", "--overwrite"}) {
        const test::RunResult second = run(eval("busy", more));
        EXPECT_EQ(second.status, 2) << more;
        EXPECT_NE(second.err.find("in use by another vpod run (pid " + std::to_string(::getpid()) + ")"), std::string::npos)
            << second.err;
        EXPECT_EQ(slurp(dir_ / "busy" / "results.jsonl"), before) << more;
        EXPECT_FALSE(std::filesystem::exists(dir_ / "busy" / "summary.json")) << more;
    }
}

TEST_F(EvalCli, ARerunNeedsResumeOrOverwriteAndOverwriteReplacesTheOutputs) {
    ASSERT_EQ(run(eval("out", "--threads 1")).status, 0);
    std::ofstream(dir_ / "out" / "summary.json") << "{\"scans\": 99}\n";  // to see it replaced
    const std::vector<std::string> before = lines("out");

    const test::RunResult again = run(eval("out"));
    EXPECT_EQ(again.status, 2);
    EXPECT_NE(again.err.find("--overwrite"), std::string::npos) << again.err;
    EXPECT_EQ(lines("out"), before);
    EXPECT_EQ(summary("out")["scans"], 99);

    EXPECT_EQ(run(eval("out", "--resume --overwrite")).status, 1);

    const test::RunResult overwritten = run(eval("out", "--overwrite --threads 1"));
    ASSERT_EQ(overwritten.status, 0) << overwritten.err;
    EXPECT_EQ(lines("out").size(), 2u);
    EXPECT_EQ(summary("out")["scans"], 2);
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir_ / "out")) names.push_back(entry.path().filename());
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{".vpod.lock", "config.json", "report.md", "results.jsonl", "roc.csv",
                                               "roc.png", "roc.svg", "summary.json"}));
}

TEST_F(EvalCli, AnOutputThatIsAnInputIsRefused) {
    // The scans' folder as --out: summary.json would become a scene of the next run.
    ASSERT_EQ(run(eval("out", "--threads 1")).status, 0);
    std::filesystem::copy_file(dir_ / "out" / "summary.json", dir_ / "scenes" / "summary.json");
    const test::RunResult result = run("eval --scenes " + (dir_ / "scenes").string() + " --db " + db_ + " --out " +
                                       (dir_ / "scenes").string() + " --resume");
    EXPECT_EQ(result.status, 1);
    EXPECT_NE(result.err.find("summary.json"), std::string::npos) << result.err;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "scenes" / "results.jsonl"));
}

TEST_F(EvalCli, BadArgumentsAndInputsExitWithTheirStatus) {
    EXPECT_EQ(run("eval --scenes " + (dir_ / "scenes").string() + " --out " + (dir_ / "x").string()).status, 1);  // no --db
    EXPECT_EQ(run(eval("x", "--shard 2/2")).status, 1);
    const test::RunResult no_db = run("eval --scenes " + (dir_ / "scenes").string() + " --db " + (dir_ / "none.vpod").string() +
                                      " --out " + (dir_ / "x").string());
    EXPECT_EQ(no_db.status, 2);
    EXPECT_NE(no_db.err.find("none.vpod"), std::string::npos) << no_db.err;
    const test::RunResult no_shard = run("eval merge " + (dir_ / "nowhere").string() + " --out " + (dir_ / "m").string());
    EXPECT_EQ(no_shard.status, 2);
    EXPECT_NE(no_shard.err.find("nowhere"), std::string::npos) << no_shard.err;
}

}  // namespace
}  // namespace vpod
