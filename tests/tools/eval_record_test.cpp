#include "vpod/eval_record.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>

namespace vpod::cli {
namespace {

ScanRecord sample_record() {
    ScanRecord record;
    ClusterRecord cluster;
    cluster.cluster = 3;
    cluster.points = 812;
    cluster.truth = {4, 0.75, "chair", "office_chair"};
    cluster.kept = true;
    cluster.nearest_full = NearestModel{0.25f, "chair"};
    cluster.nearest_any = NearestModel{0.125f, "table"};
    cluster.class_rank = 3;
    CandidateRecord table;
    static_cast<CandidateEvidence&>(table) = {0.125f, AlignmentVerdict::aligned, 0.7, 0.25, 300};
    table.object_class = "table";
    cluster.candidates.push_back(table);
    CandidateRecord chair;
    static_cast<CandidateEvidence&>(chair) = {0.5f, AlignmentVerdict::tilted, 0.0, 0.0, 0};
    chair.object_class = "chair";
    chair.object_pose = FloorPose{{1.5f, -2.0f, 0.0f}, 0.5f};
    cluster.candidates.push_back(chair);
    record.clusters.push_back(cluster);
    record.clusters.push_back(ClusterRecord{});
    record.furniture.push_back({TruthObject{4, "chair", FloorPose{{1.5f, -2.0f, 0.0f}, 0.25f}, 1, "office_chair"}, true, true, false});
    record.furniture.push_back({TruthObject{6, "table", FloorPose{{3.0f, 1.0f, 0.0f}, 0.0f}, 0, "round_table"}, false, false, false});
    return record;
}

TEST(EvalRecord, ALineReadsBackToTheSameRecord) {
    const nlohmann::json line = scan_record_json(sample_record());
    const ScanRecord read = scan_record_from_json(nlohmann::json::parse(line.dump()));
    EXPECT_EQ(scan_record_json(read), line);
    ASSERT_EQ(read.clusters.size(), 2u);
    EXPECT_EQ(read.clusters[0].truth.furniture_class, std::optional<std::string>("chair"));
    ASSERT_EQ(read.clusters[0].candidates.size(), 2u);
    EXPECT_EQ(read.clusters[0].candidates[0].unoccluded_points, 300u);
    EXPECT_EQ(read.clusters[0].candidates[1].alignment, AlignmentVerdict::tilted);
    ASSERT_TRUE(read.clusters[0].candidates[1].object_pose.has_value());
    EXPECT_FLOAT_EQ(read.clusters[0].candidates[1].object_pose->position.y(), -2.0f);
    EXPECT_FALSE(read.clusters[1].nearest_full.has_value());
    EXPECT_EQ(read.clusters[0].class_rank, std::optional<std::uint32_t>(3));
    EXPECT_EQ(read.clusters[1].class_rank, std::nullopt);
    EXPECT_EQ(line["clusters"][0]["class_rank"], 3);
    EXPECT_TRUE(line["clusters"][1]["class_rank"].is_null());
    EXPECT_EQ(read.clusters[0].truth.object_type, "office_chair");
    ASSERT_EQ(read.furniture.size(), 2u);
    EXPECT_EQ(read.furniture[0].object.label, 4u);
    EXPECT_EQ(read.furniture[0].object.type, "office_chair");
    EXPECT_TRUE(read.furniture[0].seen);
    EXPECT_TRUE(read.furniture[0].own_cluster);
    EXPECT_FALSE(read.furniture[0].own_segmented_cluster);
    EXPECT_EQ(read.furniture[1].object.type, "round_table");
    EXPECT_FALSE(read.furniture[1].seen);
}

/// The message scan_record_from_json gives for `line`, or "" when it accepts it.
std::string refusal(const nlohmann::json& line) {
    try {
        scan_record_from_json(line);
    } catch (const std::invalid_argument& error) {
        return error.what();
    }
    return "";
}

TEST(EvalRecord, BadValuesAreRefusedWithTheirPointer) {
    const nlohmann::json good = scan_record_json(sample_record());
    nlohmann::json line = good;
    line["clusters"][0]["candidates"][1][0] = -1.0;
    EXPECT_EQ(refusal(line), "/clusters/0/candidates/1/0: not a distance >= 0");
    line = good;
    line["clusters"][0]["share"] = 1.5;
    EXPECT_EQ(refusal(line), "/clusters/0/share: not in [0, 1]");
    line = good;
    line["clusters"][0]["cluster"] = 1.5e91;  // as the results fuzzer found: a float read into a count
    EXPECT_EQ(refusal(line), "/clusters/0/cluster: not a whole number in range");
    line = good;
    line["clusters"][0]["points"] = std::int64_t{-3};
    EXPECT_EQ(refusal(line), "/clusters/0/points: not a whole number in range");
    line = good;
    line["clusters"][0]["full"][1] = 7;
    EXPECT_EQ(refusal(line), "/clusters/0/full/1: wrong type (number)");
    line = good;
    line["furniture"][0].erase("yaw_rad");
    EXPECT_EQ(refusal(line), "/furniture/0: missing \"yaw_rad\"");
    line = good;
    line["clusters"][0]["candidates"][1][6][2] = "up";
    EXPECT_EQ(refusal(line), "/clusters/0/candidates/1/6/2: not a number");
    line = good;
    line["furniture"][0]["symmetry"] = -2;
    EXPECT_EQ(refusal(line), "/furniture/0/symmetry: negative");
    line = good;
    line["clusters"][0]["candidates"][0][2] = "verified";
    EXPECT_EQ(refusal(line), "/clusters/0/candidates/0/2: not an alignment verdict");
    line = good;
    line["clusters"][0]["candidates"][0][3] = 1.5;
    EXPECT_EQ(refusal(line), "/clusters/0/candidates/0/3: not in [0, 1]");
    line = good;
    line["furniture"][0]["class"] = "other";
    EXPECT_EQ(refusal(line), "/furniture/0/class: not chair or table");
    line = good;
    line["furniture"][0]["seen"] = false;
    EXPECT_EQ(refusal(line), "/furniture/0/own_cluster: true for an object not seen");
    line = good;
    line["clusters"][0].erase("type");
    EXPECT_EQ(refusal(line), "/clusters/0: missing \"type\"");
    line = good;
    line["clusters"][0]["class_rank"] = 0;
    EXPECT_EQ(refusal(line), "/clusters/0/class_rank: not in [1, 32]");
    line["clusters"][0]["class_rank"] = 33;
    EXPECT_EQ(refusal(line), "/clusters/0/class_rank: not in [1, 32]");
    line = good;
    line["clusters"][1]["class_rank"] = 1;
    EXPECT_EQ(refusal(line), "/clusters/1/class_rank: a rank for a cluster that is not furniture");
    line = good;
    line["clusters"][0].erase("class_rank");
    EXPECT_EQ(refusal(line), "/clusters/0: missing \"class_rank\"");
    line = good;
    line.erase("record");  // a line of an older vpod
    EXPECT_NE(refusal(line).find("run the evaluation again"), std::string::npos) << refusal(line);
    line = good;
    line["record"] = 2;  // before the object level's types
    EXPECT_EQ(refusal(line), "/record: record format 2, this build reads 5 (results of another vpod version: run the "
                             "evaluation again)");
    line = good;
    line["record"] = 3;  // before the class ranks: such a line has none to read
    for (nlohmann::json& cluster : line["clusters"]) cluster.erase("class_rank");
    EXPECT_EQ(refusal(line), "/record: record format 3, this build reads 5 (results of another vpod version: run the "
                             "evaluation again)");
    line = good;
    line["record"] = 4;  // before the plain clustering's dashed line: no own_segmented_cluster
    for (nlohmann::json& furniture : line["furniture"]) furniture.erase("own_segmented_cluster");
    EXPECT_EQ(refusal(line), "/record: record format 4, this build reads 5 (results of another vpod version: run the "
                             "evaluation again)");
    line = good;
    line["furniture"][1]["own_segmented_cluster"] = true;
    EXPECT_EQ(refusal(line), "/furniture/1/own_segmented_cluster: true for an object not seen");
    EXPECT_EQ(refusal(nlohmann::json::array()), "/: missing \"clusters\"");
    EXPECT_EQ(refusal(good), "");
}

}  // namespace
}  // namespace vpod::cli
