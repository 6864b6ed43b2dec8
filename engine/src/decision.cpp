#include "vpod/engine/decision.hpp"

#include <array>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

constexpr std::array<std::string_view, 4> kAlignmentNames{"aligned", "icp_failed", "tilted", "off_floor"};

double rank(const CandidateEvidence& c, const DecisionRule& rule) {
    if (!rule.verify) return -static_cast<double>(c.retrieval_distance);
    return rule.use_two_way_score ? c.score * c.two_way_score : c.score;
}

}  // namespace

std::string_view candidate_verdict_name(CandidateVerdict verdict) {
    switch (verdict) {
        case CandidateVerdict::verified: return "verified";
        case CandidateVerdict::icp_failed: return "icp_failed";
        case CandidateVerdict::tilted: return "tilted";
        case CandidateVerdict::off_floor: return "off_floor";
        case CandidateVerdict::little_evidence: return "little_evidence";
        case CandidateVerdict::low_score: return "low_score";
        case CandidateVerdict::low_two_way_score: return "low_two_way_score";
    }
    return "unknown";
}

std::string_view alignment_verdict_name(AlignmentVerdict verdict) {
    const auto i = static_cast<std::size_t>(verdict);
    return i < kAlignmentNames.size() ? kAlignmentNames[i] : "unknown";
}

std::optional<AlignmentVerdict> alignment_verdict_from_name(std::string_view name) {
    for (std::size_t i = 0; i < kAlignmentNames.size(); ++i)
        if (kAlignmentNames[i] == name) return static_cast<AlignmentVerdict>(i);
    return std::nullopt;
}

void validate_decision_rule(const DecisionRule& rule) {
    const auto fraction = [](double value, const char* name) {
        if (!(value >= 0 && value <= 1)) throw std::invalid_argument(std::string("decision rule: ") + name + " must be in [0, 1]");
    };
    fraction(rule.min_score, "min_score");
    fraction(rule.min_two_way_score, "min_two_way_score");
}

CandidateVerdict judge(const CandidateEvidence& c, const DecisionRule& rule) {
    if (!rule.verify) return CandidateVerdict::verified;
    switch (c.alignment) {
        case AlignmentVerdict::aligned: break;
        case AlignmentVerdict::icp_failed: return CandidateVerdict::icp_failed;
        case AlignmentVerdict::tilted: return CandidateVerdict::tilted;
        case AlignmentVerdict::off_floor: return CandidateVerdict::off_floor;
    }
    if (c.unoccluded_points < rule.min_evidence) return CandidateVerdict::little_evidence;
    if (!(c.score >= rule.min_score)) return CandidateVerdict::low_score;
    if (rule.use_two_way_score && !(c.two_way_score >= rule.min_two_way_score)) return CandidateVerdict::low_two_way_score;
    return CandidateVerdict::verified;
}

bool ranks_before(const CandidateEvidence& a, std::size_t ia, const CandidateEvidence& b, std::size_t ib,
                  const DecisionRule& rule) {
    const bool a_verified = judge(a, rule) == CandidateVerdict::verified;
    const bool b_verified = judge(b, rule) == CandidateVerdict::verified;
    if (a_verified != b_verified) return a_verified;
    const double ra = rank(a, rule), rb = rank(b, rule);
    return ra != rb ? ra > rb : ia < ib;
}

Decision decide(std::span<const CandidateEvidence> candidates, const DecisionRule& rule, float max_distance) {
    Decision decision;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
        if (!(candidates[i].retrieval_distance <= max_distance)) continue;
        if (!decision.best || ranks_before(candidates[i], i, candidates[*decision.best], *decision.best, rule))
            decision.best = i;
    }
    if (decision.best && judge(candidates[*decision.best], rule) == CandidateVerdict::verified) decision.chosen = decision.best;
    return decision;
}

}  // namespace vpod
