// The detector's stages one at a time (features, retrieval, verification), and how the detector
// composes them: the feature recipe it takes from the database, and its thread setting.

#include "vpod/engine/detector.hpp"
#include "vpod/engine/features.hpp"
#include "vpod/engine/retrieval.hpp"
#include "vpod/engine/verification.hpp"
#include "vpod/kernels/voxel_grid.hpp"

#include "../support/box_surface.hpp"
#include "../support/chair_scenes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

using test::chair_database;

constexpr float kInfinityForTest = std::numeric_limits<float>::infinity();

Indices all_columns(const Points& points) {
    Indices indices(static_cast<std::size_t>(points.cols()));
    std::iota(indices.begin(), indices.end(), 0u);
    return indices;
}

TEST(DescribeStage, GivesTheDatabasesVfhForItsOwnModel) {
    const ModelDatabase& db = chair_database();
    const FullModel& full = db.full_models[0];
    ASSERT_EQ(db.entries[0].kind, CutKind::full);
    const std::optional<VfhHistogram> vfh = describe_points(full.points, all_columns(full.points), full.viewpoint, db.config.features);
    ASSERT_TRUE(vfh.has_value());
    const std::span<const float> row = db.vfh.row(0);
    ASSERT_EQ(row.size(), vfh->size());
    for (std::size_t b = 0; b < row.size(); ++b) ASSERT_EQ(row[b], (*vfh)[b]) << "bin " << b;

    // Another switch, another histogram; too few normals, none.
    const Indices all = all_columns(full.points);
    FeatureRecipe sized = db.config.features;
    sized.vfh.fill_size_component = true;
    EXPECT_NE(describe_points(full.points, all, full.viewpoint, sized), vfh);
    const Indices few(all.begin(), all.begin() + 10);
    EXPECT_FALSE(describe_points(full.points, few, full.viewpoint, db.config.features).has_value());
}

TEST(DescribeStage, BadRecipesAreRefused) {
    FeatureRecipe recipe;
    recipe.normal_radius_m = 0;
    EXPECT_THROW(validate_feature_recipe(recipe), std::invalid_argument);
    recipe.normal_k = 10;  // k wins over the radius
    EXPECT_NO_THROW(validate_feature_recipe(recipe));
    recipe = {};
    recipe.voxel_grid->leaf_size = -1;
    EXPECT_THROW(validate_feature_recipe(recipe), std::invalid_argument);
    recipe = {};
    recipe.min_points = 1;
    EXPECT_THROW(validate_feature_recipe(recipe), std::invalid_argument);
}

ClusterDescriptors descriptors_of(const ModelDatabase& db, std::size_t entry) {
    ClusterDescriptors d{VfhHistogram{}, EsfHistogram{}};
    std::copy_n(db.vfh.row(entry).begin(), kVfhBins, d.vfh->begin());
    std::copy_n(db.esf.row(entry).begin(), kEsfBins, d.esf->begin());
    return d;
}

RetrievalConfig retrieval(std::size_t k, CandidatePool pool, Ranking ranking, float max_distance = kInfinityForTest) {
    RetrievalConfig config;
    config.top_k = k;
    config.pool = pool;
    config.ranking = ranking;
    config.max_distance = max_distance;
    return config;
}

TEST(RetrieveStage, ProposesTheNearestEntriesOfItsPool) {
    const ModelDatabase& db = chair_database();
    const std::size_t partial = 1;  // the first cut of the first view
    ASSERT_NE(db.entries[partial].kind, CutKind::full);
    const std::vector<ClusterDescriptors> queries{descriptors_of(db, partial), descriptors_of(db, 0)};

    for (const Ranking ranking : {Ranking::fused, Ranking::vfh, Ranking::esf}) {
        SCOPED_TRACE(ranking_name(ranking));
        const std::vector<std::vector<Match>> all = retrieve(db, queries, retrieval(3, CandidatePool::all_entries, ranking));
        ASSERT_EQ(all.size(), 2u);
        ASSERT_EQ(all[0].size(), 3u);
        EXPECT_EQ(all[0][0].index, partial);
        EXPECT_EQ(all[0][0].distance, 0.0f);
        EXPECT_LE(all[0][1].distance, all[0][2].distance);

        const std::vector<std::vector<Match>> full = retrieve(db, queries, retrieval(5, CandidatePool::full_models, ranking));
        for (const std::vector<Match>& matches : full)
            for (const Match& match : matches) EXPECT_EQ(db.entries[match.index].kind, CutKind::full);
        EXPECT_EQ(full[1][0].index, 0u);

        const std::vector<std::vector<Match>> near = retrieve(db, queries, retrieval(5, CandidatePool::all_entries, ranking, 0.0f));
        for (const Match& match : near[0]) EXPECT_EQ(match.distance, 0.0f);
    }
    EXPECT_THROW(retrieve(db, queries, retrieval(0, CandidatePool::all_entries, Ranking::fused)), std::invalid_argument);
    EXPECT_THROW(retrieve(db, queries, retrieval(kMaxTopK + 1, CandidatePool::all_entries, Ranking::fused)),
                 std::invalid_argument);
    RetrievalConfig no_weight;
    no_weight.vfh_weight = 0;
    EXPECT_THROW(retrieve(db, queries, no_weight), std::invalid_argument);
    EXPECT_THROW(RetrievalIndex(db, {}).search(queries, 0), std::invalid_argument);
}

