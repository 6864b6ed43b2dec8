#include "vpod/engine/detector.hpp"

#include "vpod/engine/features.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>

namespace vpod {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::string grid_text(const std::optional<VoxelGridParams>& grid) {
    return grid ? std::to_string(grid->leaf_size) + " m voxel grid (min " + std::to_string(grid->min_points_per_voxel) +
                      " points a voxel)"
                : "no voxel grid";
}

/// The columns of the input scan in each of `lists` (disjoint index lists into segmented.points),
/// ascending: a segmented point stands for every input point that went to it.
std::vector<Indices> input_points(const SegmentedScan& segmented, std::span<const Indices* const> lists) {
    constexpr std::uint32_t kNowhere = std::numeric_limits<std::uint32_t>::max();
    std::vector<Indices> points(lists.size());
    if (lists.empty()) return points;
    std::vector<std::uint32_t> slot_of_point(static_cast<std::size_t>(segmented.points.cols()), kNowhere);
    for (std::size_t k = 0; k < lists.size(); ++k)
        for (std::uint32_t i : *lists[k]) slot_of_point[i] = static_cast<std::uint32_t>(k);
    const std::vector<std::uint32_t>& destination = segmented.segmented_of_input;
    for (std::size_t i = 0; i < destination.size(); ++i)
        if (destination[i] != kNotSegmented && slot_of_point[destination[i]] != kNowhere)
            points[slot_of_point[destination[i]]].push_back(static_cast<std::uint32_t>(i));
    return points;
}

/// input_points of clusters by their places in segmented.clusters.
std::vector<Indices> input_points(const SegmentedScan& segmented, std::span<const std::uint32_t> clusters) {
    std::vector<const Indices*> lists;
    for (const std::uint32_t c : clusters) lists.push_back(&segmented.clusters[c].indices);
    return input_points(segmented, lists);
}

/// The clusters a detection reports (places in segmented.clusters): the prefilter's survivors,
/// or all of them.
std::vector<std::uint32_t> reported_clusters(const SegmentedScan& segmented, bool report_prefiltered) {
    std::vector<std::uint32_t> reported;
    for (std::size_t c = 0; c < segmented.clusters.size(); ++c)
        if (report_prefiltered || segmented.clusters[c].verdict == PrefilterVerdict::Kept)
            reported.push_back(static_cast<std::uint32_t>(c));
    return reported;
}

/// How many of a unit's points its candidate explains (the two-way score's share of them).
double explained_points(const Candidate& candidate, const Indices& points) {
    return candidate.two_way_score * static_cast<double>(points.size());
}

}  // namespace

struct Detector::Arena {
    explicit Arena(std::size_t threads) : arena(static_cast<int>(threads)) {}
    tbb::task_arena arena;
};

DetectorConfig detector_defaults(const ModelDatabase& database) {
    DetectorConfig config;
    config.segmentation.voxel_grid = database.config.features.voxel_grid;
    return config;
}

void validate_detector_config(const DetectorConfig& c) {
    const auto prefixed = [](const char* stage, const auto& check) {
        try {
            check();
        } catch (const std::invalid_argument& error) {
            throw std::invalid_argument(std::string("Detector: ") + stage + ": " + error.what());
        }
    };
    if (!std::isfinite(c.segmentation.ground_z)) throw std::invalid_argument("Detector: segmentation.ground_z must be finite");
    prefixed("retrieval", [&] { validate_retrieval_config(c.retrieval); });
    prefixed("verification", [&] { validate_verification_config(c.verification); });
    prefixed("decision", [&] { validate_decision_rule(c.decision); });
    if (c.split_unclassified) {
        const float tolerance = c.split_unclassified->tolerance;
        if (!(tolerance > 0 && tolerance < c.segmentation.clustering.tolerance))
            throw std::invalid_argument(
                "Detector: split_unclassified.tolerance must be > 0 and below the segmentation's cluster tolerance");
        if (c.split_unclassified->top_k == 0) throw std::invalid_argument("Detector: split_unclassified.top_k must be at least 1");
    }
    if (c.join_unclassified) {
        if (!(c.join_unclassified->max_gap >= 0) || !std::isfinite(c.join_unclassified->max_gap))
            throw std::invalid_argument("Detector: join_unclassified.max_gap must be finite and >= 0");
        if (c.join_unclassified->top_k == 0) throw std::invalid_argument("Detector: join_unclassified.top_k must be at least 1");
    }
    if (c.merge_stacked) {
        prefixed("merge_stacked", [&] { validate_stacking_params(c.merge_stacked->stacking); });
        if (c.merge_stacked->top_k == 0) throw std::invalid_argument("Detector: merge_stacked.top_k must be at least 1");
    }
    if (c.threads > kMaxDetectorThreads)
        throw std::invalid_argument("Detector: threads must be at most " + std::to_string(kMaxDetectorThreads));
    if (!c.decision.verify) throw std::invalid_argument("Detector: the decision rule must verify (decision.verify)");
}

