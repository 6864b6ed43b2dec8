#include "vpod/engine/decision.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

CandidateEvidence aligned(float distance, double score, double two_way_score, std::uint32_t unoccluded = 500) {
    return {distance, AlignmentVerdict::aligned, score, two_way_score, unoccluded};
}

TEST(Judge, TestsRunInTheirOrder) {
    const DecisionRule rule;  // 100 points, 0.6, two-way 0.7
    EXPECT_EQ(judge(aligned(1, 0.9, 0.9), rule), CandidateVerdict::verified);
    for (const auto& [alignment, verdict] :
         {std::pair{AlignmentVerdict::icp_failed, CandidateVerdict::icp_failed},
          std::pair{AlignmentVerdict::tilted, CandidateVerdict::tilted},
          std::pair{AlignmentVerdict::off_floor, CandidateVerdict::off_floor}}) {
        CandidateEvidence c = aligned(1, 0.9, 0.9);
        c.alignment = alignment;
        EXPECT_EQ(judge(c, rule), verdict);
    }
    // Each test only once the ones before it pass.
    EXPECT_EQ(judge(aligned(1, 0.1, 0.1, 99), rule), CandidateVerdict::little_evidence);
    EXPECT_EQ(judge(aligned(1, 0.59, 0.1), rule), CandidateVerdict::low_score);
    EXPECT_EQ(judge(aligned(1, 0.6, 0.74), rule), CandidateVerdict::low_two_way_score);
    EXPECT_EQ(judge(aligned(1, 0.6, 0.75, 100), rule), CandidateVerdict::verified);  // bounds included

    DecisionRule one_way = rule;
    one_way.use_two_way_score = false;
    EXPECT_EQ(judge(aligned(1, 0.6, 0.0), one_way), CandidateVerdict::verified);

    DecisionRule plain_vfh;
    plain_vfh.verify = false;
    CandidateEvidence unaligned;
    EXPECT_EQ(judge(unaligned, plain_vfh), CandidateVerdict::verified);
}

TEST(Decide, TheBestVerifiedCandidateIsChosenElseTheBestRejectedIsReported) {
    const DecisionRule rule;
    const std::vector<CandidateEvidence> candidates{aligned(1, 0.95, 0.3),   // rejected: two-way
                                                    aligned(2, 0.7, 0.8),    // 0.56
                                                    aligned(3, 0.8, 0.9),    // 0.72: chosen
                                                    aligned(4, 0.9, 0.8)};   // 0.72, but later
    Decision decision = decide(candidates, rule);
    EXPECT_EQ(decision.chosen, std::optional<std::size_t>(2));
    EXPECT_EQ(decision.best, decision.chosen);

    // Within a VFH threshold only.
    decision = decide(candidates, rule, 2.5f);
    EXPECT_EQ(decision.chosen, std::optional<std::size_t>(1));
    decision = decide(candidates, rule, 1.0f);
    EXPECT_FALSE(decision.chosen);
    EXPECT_EQ(decision.best, std::optional<std::size_t>(0));
    EXPECT_FALSE(decide(candidates, rule, 0.5f).best);
    EXPECT_FALSE(decide({}, rule).best);

    // One-way ranks by the score alone.
    DecisionRule one_way = rule;
    one_way.use_two_way_score = false;
    EXPECT_EQ(decide(candidates, one_way).chosen, std::optional<std::size_t>(0));

    // Plain VFH: the nearest, whatever verification found.
    DecisionRule plain_vfh;
    plain_vfh.verify = false;
    EXPECT_EQ(decide(candidates, plain_vfh).chosen, std::optional<std::size_t>(0));
    EXPECT_EQ(decide(candidates, plain_vfh, 3.5f).chosen, std::optional<std::size_t>(0));
}

TEST(Decide, RanksBeforeIsAStrictOrderAndAgreesWithDecide) {
    const DecisionRule rule;
    const std::vector<CandidateEvidence> candidates{aligned(1, 0.8, 0.9), aligned(1, 0.8, 0.9), aligned(2, 0.2, 0.9),
                                                    aligned(3, 0.9, 0.2)};
    for (std::size_t a = 0; a < candidates.size(); ++a) {
        EXPECT_FALSE(ranks_before(candidates[a], a, candidates[a], a, rule));
        for (std::size_t b = 0; b < candidates.size(); ++b) {
            if (a == b) continue;
            EXPECT_NE(ranks_before(candidates[a], a, candidates[b], b, rule),
                      ranks_before(candidates[b], b, candidates[a], a, rule));
        }
    }
    EXPECT_TRUE(ranks_before(candidates[0], 0, candidates[1], 1, rule));  // equal: the earlier
    EXPECT_EQ(decide(candidates, rule).chosen, std::optional<std::size_t>(0));
}

TEST(Decide, BadRulesAreRefusedAndVerdictsHaveNames) {
    DecisionRule rule;
    rule.min_score = 1.5;
    EXPECT_THROW(validate_decision_rule(rule), std::invalid_argument);
    rule = {};
    rule.min_two_way_score = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(validate_decision_rule(rule), std::invalid_argument);
    EXPECT_NO_THROW(validate_decision_rule(DecisionRule{}));
    for (const AlignmentVerdict v : {AlignmentVerdict::aligned, AlignmentVerdict::icp_failed, AlignmentVerdict::tilted,
                                     AlignmentVerdict::off_floor})
        EXPECT_EQ(alignment_verdict_from_name(alignment_verdict_name(v)), std::optional<AlignmentVerdict>(v));
    EXPECT_FALSE(alignment_verdict_from_name("verified"));
    EXPECT_EQ(candidate_verdict_name(CandidateVerdict::low_two_way_score), "low_two_way_score");
}

}  // namespace
}  // namespace vpod