TEST(RetrieveStage, FusedDistanceIsTheEsfPlusTheWeightedVfh) {
    const ModelDatabase& db = chair_database();
    const std::vector<ClusterDescriptors> query{descriptors_of(db, 1)};
    RetrievalConfig config;
    config.top_k = 20;
    config.one_per_model = false;
    const RetrievalIndex index(db, config);
    const std::vector<Match> found = index.search(query)[0];
    ASSERT_EQ(found.size(), 20u);
    for (const Match& match : found) {
        const float expected = chi_squared_distance(*query[0].esf, db.esf.row(match.index)) +
                               config.vfh_weight * chi_squared_distance(*query[0].vfh, db.vfh.row(match.index));
        EXPECT_NEAR(match.distance, expected, 1e-5f * expected + 1e-7f) << "entry " << match.index;
    }
    // The same ranking as a brute-force sort by that distance (ties by entry).
    std::vector<Match> every;
    for (std::size_t e = 0; e < db.entries.size(); ++e)
        every.push_back({static_cast<std::uint32_t>(e),
                         chi_squared_distance(*query[0].esf, db.esf.row(e)) +
                             config.vfh_weight * chi_squared_distance(*query[0].vfh, db.vfh.row(e))});
    std::stable_sort(every.begin(), every.end(), [](const Match& a, const Match& b) { return a.distance < b.distance; });
    std::size_t same = 0;
    for (std::size_t i = 0; i < found.size(); ++i) same += found[i].index == every[i].index;
    EXPECT_GE(same, 18u) << "the fused search and the brute-force ranking differ beyond rounding ties";

    // One entry per model: the first of each full model in that ranking.
    config.one_per_model = true;
    const std::vector<Match> per_model = RetrievalIndex(db, config).search(query)[0];
    std::vector<std::uint32_t> first_of_model;
    for (const Match& match : every) {
        const std::uint32_t model = db.entries[match.index].full_model;
        if (std::none_of(first_of_model.begin(), first_of_model.end(),
                         [&](std::uint32_t e) { return db.entries[e].full_model == model; }))
            first_of_model.push_back(match.index);
    }
    ASSERT_EQ(per_model.size(), 20u);
    same = 0;
    for (std::size_t i = 0; i < per_model.size(); ++i) {
        same += per_model[i].index == first_of_model[i];
        for (std::size_t j = 0; j < i; ++j)
            EXPECT_NE(db.entries[per_model[i].index].full_model, db.entries[per_model[j].index].full_model) << i << ", " << j;
    }
    EXPECT_GE(same, 18u) << "one entry per model is not the first of each model in the brute-force ranking";
}

TEST(RetrieveStage, AClusterWithoutAVfhIsRankedByItsEsf) {
    const ModelDatabase& db = chair_database();
    ClusterDescriptors sparse = descriptors_of(db, 2);
    sparse.vfh.reset();
    const std::vector<ClusterDescriptors> query{sparse};
    const std::vector<Match> fused = retrieve(db, query, retrieval(8, CandidatePool::all_entries, Ranking::fused))[0];
    const std::vector<Match> esf = retrieve(db, query, retrieval(8, CandidatePool::all_entries, Ranking::esf))[0];
    ASSERT_EQ(fused.size(), 8u);
    for (std::size_t i = 0; i < fused.size(); ++i) {
        EXPECT_EQ(fused[i].index, esf[i].index);
        EXPECT_EQ(fused[i].distance, esf[i].distance);
    }
    EXPECT_TRUE(retrieve(db, query, retrieval(8, CandidatePool::all_entries, Ranking::vfh))[0].empty());
    const std::vector<ClusterDescriptors> nothing{ClusterDescriptors{}};
    EXPECT_TRUE(retrieve(db, nothing, {})[0].empty());
}

