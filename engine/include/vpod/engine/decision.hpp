#pragma once
// The decide stage (paper IV-E): which candidates of a cluster are verified, and which one gives
// the cluster its class. The one rule the detector, the evaluation's methods (evaluation.hpp)
// and `vpod detect --truth` share: each of them hands its candidates' evidence here.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string_view>

namespace vpod {

/// How the alignment stage left a candidate (verification.hpp).
enum class AlignmentVerdict : std::uint8_t {
    aligned,
    icp_failed,  ///< fewer than 3 correspondences left
    tilted,      ///< beyond AlignmentConfig::max_tilt_deg
    off_floor,   ///< moved vertically by more than AlignmentConfig::max_floor_offset
};

/// What the decision reads of one candidate: the retrieval's distance and what verification
/// measured. Scores are plain fractions (over the unoccluded model points and the cluster's
/// points); how much evidence is enough is the rule's.
struct CandidateEvidence {
    float retrieval_distance = 0;  ///< the retrieval ranking's chi-squared distance of the entry to the cluster
    AlignmentVerdict alignment = AlignmentVerdict::icp_failed;
    double score = 0;          ///< one-way: unoccluded model points with a scan point near
    double two_way_score = 0;  ///< cluster points with an unoccluded model point near
    std::uint32_t unoccluded_points = 0;  ///< the mapped full model's points left after occlusion
};

/// Why a candidate was or was not verified, in the order the tests run.
enum class CandidateVerdict : std::uint8_t {
    verified,
    icp_failed,
    tilted,
    off_floor,
    little_evidence,  ///< fewer than min_evidence unoccluded model points
    low_score,
    low_two_way_score,
};

/// "verified", "icp_failed", "tilted", "off_floor", "little_evidence", "low_score",
/// "low_two_way_score".
std::string_view candidate_verdict_name(CandidateVerdict verdict);

/// "aligned", "icp_failed", "tilted", "off_floor"; alignment_verdict_from_name is its inverse
/// (nullopt for any other text).
std::string_view alignment_verdict_name(AlignmentVerdict verdict);
std::optional<AlignmentVerdict> alignment_verdict_from_name(std::string_view name);

struct DecisionRule {
    /// false: plain VFH, the nearest candidate gives its class whatever verification found
    /// (the paper's baselines); the thresholds below are then unused.
    bool verify = true;
    /// Verified iff aligned, at least min_evidence unoccluded model points, score >= min_score
    /// and (use_two_way_score) two_way_score >= min_two_way_score. use_two_way_score = false is
    /// the paper's one-way scoring.
    std::uint32_t min_evidence = 100;
    double min_score = 0.6;
    bool use_two_way_score = true;
    double min_two_way_score = 0.75;
};

/// Throws std::invalid_argument for a threshold outside [0, 1] (or NaN).
void validate_decision_rule(const DecisionRule& rule);

/// The verdict of one candidate under `rule` (verified for every candidate when !rule.verify).
CandidateVerdict judge(const CandidateEvidence& candidate, const DecisionRule& rule);

/// How candidates are ordered: verified before rejected, then by rank (score x two-way score
/// with the two-way score in use, the score alone without; -retrieval_distance when !rule.verify),
/// the earlier (nearer VFH) winning ties. Whether `a` (at index ia) goes before `b` (at ib).
bool ranks_before(const CandidateEvidence& a, std::size_t ia, const CandidateEvidence& b, std::size_t ib,
                  const DecisionRule& rule);

struct Decision {
    /// The verified candidate that gives the cluster its class; nullopt: none verified.
    std::optional<std::size_t> chosen;
    /// `chosen`, or when nothing was verified the first candidate in ranks_before's order: the
    /// one to report. nullopt only when no candidate was within reach.
    std::optional<std::size_t> best;
};

/// The decision over a cluster's candidates (indices into `candidates`), among those with
/// retrieval_distance <= max_distance (the evaluation's threshold sweep).
Decision decide(std::span<const CandidateEvidence> candidates, const DecisionRule& rule,
                float max_distance = std::numeric_limits<float>::infinity());

}  // namespace vpod