Eigen::Matrix3f camera_to_sensor_rotation() {
    Eigen::Matrix3f r;
    r << 0, 0, 1,   // sensor x (forward) = camera z
        -1, 0, 0,   // sensor y (left) = -camera x
        0, -1, 0;   // sensor z (up) = -camera y
    return r;
}

Points points_in_world(const Points& scan, const Eigen::Isometry3f& sensor_pose, CloudFrame frame) {
    if (frame == CloudFrame::world) return scan;
    return ((sensor_pose.linear() * camera_to_sensor_rotation()) * scan).colwise() + sensor_pose.translation();
}

Detector::Detector(ModelDatabase database) : database_(std::move(database)), config_(detector_defaults(database_)) {
    start();
}

Detector::Detector(ModelDatabase database, DetectorConfig config)
    : database_(std::move(database)), config_(std::move(config)) {
    start();
}

void Detector::start() {
    validate_detector_config(config_);
    if (database_.entries.empty()) throw std::invalid_argument("Detector: the model database is empty");
    for (const ModelEntry& entry : database_.entries)
        if (entry.full_model >= database_.full_models.size() || entry.class_id >= database_.classes.size())
            throw std::invalid_argument("Detector: a database entry names a missing full model or class");
    const FeatureRecipe& recipe = database_.config.features;
    validate_feature_recipe(recipe);
    if (config_.segmentation.voxel_grid != recipe.voxel_grid)
        throw std::invalid_argument("Detector: the database's features were computed on a " + grid_text(recipe.voxel_grid) +
                                    " but the segmentation uses a " + grid_text(config_.segmentation.voxel_grid) +
                                    " (start from detector_defaults(database))");
    retrieval_.emplace(database_, config_.retrieval);
    if (config_.threads > 0) arena_ = std::make_unique<Arena>(config_.threads);
    for (const FullModel& model : database_.full_models)
        for (Eigen::Index i = 0; i < model.points.cols(); ++i)
            if (std::isfinite(model.points(2, i))) tallest_model_ = std::max(tallest_model_, model.points(2, i));
    const auto prepare = [&] { verification_models_ = verification_models(database_, config_.verification); };
    if (arena_) arena_->arena.execute(prepare);
    else prepare();
}

Detector::~Detector() = default;
Detector::Detector(Detector&&) noexcept = default;
Detector& Detector::operator=(Detector&&) noexcept = default;

DetectionResult Detector::detect(const Points& scan, const Eigen::Isometry3f& sensor_pose, CloudFrame frame) const {
    const Eigen::Matrix3f rotation = sensor_pose.linear();
    if (!sensor_pose.matrix().allFinite())
        throw std::invalid_argument("Detector::detect: the sensor pose is not finite");
    if (!(rotation.transpose() * rotation).isIdentity(1e-3f) || rotation.determinant() < 0)
        throw std::invalid_argument("Detector::detect: the sensor pose is not a rigid transform");
    DetectionResult result;
    const auto run = [&] { result = detect_in_arena(scan, sensor_pose, frame); };
    if (arena_) arena_->arena.execute(run);
    else run();
    return result;
}