/// A world of one cluster: the full model's own points, seen from where it was acquired.
struct OwnModelWorld {
    const FullModel& full;
    std::vector<Indices> clusters;
    std::vector<Eigen::Vector3f> centroids;
    ScanClusters scan;
    VerificationWorld world;

    OwnModelWorld(const FullModel& model, const Points& points, const Indices& cluster)
        : full(model),
          clusters{cluster},
          centroids{(select_points(points, cluster).rowwise().sum() / static_cast<float>(cluster.size()))},
          scan(points, clusters, centroids, std::vector<std::uint8_t>{1}, model.viewpoint, AlignmentConfig{}),
          world(points, clusters, std::vector<std::uint8_t>{1}, {}, model.viewpoint, 0.05f, VerificationConfig{}) {}

    Candidate verified(const ModelDatabase& db) const {
        Candidate candidate = align_match(db, {0, 0.0f}, scan, 0, AlignmentConfig{});
        gather_evidence(candidate, verification_models(db, VerificationConfig{}), world, scan, 0);
        return candidate;
    }
};

TEST(VerifyStages, AModelVerifiesOnItsOwnPoints) {
    const ModelDatabase& db = chair_database();
    const FullModel& full = db.full_models[0];
    const OwnModelWorld own(full, full.points, all_columns(full.points));

    const Alignment alignment = align_candidate(db, 0, own.scan, 0, AlignmentConfig{});
    EXPECT_EQ(alignment.verdict, AlignmentVerdict::aligned);
    EXPECT_LT(alignment.tilt_deg, 1.0);
    EXPECT_LT(std::abs(alignment.floor_offset), 0.01f);

    const Candidate candidate = own.verified(db);
    EXPECT_EQ(candidate.alignment, AlignmentVerdict::aligned);
    EXPECT_GT(candidate.score, 0.95);
    EXPECT_GT(candidate.two_way_score, 0.95);
    EXPECT_GT(candidate.unoccluded_points, 0u);
    EXPECT_EQ(judge(candidate, DecisionRule{}), CandidateVerdict::verified);

    // Another cluster index is refused: this scan verifies only cluster 0.
    EXPECT_THROW(align_candidate(db, 0, own.scan, 1, AlignmentConfig{}), std::invalid_argument);
}

TEST(VerifyStages, ModelsAreVerifiedOnTheirVoxelGridOrAsStored) {
    const ModelDatabase& db = chair_database();
    VerificationConfig config;
    const std::vector<Points> gridded = verification_models(db, config);
    ASSERT_EQ(gridded.size(), db.full_models.size());
    for (std::size_t m = 0; m < gridded.size(); ++m) {
        const Points expected = voxel_grid(db.full_models[m].points, VoxelGridParams{config.model_leaf, 1});
        ASSERT_EQ(gridded[m].cols(), expected.cols());
        EXPECT_TRUE(gridded[m] == expected) << "model " << m;
        EXPECT_LT(gridded[m].cols(), db.full_models[m].points.cols()) << "model " << m;
    }
    config.model_leaf = 0;
    const std::vector<Points> stored = verification_models(db, config);
    for (std::size_t m = 0; m < stored.size(); ++m) EXPECT_TRUE(stored[m] == db.full_models[m].points) << "model " << m;

    // Its evidence comes from the model it is given: an aligned candidate of a model it lacks is refused.
    const FullModel& full = db.full_models[0];
    const OwnModelWorld own(full, full.points, all_columns(full.points));
    Candidate candidate = align_match(db, {0, 0.0f}, own.scan, 0, AlignmentConfig{});
    ASSERT_EQ(candidate.alignment, AlignmentVerdict::aligned);
    const Candidate on_grid = own.verified(db);
    gather_evidence(candidate, stored, own.world, own.scan, 0);
    EXPECT_GT(candidate.unoccluded_points, on_grid.unoccluded_points);
    EXPECT_GT(on_grid.score, 0.95);
    EXPECT_GT(on_grid.two_way_score, 0.95);
    EXPECT_THROW(gather_evidence(candidate, std::span<const Points>(stored.data(), 0), own.world, own.scan, 0),
                 std::out_of_range);

    config.model_leaf = -0.01f;
    EXPECT_THROW(verification_models(db, config), std::invalid_argument);
    config.model_leaf = std::numeric_limits<float>::infinity();
    EXPECT_THROW(validate_verification_config(config), std::invalid_argument);
}

