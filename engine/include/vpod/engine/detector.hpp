#pragma once
// The VPOD detector (paper IV): segment a scan into clusters, match each kept cluster's VFH
// against every full and partial model of the database, and verify the candidates against
// the scan itself:
//   1. match:    chi-squared top-k over the database's VFHs (k, a distance threshold);
//   2. align:    the partial model is turned about the vertical through its centroid by the
//                difference of the bearings under which the model and the cluster were seen
//                (so the cluster is seen from the side the model was), its centroid moved onto
//                the cluster's, then refined by ICP; a result tilted from upright beyond
//                max_tilt_deg is rejected. The same transform maps the full model into the scan;
//   3. occlude:  the full model's points hidden from the sensor by the world (the cluster
//                itself left out) are removed;
//   4. score:    the fraction of the remaining points with a scan point within score_radius,
//                the two-way score (the fraction of the cluster explained by the model) and a
//                minimum evidence count;
//   5. decide:   the best verified candidate gives the cluster its class and pose; a cluster
//                without one is left unclassified.
// The world of steps 3-4 is the segmented scan (outliers removed, downsampled, floor removed),
// and the mapped model loses its points below the segmentation's ground_z likewise, so the
// model is compared with what the segmentation would have left of it.

#include "vpod/engine/model_database.hpp"
#include "vpod/engine/segmentation.hpp"
#include "vpod/kernels/icp.hpp"
#include "vpod/kernels/occlusion.hpp"
#include "vpod/kernels/types.hpp"
#include "vpod/kernels/vfh.hpp"

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vpod {

struct DetectorConfig {
    /// Clustering stage (IV-B). Its voxel grid should be the database's (config.voxel_grid) so
    /// that cluster and model VFHs compare like with like. The prefilter lets clusters start up
    /// to 0.75 m above the floor (segment_scan's default: 0.3 m): bottom-cut partial models
    /// stand for furniture whose lower part is hidden (a chair pushed under a table, a table
    /// behind a chair shows only its top), and the floor offset check below still holds the
    /// verified model to the floor.
    ///
    /// Strays are removed by the radius filter (at least 2 other points within 5 cm), not the
    /// statistical one: the paper asks for points "not near any surface", which is the radius
    /// test's definition; on data/office30 it verifies as many pieces (14 vs 13 of 120, no
    /// false positives either way) and costs a tenth (32 vs 300 ms on office_05's 165k points,
    /// one core), where the statistical filter was over half of a whole detect.
    SegmentationConfig segmentation = [] {
        SegmentationConfig config;
        config.statistical_outliers.reset();
        config.radius_outliers = RadiusOutlierParams{0.05f, 2};
        config.prefilter.max_bottom_above_floor = 0.75f;
        return config;
    }();
    /// Candidates per cluster: the k nearest VFHs, those farther than max_vfh_distance dropped.
    std::size_t top_k = 8;
    float max_vfh_distance = std::numeric_limits<float>::infinity();
    /// ICP from the centroid alignment. 400 source points, 100 in the coarse phase (IcpParams:
    /// 1,000 and 250): ICP is most of the verification time of an office scan, and office30's
    /// verified pieces are the same as with 1,000 points.
    IcpParams icp = [] {
        IcpParams params;
        params.max_source_points = 400;
        params.coarse_source_points = 100;
        return params;
    }();
    /// A candidate whose ICP rotation tips the model's up axis further than this is rejected
    /// (degrees, in [0, 180]): furniture stands upright.
    double max_tilt_deg = 10;
    /// Models are acquired standing on the floor, and so is furniture in a scan: a candidate
    /// whose alignment moves the model up or down by more than this (metres, >= 0; measured at
    /// the matched model's centroid) is rejected. Without it a chair-back model fits a board
    /// standing on the floor with the rest of the chair sunk below it, out of sight.
    float max_floor_offset = 0.10f;
    OcclusionParams occlusion;
    /// A model point matches when a scan point lies within this radius (metres, > 0), and a
    /// cluster point is explained when a visible model point does.
    float score_radius = 0.02f;
    /// Verified iff score >= min_score and (use_two_way_score: two_way_score >= min_two_way_score)
    /// and at least min_evidence model points are left unoccluded. On data/office30 with the
    /// default database (furniture types it has never seen) 0.6 / 0.5 verify 12 of 129 pieces
    /// and no clutter; 0.5 / 0.4 verify 19 and one plant pot; 0.75 / 0.6 verify none.
    double min_score = 0.6;
    bool use_two_way_score = true;
    double min_two_way_score = 0.5;
    std::uint32_t min_evidence = 100;
    /// Also report the clusters the prefilter drops, with their verdict and VFH but no
    /// candidates: what an evaluation of VFH without the prefilter needs (issue 6).
    bool report_prefiltered = false;
};

/// The frame the scan's points are in. world: z up, floor at z = 0 (vpod's scanner, `vpod
/// acquire`). camera: the sensor's optical frame (z forward, y down, x right), as PCL's real
/// scans are; sensor_pose then places the camera in the world.
enum class CloudFrame { world, camera };

/// Why a candidate was or was not verified, in the order the tests run.
enum class CandidateVerdict : std::uint8_t {
    verified,
    icp_failed,       ///< fewer than 3 correspondences left
    tilted,           ///< beyond max_tilt_deg
    off_floor,        ///< moved vertically by more than max_floor_offset
    little_evidence,  ///< fewer than min_evidence unoccluded model points
    low_score,
    low_two_way_score,
};

/// "verified", "icp_failed", "tilted", "off_floor", "little_evidence", "low_score",
/// "low_two_way_score".
std::string_view candidate_verdict_name(CandidateVerdict verdict);

/// One database entry tried on a cluster.
struct Candidate {
    std::uint32_t entry = 0;       ///< ModelDatabase::entries index (full or partial model)
    std::uint32_t full_model = 0;  ///< ModelDatabase::full_models index
    float vfh_distance = 0;        ///< chi-squared distance of the entry's VFH to the cluster's
    /// Full model points (as stored in the database) -> world: the rigid alignment.
    Eigen::Matrix4f pose = Eigen::Matrix4f::Identity();
    double tilt_deg = 0;
    float floor_offset = 0;        ///< vertical move of the matched model's centroid (metres)
    double score = 0;              ///< one-way score (0 when rejected before scoring)
    double two_way_score = 0;
    std::uint32_t unoccluded_points = 0;  ///< mapped full model points left after occlusion
    CandidateVerdict verdict = CandidateVerdict::icp_failed;
};

/// One cluster that passed the prefilter (or any cluster, with report_prefiltered).
struct Detection {
    /// 1 + the cluster's place in the segmentation's list (largest first), as `vpod segment`
    /// numbers them; clusters the prefilter drops take their ids too, so ids may skip.
    std::uint32_t cluster = 0;
    /// Columns of the input scan that ended up in the cluster, ascending (a 1 cm voxel's
    /// centroid in the cluster brings every input point of that voxel).
    Indices points;
    Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  ///< of the segmented points, world frame
    /// Kept, unless report_prefiltered reports a dropped cluster (which has no candidates).
    PrefilterVerdict prefilter = PrefilterVerdict::Kept;
    /// The cluster's VFH, the query of the match step; nullopt for a cluster too sparse for
    /// normals (fewer valid normals than the database's min_points).
    std::optional<VfhHistogram> vfh;
    /// The class of the chosen candidate; nullopt when no candidate was verified.
    std::optional<std::string> object_class;
    /// Index into `candidates` of the chosen verified candidate, or when none was verified the
    /// best rejected one; nullopt when the cluster had no candidate (no VFH within the distance
    /// threshold, or a cluster too sparse for normals).
    std::optional<std::size_t> best;
    /// Every candidate tried, by ascending VFH distance.
    std::vector<Candidate> candidates;

    const Candidate* best_candidate() const { return best ? &candidates[*best] : nullptr; }
};

/// Wall-clock milliseconds per stage of one detect call. Features (normals, VFH, top-k) and
/// the world structures (occlusion BVH, radius grids, ICP indices) are built concurrently, so
/// their times overlap; icp/occlusion/scoring are summed over all candidates and threads.
struct DetectionTimings {
    double segmentation_ms = 0;
    double features_ms = 0;
    double world_ms = 0;
    double verification_ms = 0;
    double icp_ms = 0;
    double occlusion_ms = 0;
    double scoring_ms = 0;
    double total_ms = 0;
};

struct DetectionResult {
    std::vector<Detection> detections;  ///< one per reported cluster, ascending cluster id
    std::size_t clusters_found = 0;     ///< before the prefilter
    std::size_t segmented_points = 0;   ///< points left after outlier, voxel and floor removal
    DetectionTimings timing;
};

/// A detector over one database. detect() is const and keeps no state between calls: one
/// Detector serves any number of threads at once. The database is owned (moved in).
class Detector {
public:
    /// Throws std::invalid_argument for an empty database, one whose VFH rows are not its
    /// entries, or a bad config value (top_k 0, negative or NaN thresholds, radius <= 0, ...).
    explicit Detector(ModelDatabase database, DetectorConfig config = {});

    /// Detects in one scan (NaN columns are skipped). sensor_pose maps the sensor frame to the
    /// world; in CloudFrame::world only its translation (the viewpoint) is used, in
    /// CloudFrame::camera the points are first mapped to the world by it and the camera axes.
    /// An empty or all-NaN scan, or one without clusters, gives no detections. Candidates are
    /// verified in parallel (oneTBB); the result, timings aside, is the same on any thread
    /// count. Throws std::invalid_argument for a non-finite or non-rigid sensor pose.
    DetectionResult detect(const Points& scan, const Eigen::Isometry3f& sensor_pose,
                           CloudFrame frame = CloudFrame::world) const;

    const ModelDatabase& database() const noexcept { return database_; }
    const DetectorConfig& config() const noexcept { return config_; }

private:
    ModelDatabase database_;
    DetectorConfig config_;
};

/// The rotation from the camera's optical axes (z forward, y down, x right) to a z-up sensor
/// frame looking along +x: camera x -> -y, y -> -z, z -> +x.
Eigen::Matrix3f camera_to_sensor_rotation();

}  // namespace vpod