DetectionResult Detector::detect_in_arena(const Points& scan, const Eigen::Isometry3f& sensor_pose,
                                          CloudFrame frame) const {
    const Clock::time_point start = Clock::now();
    const Eigen::Vector3f viewpoint = sensor_pose.translation();
    const Points transformed = frame == CloudFrame::camera ? points_in_world(scan, sensor_pose, frame) : Points();
    const Points& input = frame == CloudFrame::camera ? transformed : scan;

    // Segment.
    DetectionResult result;
    const SegmentedScan segmented = segment_scan(input, config_.segmentation);
    result.clusters_found = segmented.clusters.size();
    result.segmented_points = static_cast<std::size_t>(segmented.points.cols());
    result.far_points = segmented.far_points;
    // The clusters of the world: the reported ones, then the parts of stacked pairs that are not
    // reported (no candidates, but left out of the world with their pair). Pairs may join clusters
    // the prefilter drops alone.
    std::vector<std::uint32_t> world_ids = reported_clusters(segmented, config_.report_prefiltered);
    const std::size_t n = world_ids.size();
    // Pairs of clusters: the stacked ones, verified with the clusters, then those side by side
    // (not stacked), verified in the second round where neither part is classified.
    std::vector<ClusterPair> pairs =
        config_.merge_stacked ? stacked_cluster_pairs(segmented.points, segmented.clusters,
                                                      config_.merge_stacked->stacking, config_.segmentation.prefilter)
                              : std::vector<ClusterPair>{};
    const std::size_t stacked = pairs.size();
    if (config_.join_unclassified) {
        // No candidate could meet a pair taller than the tallest model, with the top test's allowance.
        const float max_top =
            config_.segmentation.prefilter.floor_z + tallest_model_ + config_.verification.alignment.max_top_difference;
        const std::vector<ClusterPair> stacked_pairs = pairs;
        for (const ClusterPair& pair : neighbouring_cluster_pairs(segmented.clusters, config_.join_unclassified->max_gap,
                                                                  config_.segmentation.prefilter, max_top))
            if (std::find(stacked_pairs.begin(), stacked_pairs.end(), pair) == stacked_pairs.end()) pairs.push_back(pair);
    }
    // The pieces each cluster falls into (by its place in segmented.clusters), of those the
    // prefilter keeps and, when asked, of those too large: verified only if the cluster is not.
    std::vector<std::vector<SegmentedCluster>> pieces_of(segmented.clusters.size());
    if (config_.split_unclassified) {
        ClusteringParams tighter = config_.segmentation.clustering;
        tighter.tolerance = config_.split_unclassified->tolerance;
        tbb::parallel_for(std::size_t{0}, pieces_of.size(), [&](std::size_t c) {
            const SegmentedCluster& cluster = segmented.clusters[c];
            if (cluster.verdict == PrefilterVerdict::Kept ||
                (cluster.verdict == PrefilterVerdict::TooLarge && config_.split_unclassified->too_large))
                pieces_of[c] = split_cluster(segmented.points, cluster, tighter, config_.segmentation.prefilter);
        });
    }
    result.timing.segmentation_ms = ms_since(start);
    if (n == 0 && pairs.empty() &&
        std::all_of(pieces_of.begin(), pieces_of.end(), [](const auto& pieces) { return pieces.empty(); })) {
        result.timing.total_ms = ms_since(start);
        return result;
    }
    constexpr std::size_t kNoUnit = std::numeric_limits<std::size_t>::max();
    std::vector<std::size_t> unit_of_cluster(segmented.clusters.size(), kNoUnit);
    for (std::size_t s = 0; s < n; ++s) unit_of_cluster[world_ids[s]] = s;
    const auto unit = [&](std::uint32_t c) {
        if (unit_of_cluster[c] == kNoUnit) {
            unit_of_cluster[c] = world_ids.size();
            world_ids.push_back(c);
        }
        return static_cast<std::uint32_t>(unit_of_cluster[c]);
    };
    std::vector<ClusterPair> merges;  // of units
    for (const ClusterPair& pair : pairs) merges.push_back({unit(pair.first), unit(pair.second)});
    for (std::uint32_t c = 0; c < pieces_of.size(); ++c)
        if (!pieces_of[c].empty()) unit(c);
    // Verification units: the world's clusters (the reported ones, then unreported parts of pairs
    // and clusters cut into pieces), then the pairs, then the pieces, each group of clusters (a
    // pair, a piece's cluster) left out of the world for its unit.
    std::vector<Indices> world_input_points = input_points(segmented, world_ids);
    result.detections.resize(n);
    std::vector<Indices> unit_points;
    std::vector<Eigen::Vector3f> centroids;
    std::vector<std::uint8_t> kept;
    for (std::size_t u = 0; u < world_ids.size(); ++u) {
        const SegmentedCluster& cluster = segmented.clusters[world_ids[u]];
        unit_points.push_back(cluster.indices);
        centroids.push_back(cluster.centroid);
        kept.push_back(u < n && cluster.verdict == PrefilterVerdict::Kept);
        if (u >= n) continue;
        Detection& detection = result.detections[u];
        detection.cluster = world_ids[u] + 1;
        detection.centroid = cluster.centroid;
        detection.prefilter = cluster.verdict;
        detection.points = std::move(world_input_points[u]);
    }
    const std::size_t world_clusters = unit_points.size();
    std::vector<ClusterGroup> groups;
    for (std::size_t j = 0; j < merges.size(); ++j) {
        const ClusterPair& pair = merges[j];
        const SegmentedCluster& a = segmented.clusters[world_ids[pair.first]];
        const SegmentedCluster& b = segmented.clusters[world_ids[pair.second]];
        const auto size_a = static_cast<float>(a.indices.size()), size_b = static_cast<float>(b.indices.size());
        centroids.push_back((a.centroid * size_a + b.centroid * size_b) / (size_a + size_b));
        unit_points.push_back(joined_indices(a.indices, b.indices));
        kept.push_back(j < stacked);
        groups.push_back({pair.first, pair.second});
    }
    const std::size_t first_piece = unit_points.size();
    std::vector<std::uint32_t> parent_of_piece;  // units, by piece
    for (std::uint32_t c = 0; c < pieces_of.size(); ++c)
        for (SegmentedCluster& piece : pieces_of[c]) {
            centroids.push_back(piece.centroid);
            unit_points.push_back(std::move(piece.indices));
            kept.push_back(0);
            groups.push_back({static_cast<std::uint32_t>(unit_of_cluster[c])});
            parent_of_piece.push_back(static_cast<std::uint32_t>(unit_of_cluster[c]));
        }
    const std::size_t units = unit_points.size();

    // Describe the units `describe` flags, retrieve and align those `verify` flags (some of them):
    // their candidates, in the order found.
    struct Work {
        std::size_t unit;
        Match match;
        Candidate candidate;
        VerificationTimes times;
    };
    std::vector<std::optional<VfhHistogram>> vfh(units);
    std::vector<std::optional<EsfHistogram>> esf(units);
    const auto align_units = [&](const std::vector<std::uint8_t>& describe, const std::vector<std::uint8_t>& verify,
                                 std::optional<ScanClusters>& targets, Clock::time_point& retrieved) {
        const Clock::time_point t = Clock::now();
        const FeatureRecipe& recipe = database_.config.features;
        tbb::parallel_for(std::size_t{0}, units, [&](std::size_t u) {
            if (!describe[u]) return;
            vfh[u] = describe_points(segmented.points, unit_points[u], viewpoint, recipe);
            esf[u] = describe_shape(segmented.points, unit_points[u], recipe);
        });
        std::vector<ClusterDescriptors> queries;
        std::vector<std::size_t> query_unit;
        for (std::size_t u = 0; u < units; ++u)
            if (verify[u]) {
                queries.push_back({vfh[u], esf[u]});
                query_unit.push_back(u);
            }
        const std::vector<std::vector<Match>> found = retrieval_->search(queries);
        std::vector<Work> work;
        for (std::size_t q = 0; q < found.size(); ++q) {
            const std::size_t u = query_unit[q];
            const std::size_t top_k = u < world_clusters           ? found[q].size()
                                      : u < world_clusters + stacked ? config_.merge_stacked->top_k
                                      : u < first_piece              ? config_.join_unclassified->top_k
                                                                     : config_.split_unclassified->top_k;
            const std::size_t count = std::min<std::size_t>(found[q].size(), top_k);
            for (std::size_t k = 0; k < count; ++k) work.push_back({query_unit[q], found[q][k], {}, {}});
        }
        result.timing.features_ms += ms_since(t);

        retrieved = Clock::now();
        targets.emplace(segmented.points, unit_points, centroids, verify, viewpoint, config_.verification.alignment);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work.size(), 1), [&](const auto& r) {
            for (std::size_t w = r.begin(); w != r.end(); ++w)
                work[w].candidate = align_match(database_, work[w].match, *targets, work[w].unit,
                                                config_.verification.alignment, &work[w].times);
        });
        return work;
    };
    // Occlude, score and judge every aligned candidate in parallel, each in its own slot; then
    // decide each of their units.
    std::vector<std::vector<Candidate>> candidates(units);
    std::vector<Decision> decisions(units);
    const auto verify_units = [&](std::vector<Work>& work, const VerificationWorld& world, const ScanClusters& targets) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t w = r.begin(); w != r.end(); ++w)
                gather_evidence(work[w].candidate, verification_models_, world, targets, work[w].unit, &work[w].times);
        });
        std::vector<std::uint8_t> decided(units, 0);
        for (Work& item : work) {
            result.timing.icp_ms += item.times.alignment_ms;
            result.timing.occlusion_ms += item.times.occlusion_ms;
            result.timing.scoring_ms += item.times.scoring_ms;
            item.candidate.verdict = judge(item.candidate, config_.decision);
            candidates[item.unit].push_back(item.candidate);
            decided[item.unit] = 1;
        }
        for (std::size_t u = 0; u < units; ++u)
            if (decided[u]) {
                const std::vector<CandidateEvidence> evidence(candidates[u].begin(), candidates[u].end());
                decisions[u] = decide(evidence, config_.decision);
            }
    };

    // The first round (the reported clusters and the pairs) beside the occlusion world: they need
    // none of it, and its BVH is the costliest single structure of a scan.
    std::vector<Work> work;
    std::optional<ScanClusters> scan_clusters;
    std::unique_ptr<VerificationWorld> world;
    Clock::time_point verification_start;
    tbb::parallel_invoke(
        [&] {
            // Every reported cluster is described, the prefilter's drops too (report_prefiltered).
            std::vector<std::uint8_t> described = kept;
            std::fill(described.begin(), described.begin() + static_cast<std::ptrdiff_t>(n), 1);
            work = align_units(described, kept, scan_clusters, verification_start);
        },
        [&] {
            const Clock::time_point t = Clock::now();
            world = std::make_unique<VerificationWorld>(
                segmented.points, std::span<const Indices>(unit_points.data(), world_clusters),
                std::span<const std::uint8_t>(kept.data(), world_clusters), groups, viewpoint,
                config_.segmentation.ground_z, config_.verification);
            result.timing.world_ms = ms_since(t);
        });
    verify_units(work, *world, *scan_clusters);
    const auto chosen = [&](std::size_t u) -> const Candidate* {
        return decisions[u].chosen ? &candidates[u][*decisions[u].chosen] : nullptr;
    };

    // Merge: the best-ranked pairs first, each part once, a pair only where it explains more of the
    // scan than each part's own choice does.
    std::vector<std::uint8_t> taken(world_clusters, 0);
    std::vector<std::size_t> accepted;
    const auto best_pairs_first = [&](std::size_t from, std::size_t to) {
        std::vector<std::size_t> order(to - from);
        std::iota(order.begin(), order.end(), from);
        std::stable_sort(order.begin(), order.end(), [&](std::size_t j, std::size_t k) {
            const Candidate* a = chosen(world_clusters + j);
            const Candidate* b = chosen(world_clusters + k);
            return a && (!b || ranks_before(*a, j, *b, k, config_.decision));
        });
        return order;
    };
    for (const std::size_t j : best_pairs_first(0, stacked)) {
        const Candidate* pair = chosen(world_clusters + j);
        if (!pair) break;
        const ClusterPair& parts = merges[j];
        const auto yields = [&](std::uint32_t part) {
            const Candidate* alone = chosen(part);
            return !alone || explained_points(*pair, unit_points[world_clusters + j]) >
                                 explained_points(*alone, unit_points[part]);
        };
        if (taken[parts.first] || taken[parts.second] || !yields(parts.first) || !yields(parts.second)) continue;
        taken[parts.first] = taken[parts.second] = 1;
        accepted.push_back(j);
    }

    // Split and join: the pieces of the clusters still without a class, and the pairs side by side
    // of two such, in a second round.
    std::vector<std::uint8_t> second_round(units, 0);
    const auto unclassified = [&](std::uint32_t u) { return !taken[u] && !chosen(u); };
    for (std::size_t p = 0; p < parent_of_piece.size(); ++p) second_round[first_piece + p] = unclassified(parent_of_piece[p]);
    for (std::size_t j = stacked; j < merges.size(); ++j)
        second_round[world_clusters + j] = unclassified(merges[j].first) && unclassified(merges[j].second);
    std::vector<std::uint8_t> split(world_clusters, 0);  // clusters whose pieces are reported instead
    if (std::find(second_round.begin(), second_round.end(), 1) != second_round.end()) {
        const Clock::time_point t = Clock::now();
        std::optional<ScanClusters> piece_clusters;
        Clock::time_point retrieved;
        std::vector<Work> piece_work = align_units(second_round, second_round, piece_clusters, retrieved);
        verify_units(piece_work, *world, *piece_clusters);
        for (std::size_t p = 0; p < parent_of_piece.size(); ++p)
            if (chosen(first_piece + p)) split[parent_of_piece[p]] = 1;
        for (const std::size_t j : best_pairs_first(stacked, merges.size())) {
            const ClusterPair& parts = merges[j];
            if (!second_round[world_clusters + j] || !chosen(world_clusters + j)) continue;
            if (taken[parts.first] || taken[parts.second] || split[parts.first] || split[parts.second]) continue;
            taken[parts.first] = taken[parts.second] = 1;
            accepted.push_back(j);
        }
        result.timing.split_ms = ms_since(t);
    }
    result.timing.verification_ms = ms_since(verification_start);

    const auto fill = [&](Detection& detection, std::size_t u) {
        detection.vfh = vfh[u];
        detection.esf = esf[u];
        detection.candidates = std::move(candidates[u]);
        detection.best = decisions[u].best;
        if (decisions[u].chosen)
            detection.object_class =
                database_.classes[database_.full_models[detection.candidates[*decisions[u].chosen].full_model].class_id];
    };
    std::vector<Detection> detections;
    for (std::size_t s = 0; s < n; ++s) {
        fill(result.detections[s], s);
        if (!taken[s] && !split[s]) detections.push_back(std::move(result.detections[s]));
    }
    // A part's input points: its detection's (kept aside above), or those read for the world.
    const auto part_input_points = [&](std::uint32_t part) -> const Indices& {
        return part < n ? result.detections[part].points : world_input_points[part];
    };
    for (const std::size_t j : accepted) {
        Detection& detection = detections.emplace_back();
        detection.cluster = pairs[j].first + 1;
        detection.merged_clusters = {pairs[j].second + 1};
        detection.centroid = centroids[world_clusters + j];
        detection.points = joined_indices(part_input_points(merges[j].first), part_input_points(merges[j].second));
        fill(detection, world_clusters + j);
    }
    // A split cluster's pieces take ids after the segmentation's clusters, in the order cut.
    std::vector<const Indices*> reported_pieces;
    std::vector<std::size_t> reported_piece_number;
    for (std::size_t p = 0; p < parent_of_piece.size(); ++p)
        if (split[parent_of_piece[p]]) {
            reported_pieces.push_back(&unit_points[first_piece + p]);
            reported_piece_number.push_back(p);
        }
    std::vector<Indices> piece_input_points = input_points(segmented, reported_pieces);
    for (std::size_t k = 0; k < reported_pieces.size(); ++k) {
        const std::size_t p = reported_piece_number[k];
        Detection& detection = detections.emplace_back();
        detection.cluster = static_cast<std::uint32_t>(segmented.clusters.size() + 1 + p);
        detection.split_from = world_ids[parent_of_piece[p]] + 1;
        detection.centroid = centroids[first_piece + p];
        detection.points = std::move(piece_input_points[k]);
        fill(detection, first_piece + p);
    }
    std::sort(detections.begin(), detections.end(),
              [](const Detection& a, const Detection& b) { return a.cluster < b.cluster; });
    for (std::size_t s = 0; s < n; ++s)
        if (taken[s] || split[s]) result.replaced.push_back(std::move(result.detections[s]));
    result.detections = std::move(detections);
    result.timing.total_ms = ms_since(start);
    return result;
}

}  // namespace vpod