TEST(VerifyStages, AModelSeenFromItsOtherSideIsTurnedRoundByASecondStart) {
    // The cluster is the model turned by 180 deg about its vertical: the bearings agree, so the
    // bearing-matched start faces the wrong way; the second of two starts faces the right way.
    const ModelDatabase& db = chair_database();
    const FullModel& full = db.full_models[0];
    const Eigen::Vector3f centre = full.points.rowwise().mean();
    const Eigen::Affine3f turn = Eigen::Translation3f(centre.x(), centre.y(), 0) *
                                 Eigen::AngleAxisf(std::numbers::pi_v<float>, Eigen::Vector3f::UnitZ()) *
                                 Eigen::Translation3f(-centre.x(), -centre.y(), 0);
    const Points turned = (turn.linear() * full.points).colwise() + turn.translation();
    const OwnModelWorld own(full, turned, all_columns(turned));
    const auto yaw_error_deg = [&](const Alignment& alignment) {
        const Eigen::Matrix3f error = turn.linear().transpose() * alignment.pose.topLeftCorner<3, 3>();
        return std::abs(std::atan2(error(1, 0), error(0, 0))) * 180 / std::numbers::pi;
    };
    AlignmentConfig config;
    config.turn_starts = 1;
    EXPECT_GT(yaw_error_deg(align_candidate(db, 0, own.scan, 0, config)), 20.0);
    config.turn_starts = 2;
    const Alignment two = align_candidate(db, 0, own.scan, 0, config);
    EXPECT_EQ(two.verdict, AlignmentVerdict::aligned);
    EXPECT_LT(yaw_error_deg(two), 2.0);
    EXPECT_LT((two.pose.topRightCorner<3, 1>() - turn.translation()).norm(), 0.02f);

    for (const std::uint32_t bad : {0u, kMaxTurnStarts + 1}) {
        config.turn_starts = bad;
        EXPECT_THROW(align_candidate(db, 0, own.scan, 0, config), std::invalid_argument);
        VerificationConfig verification;
        verification.alignment = config;
        EXPECT_THROW(validate_verification_config(verification), std::invalid_argument);
    }
}

TEST(VerifyStages, AClusterRaisedByAShelfAboveTheModelStartsFromTheFloorToo) {
    // The cluster is the model and a shelf board above it: its centroid is higher than the
    // model's by more than max_floor_offset, so the centroid start lifts the model off the floor;
    // the start from the model's own height pairs every model point and wins, with either metric;
    // the centroid start alone leaves the model off the floor or loses its pairs.
    const ModelDatabase& db = chair_database();
    const FullModel& full = db.full_models[0];
    const Eigen::Vector3f centre = db.entries[0].centroid;
    const Points shelf = test::box_surface({centre.x() - 0.2f, centre.y() - 0.2f, 1.3f}, {0.4f, 0.4f, 0.02f});
    Points points(3, full.points.cols() + shelf.cols());
    points << full.points, shelf;
    const OwnModelWorld own(full, points, all_columns(points));
    for (const IcpMetric metric : {IcpMetric::point_to_plane, IcpMetric::point_to_point}) {
        SCOPED_TRACE(icp_metric_name(metric));
        AlignmentConfig config;
        config.icp.metric = metric;
        ASSERT_GT(own.centroids[0].z() - centre.z(), config.max_floor_offset);
        config.max_top_difference = std::numeric_limits<float>::infinity();  // the shelf is the cluster's top

        const Alignment from_floor = align_candidate(db, 0, own.scan, 0, config);
        EXPECT_EQ(from_floor.verdict, AlignmentVerdict::aligned);
        EXPECT_LT(std::abs(from_floor.floor_offset), 0.01f);
        EXPECT_LT(((from_floor.pose * centre.homogeneous()).head<3>() - centre).norm(), 0.02f);
        config.floor_starts = false;
        const Alignment from_centroid = align_candidate(db, 0, own.scan, 0, config);
        EXPECT_NE(from_centroid.verdict, AlignmentVerdict::aligned);
    }
}

TEST(VerifyStages, TopsTooFarApartAreRejectedBeforeIcp) {
    // The shelf board above the chair is the cluster's top, 0.4 m above the model's: standing on
    // the floor the model cannot reach it, and no ICP is run.
    const ModelDatabase& db = chair_database();
    const FullModel& full = db.full_models[0];
    const float model_top = full.points.row(2).maxCoeff();
    const Eigen::Vector3f centre = db.entries[0].centroid;
    const Points shelf = test::box_surface({centre.x() - 0.2f, centre.y() - 0.2f, model_top + 0.38f}, {0.4f, 0.4f, 0.02f});
    Points points(3, full.points.cols() + shelf.cols());
    points << full.points, shelf;
    const OwnModelWorld own(full, points, all_columns(points));
    AlignmentConfig config;
    const Alignment rejected = align_candidate(db, 0, own.scan, 0, config);
    EXPECT_EQ(rejected.verdict, AlignmentVerdict::off_floor);
    EXPECT_NEAR(rejected.floor_offset, 0.40f, 1e-4f);
    EXPECT_TRUE(rejected.pose.isIdentity());

    // Allowed that far, ICP runs, and the start from the floor aligns the chair under the shelf.
    config.max_top_difference = 0.41f;
    const Alignment tried = align_candidate(db, 0, own.scan, 0, config);
    EXPECT_EQ(tried.verdict, AlignmentVerdict::aligned);
    EXPECT_LT(std::abs(tried.floor_offset), 0.01f);
    // The model's own cluster has its top.
    const OwnModelWorld alone(full, full.points, all_columns(full.points));
    EXPECT_EQ(align_candidate(db, 0, alone.scan, 0, AlignmentConfig{}).verdict, AlignmentVerdict::aligned);

    VerificationConfig verification;
    verification.alignment.max_top_difference = -0.1f;
    EXPECT_THROW(validate_verification_config(verification), std::invalid_argument);
    verification.alignment.max_top_difference = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(validate_verification_config(verification), std::invalid_argument);
}

TEST(VerifyStages, AWallBeforeTheModelHidesItAndTheWorldKeepsTheWall) {
    const ModelDatabase& db = chair_database();
    const FullModel& full = db.full_models[0];
    // A crate halfway between the sensor and the model, in the world but in no cluster: at half
    // the distance it subtends what a 1.6 m object would at the model.
    const Eigen::Vector3f centre = full.points.rowwise().mean();
    const Eigen::Vector3f middle = (centre + full.viewpoint) / 2;
    const Points board = test::box_surface(middle - Eigen::Vector3f::Constant(0.4f), Eigen::Vector3f::Constant(0.8f));
    Points world(3, full.points.cols() + board.cols());
    world << full.points, board;
    const OwnModelWorld own(full, world, all_columns(full.points));
    const Candidate hidden = own.verified(db);

    const OwnModelWorld open(full, full.points, all_columns(full.points));
    const Candidate seen = open.verified(db);
    EXPECT_LT(hidden.unoccluded_points * 4, seen.unoccluded_points);
}

/// Points on a square grid in the plane x = `x`, `step` apart, `rows` a side, from (y, z) = (0, 0.2).
Points wall_grid(float x, int rows, float step) {
    Points grid(3, rows * rows);
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < rows; ++j)
            grid.col(i * rows + j) = Eigen::Vector3f(x, step * static_cast<float>(i), 0.2f + step * static_cast<float>(j));
    return grid;
}

/// Three clusters seen from the origin: a dense one (1 cm), a sparse one (5.8 cm) and a sparse
/// one that is not verified.
struct SpacedClusters {
    Points world;
    std::vector<Indices> clusters;
    std::vector<std::uint8_t> verified{1, 1, 0};

    SpacedClusters() {
        const Points dense = wall_grid(2, 30, 0.01f), sparse = wall_grid(3, 10, 0.058f), unverified = wall_grid(4, 10, 0.058f);
        world.resize(3, dense.cols() + sparse.cols() + unverified.cols());
        world << dense, sparse, unverified;
        Indices all = all_columns(world);
        const auto first = all.begin() + dense.cols(), second = first + sparse.cols();
        clusters = {Indices(all.begin(), first), Indices(first, second), Indices(second, all.end())};
    }

    VerificationWorld verification(const VerificationConfig& config) const {
        return VerificationWorld(world, clusters, verified, {}, Eigen::Vector3f::Zero(), 0.0f, config);
    }
};

TEST(VerifyStages, ASparseClusterIsScoredWithinARadiusThatFollowsItsSpacing) {
    const SpacedClusters scene;
    VerificationConfig config;
    const VerificationWorld world = scene.verification(config);
    EXPECT_EQ(world.score_radius(0), config.score_radius);  // 1.5 x 1 cm is under 4 cm
    EXPECT_NEAR(world.score_radius(1), 0.09f, 1e-6f);      // 1.5 x 5.8 cm, rounded up to 5 mm
    EXPECT_EQ(world.score_radius(2), config.score_radius);  // not verified

    config.score_radius_per_spacing = 0.8f;  // 4.64 cm
    EXPECT_NEAR(scene.verification(config).score_radius(1), 0.05f, 1e-6f);
    config.score_radius_per_spacing = 5;  // 29 cm, capped at 3 x 4 cm
    EXPECT_NEAR(scene.verification(config).score_radius(1), 0.12f, 1e-6f);
    config.score_radius_per_spacing = 0;
    EXPECT_EQ(scene.verification(config).score_radius(1), config.score_radius);

    EXPECT_THROW(VerificationWorld(scene.world, scene.clusters, std::vector<std::uint8_t>{1, 1}, {},
                                   Eigen::Vector3f::Zero(), 0.0f, VerificationConfig{}),
                 std::invalid_argument);
}

TEST(VerifyStages, AGroupIsScoredWithinARadiusFromItsClustersPoints) {
    const SpacedClusters scene;
    const VerificationConfig config;
    const std::vector<ClusterGroup> groups{{1}, {2}, {0, 2}};
    const VerificationWorld world(scene.world, scene.clusters, scene.verified, groups, Eigen::Vector3f::Zero(), 0.0f, config);
    EXPECT_EQ(world.score_radius(3), world.score_radius(1));  // a piece of the sparse cluster: its radius
    EXPECT_NEAR(world.score_radius(4), 0.09f, 1e-6f);         // of the unverified sparse cluster: from its points
    // The dense and the sparse cluster's points together: their median spacing is the dense one's.
    EXPECT_EQ(world.score_radius(5), config.score_radius);

    for (const std::vector<ClusterGroup>& bad :
         {std::vector<ClusterGroup>{{}}, std::vector<ClusterGroup>{{1, 1}}, std::vector<ClusterGroup>{{0, 3}}})
        EXPECT_THROW(VerificationWorld(scene.world, scene.clusters, scene.verified, bad, Eigen::Vector3f::Zero(), 0.0f, config),
                     std::invalid_argument);
}

TEST(VerifyStages, AModelBetweenASparseClustersRowsMatchesWithinTheWiderRadius) {
    // The model lies between the sparse cluster's rows, 4.1 cm from its nearest points: beyond
    // the fixed 4 cm, within the cluster's 9 cm.
    const SpacedClusters scene;
    const std::vector<Eigen::Vector3f> centroids(3, Eigen::Vector3f::Zero());
    const ScanClusters scan(scene.world, scene.clusters, centroids, scene.verified, Eigen::Vector3f::Zero(),
                            AlignmentConfig{});
    VisibleModel model;
    model.points = wall_grid(3, 9, 0.058f).colwise() + Eigen::Vector3f(0, 0.029f, 0.029f);
    model.visible.assign(static_cast<std::size_t>(model.points.cols()), 1);
    model.visible_count = static_cast<std::uint32_t>(model.points.cols());

    const Scores wide = score_model(model, scene.verification(VerificationConfig{}), scan, 1);
    EXPECT_EQ(wide.score, 1.0);
    EXPECT_GT(wide.two_way_score, 0.75);
    VerificationConfig fixed;
    fixed.score_radius_per_spacing = 0;
    const Scores narrow = score_model(model, scene.verification(fixed), scan, 1);
    EXPECT_EQ(narrow.score, 0.0);
    EXPECT_EQ(narrow.two_way_score, 0.0);
}

TEST(VerifyStages, BadConfigsAreRefused) {
    VerificationConfig config;
    config.score_radius = 0;
    EXPECT_THROW(validate_verification_config(config), std::invalid_argument);
    config = {};
    config.alignment.max_tilt_deg = 200;
    EXPECT_THROW(validate_verification_config(config), std::invalid_argument);
    config = {};
    config.occlusion.cone_half_angle_deg = 0;
    EXPECT_THROW(validate_verification_config(config), std::invalid_argument);
    config = {};
    config.score_radius_per_spacing = -1;
    EXPECT_THROW(validate_verification_config(config), std::invalid_argument);
    config.score_radius_per_spacing = kInfinityForTest;
    EXPECT_THROW(validate_verification_config(config), std::invalid_argument);
    EXPECT_NO_THROW(validate_verification_config(VerificationConfig{}));
}

/// The chair database's full models at another voxel leaf.
ModelDatabase coarse_database() {
    std::vector<ModelView> views;
    for (std::size_t f = 0; f < 4; ++f) {
        const FullModel& full = chair_database().full_models[f];
        views.push_back({"chair", full.name, full.points, full.viewpoint, full.object_pose});
    }
    DatabaseConfig config;
    config.features.voxel_grid = VoxelGridParams{0.02f, 1};
    return build_model_database(views, config);
}

TEST(DetectorStages, TheDatabasesFeatureRecipeIsUsedOrTheConfigRefused) {
    const ModelDatabase coarse = coarse_database();
    ASSERT_EQ(coarse.config.features.voxel_grid->leaf_size, 0.02f);
    // A 1 cm segmentation against a 2 cm database would compare unlike VFHs: refused.
    EXPECT_THROW(Detector(coarse, DetectorConfig{}), std::invalid_argument);
    // Without a config the detector takes the database's grid, and so does detector_defaults.
    const Detector detector(coarse);
    ASSERT_TRUE(detector.config().segmentation.voxel_grid.has_value());
    EXPECT_EQ(detector.config().segmentation.voxel_grid->leaf_size, 0.02f);
    EXPECT_NO_THROW(Detector(coarse, detector_defaults(coarse)));

    // The clusters' VFHs are computed on the 2 cm grid: the same as describe_points on a 2 cm
    // segmentation of the scan.
    scanner::SceneObject chair = test::reference_chair();
    chair.position = {2.2f, 0.6f, 0.0f};
    const test::SceneScan scene = test::scan_scene({chair});
    const DetectionResult result = detector.detect(scene.scan.cloud.points, scene.sensor_pose);
    const SegmentedScan segmented = segment_scan(scene.scan.cloud.points, detector.config().segmentation);
    ASSERT_FALSE(result.detections.empty());
    const Detection& first = result.detections[0];
    ASSERT_TRUE(first.vfh.has_value());
    EXPECT_EQ(first.vfh, describe_points(segmented.points, segmented.clusters[first.cluster - 1].indices,
                                         scene.sensor_pose.translation(), coarse.config.features));
}

TEST(DetectorStages, AThreadCountGivesTheSameResult) {
    scanner::SceneObject chair = test::reference_chair();
    chair.position = {2.4f, 0.8f, 0.0f};
    chair.yaw_deg = 150;
    const test::SceneScan scene = test::scan_scene({chair});
    DetectorConfig one = detector_defaults(chair_database());
    one.threads = 1;
    DetectorConfig two = one;
    two.threads = 2;
    const DetectionResult a = Detector(chair_database(), one).detect(scene.scan.cloud.points, scene.sensor_pose);
    const DetectionResult b = Detector(chair_database(), two).detect(scene.scan.cloud.points, scene.sensor_pose);
    ASSERT_EQ(a.detections.size(), b.detections.size());
    for (std::size_t d = 0; d < a.detections.size(); ++d) {
        EXPECT_EQ(a.detections[d].object_class, b.detections[d].object_class);
        ASSERT_EQ(a.detections[d].candidates.size(), b.detections[d].candidates.size());
        for (std::size_t c = 0; c < a.detections[d].candidates.size(); ++c) {
            EXPECT_EQ(a.detections[d].candidates[c].pose, b.detections[d].candidates[c].pose);
            EXPECT_EQ(a.detections[d].candidates[c].score, b.detections[d].candidates[c].score);
        }
    }
    DetectorConfig too_many = one;
    too_many.threads = kMaxDetectorThreads + 1;
    EXPECT_THROW(Detector(chair_database(), too_many), std::invalid_argument);
}

}  // namespace
}  // namespace vpod
