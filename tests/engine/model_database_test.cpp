#include "vpod/engine/model_database.hpp"

#include "../support/box_surface.hpp"

#include "vpod/kernels/normals.hpp"
#include "vpod/kernels/vfh.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

using test::box_surface;

std::vector<PartialCut> of_kind(const std::vector<PartialCut>& cuts, CutKind kind) {
    std::vector<PartialCut> out;
    for (const PartialCut& cut : cuts)
        if (cut.kind == kind) out.push_back(cut);
    return out;
}

/// Range of `points[indices]` along `axis`.
std::pair<float, float> range_along(const Points& points, const Indices& indices, const Eigen::Vector3f& axis) {
    float low = std::numeric_limits<float>::infinity(), high = -low;
    for (std::uint32_t i : indices) {
        const float t = axis.dot(points.col(i));
        low = std::min(low, t), high = std::max(high, t);
    }
    return {low, high};
}

// A box 1 m wide (y, across the view), 0.5 m deep (x, along it), 0.9 m tall, seen from -x:
// the bottom loses 0.1 ... 0.6 m (6 cuts, 0.8 ... 0.3 m left), each side 0.1 ... 0.7 m (7 cuts,
// 0.9 ... 0.3 m left); s = 10 cm, t = 20-30 cm.
TEST(PartialModels, BoxGivesTheExpectedCutsAndExtents) {
    const Points box = box_surface({0, -0.5f, 0}, {0.5f, 1.0f, 0.9f});
    const Eigen::Vector3f viewpoint(-3, 0, 1.5f);
    const Eigen::Vector3f left = left_axis(box, viewpoint);
    EXPECT_NEAR(left.y(), 1.0f, 1e-6f);  // facing +x, the sensor's left is +y
    EXPECT_NEAR(left.x(), 0.0f, 1e-6f);
    EXPECT_EQ(left.z(), 0.0f);

    const std::vector<PartialCut> cuts = partial_models(box, viewpoint);
    ASSERT_EQ(cuts.size(), 20u);
    const std::vector<PartialCut> bottom = of_kind(cuts, CutKind::bottom), from_left = of_kind(cuts, CutKind::left),
                                  from_right = of_kind(cuts, CutKind::right);
    ASSERT_EQ(bottom.size(), 6u);
    ASSERT_EQ(from_left.size(), 7u);
    ASSERT_EQ(from_right.size(), 7u);
    EXPECT_TRUE(std::equal(cuts.begin(), cuts.begin() + 6, bottom.begin(),
                           [](const PartialCut& a, const PartialCut& b) { return a.points == b.points; }));
    for (std::size_t k = 1; k <= 6; ++k) {
        const PartialCut& cut = bottom[k - 1];
        EXPECT_NEAR(cut.cut_m, 0.1f * static_cast<float>(k), 1e-6f);
        EXPECT_NEAR(cut.remaining_extent_m, 0.9f - 0.1f * static_cast<float>(k), 0.011f) << k;
        const auto [low, high] = range_along(box, cut.points, Eigen::Vector3f::UnitZ());
        EXPECT_NEAR(low, 0.1f * static_cast<float>(k), 0.011f);
        EXPECT_NEAR(high, 0.9f, 1e-6f);
        EXPECT_FLOAT_EQ(high - low, cut.remaining_extent_m);
    }
    for (std::size_t k = 1; k <= 7; ++k) {
        const float removed = 0.1f * static_cast<float>(k);
        const PartialCut& l = from_left[k - 1];
        const PartialCut& r = from_right[k - 1];
        EXPECT_NEAR(l.remaining_extent_m, 1.0f - removed, 0.011f) << k;
        EXPECT_NEAR(r.remaining_extent_m, 1.0f - removed, 0.011f) << k;
        // A left cut takes the +y side away and keeps the -y face whole; a right cut the reverse.
        const auto [l_low, l_high] = range_along(box, l.points, Eigen::Vector3f::UnitY());
        EXPECT_NEAR(l_low, -0.5f, 1e-6f);
        EXPECT_NEAR(l_high, 0.5f - removed, 0.011f);
        const auto [r_low, r_high] = range_along(box, r.points, Eigen::Vector3f::UnitY());
        EXPECT_NEAR(r_low, -0.5f + removed, 0.011f);
        EXPECT_NEAR(r_high, 0.5f, 1e-6f);
        // Heights are untouched by side cuts.
        const auto [z_low, z_high] = range_along(box, l.points, Eigen::Vector3f::UnitZ());
        EXPECT_EQ(z_low, 0.0f);
        EXPECT_NEAR(z_high, 0.9f, 1e-6f);
    }
    EXPECT_LE(from_left.back().remaining_extent_m, 0.3f + kExtentTolerance);
    EXPECT_GE(from_left.back().remaining_extent_m, 0.2f - kExtentTolerance);
}

TEST(PartialModels, StepAndThresholdAreParameters) {
    const Points box = box_surface({0, -0.5f, 0}, {0.5f, 1.0f, 0.9f});
    // s = 30 cm: the sides go 1.0 -> 0.7 -> 0.4, and the cut to 0.1 m would pass t, so it is not
    // made; the bottom goes 0.9 -> 0.6 -> 0.3.
    const std::vector<PartialCut> coarse = partial_models(box, {-3, 0, 1.5f}, {0.3f, 0.2f, 0.3f});
    EXPECT_EQ(of_kind(coarse, CutKind::left).size(), 2u);
    EXPECT_EQ(of_kind(coarse, CutKind::bottom).size(), 2u);
    // t = 50-60 cm: 1.0 -> 0.9 ... 0.6 (4 cuts a side), 0.9 -> 0.8 ... 0.6 (3).
    const std::vector<PartialCut> wide = partial_models(box, {-3, 0, 1.5f}, {0.1f, 0.5f, 0.6f});
    EXPECT_EQ(of_kind(wide, CutKind::right).size(), 4u);
    EXPECT_EQ(of_kind(wide, CutKind::bottom).size(), 3u);
    // Nothing to cut on an object already within t.
    EXPECT_TRUE(partial_models(box_surface({0, 0, 0}, {0.25f, 0.25f, 0.25f}), {-3, 0, 1.5f}).empty());
}

// Left and right belong to the viewpoint: mirroring the scene (y -> -y, viewpoint included)
// turns each left cut into the mirror image's right cut, point for point.
TEST(PartialModels, LeftAndRightSwapInAMirror) {
    // An L: a box with a tall post at its +y end, seen from off to the side.
    const Points base = box_surface({0, -0.5f, 0}, {0.5f, 1.0f, 0.4f});
    const Points post = box_surface({0.1f, 0.3f, 0.4f}, {0.2f, 0.2f, 0.6f});
    Points object(3, base.cols() + post.cols());
    object << base, post;
    const Eigen::Vector3f viewpoint(-2.5f, 0.8f, 1.5f);
    Points mirrored = object;
    mirrored.row(1) *= -1.0f;
    const Eigen::Vector3f mirrored_viewpoint(viewpoint.x(), -viewpoint.y(), viewpoint.z());

    const std::vector<PartialCut> cuts = partial_models(object, viewpoint);
    const std::vector<PartialCut> image = partial_models(mirrored, mirrored_viewpoint);
    const auto left = of_kind(cuts, CutKind::left), right = of_kind(cuts, CutKind::right);
    const auto image_left = of_kind(image, CutKind::left), image_right = of_kind(image, CutKind::right);
    ASSERT_FALSE(left.empty());
    ASSERT_EQ(left.size(), image_right.size());
    ASSERT_EQ(right.size(), image_left.size());
    for (std::size_t k = 0; k < left.size(); ++k) {
        EXPECT_EQ(left[k].points, image_right[k].points) << k;
        EXPECT_EQ(left[k].remaining_extent_m, image_right[k].remaining_extent_m);
    }
    for (std::size_t k = 0; k < right.size(); ++k) EXPECT_EQ(right[k].points, image_left[k].points) << k;
    // The object is not symmetric, so the test can tell left from right: the first left cut
    // removes part of the post (+y, the sensor's left), the first right cut none of it.
    EXPECT_GT(left_axis(object, viewpoint).y(), 0.9f);
    auto post_points = [&](const PartialCut& cut) {
        return std::count_if(cut.points.begin(), cut.points.end(), [&](std::uint32_t i) { return i >= base.cols(); });
    };
    EXPECT_LT(post_points(left[0]), post.cols());
    EXPECT_EQ(post_points(right[0]), post.cols());
}

TEST(PartialModels, RefusesBadInput) {
    const Points box = box_surface({0, 0, 0}, {0.5f, 0.5f, 0.5f});
    EXPECT_THROW(partial_models(box, {0.25f, 0.25f, 3}), std::invalid_argument);  // straight above
    EXPECT_THROW(partial_models(box, {-3, 0, 1}, {0, 0.2f, 0.3f}), std::invalid_argument);
    EXPECT_THROW(partial_models(box, {-3, 0, 1}, {0.1f, 0.4f, 0.3f}), std::invalid_argument);
    EXPECT_THROW(partial_models(box, {NAN, 0, 1}), std::invalid_argument);
    EXPECT_THROW(partial_models(Points(3, 0), {-3, 0, 1}), std::invalid_argument);
    Points with_nan = box;
    with_nan.col(0).setConstant(NAN);
    for (const PartialCut& cut : partial_models(with_nan, {-3, 0, 1}))
        EXPECT_TRUE(std::find(cut.points.begin(), cut.points.end(), 0u) == cut.points.end());
}

std::vector<ModelView> two_class_views() {
    std::vector<ModelView> views;
    views.push_back({"table", "wide", box_surface({0, -0.6f, 0}, {0.6f, 1.2f, 0.75f}), {-3, 0, 1.5f}});
    views.push_back({"chair", "tall", box_surface({0, -0.2f, 0}, {0.4f, 0.4f, 0.9f}), {-2, 0, 1.5f}});
    views.push_back({"table", "turned", box_surface({0, 0, 0}, {1.2f, 0.6f, 0.75f}), {-3, 0.3f, 1.5f}});
    return views;
}

TEST(ModelDatabase, HoldsFullModelsTheirCutsAndOneVfhAndEsfPerEntry) {
    const std::vector<ModelView> views = two_class_views();
    DatabaseConfig config;
    const ModelDatabase db = build_model_database(views, config);
    ASSERT_EQ(db.classes, (std::vector<std::string>{"chair", "table"}));
    ASSERT_EQ(db.full_models.size(), 3u);
    EXPECT_EQ(db.full_models[0].class_id, 1u);
    EXPECT_EQ(db.full_models[1].class_id, 0u);
    EXPECT_EQ(db.vfh.rows(), db.entries.size());
    EXPECT_EQ(db.esf.rows(), db.entries.size());
    EXPECT_EQ(db.count(0, CutKind::full) + db.count(1, CutKind::full), 3u);
    // The chair box 0.4 x 0.4 x 0.9: 6 bottom cuts, 1 a side (0.4 -> 0.3).
    EXPECT_EQ(db.count(0, CutKind::bottom), 6u);
    EXPECT_EQ(db.count(0, CutKind::left), 1u);
    EXPECT_EQ(db.count(0, CutKind::right), 1u);

    std::size_t previous_full = 0;
    for (std::size_t i = 0; i < db.entries.size(); ++i) {
        const ModelEntry& e = db.entries[i];
        const FullModel& full = db.full_models[e.full_model];
        EXPECT_EQ(e.class_id, full.class_id);
        EXPECT_GE(e.full_model, previous_full);
        if (e.kind == CutKind::full) {
            EXPECT_EQ(e.points.size(), static_cast<std::size_t>(full.points.cols()));
            EXPECT_TRUE(i == 0 || db.entries[i - 1].full_model + 1 == e.full_model);
        }
        previous_full = e.full_model;
        const Points points = db.entry_points(i);
        EXPECT_LT((e.centroid.cast<double>() - points.cast<double>().rowwise().mean()).norm(), 1e-6);
        // The stored VFH is the kernel's, from normals among the entry's own points.
        const SurfaceNormals normals =
            estimate_cluster_normals(full.points, e.points.indices(), {0, config.features.normal_radius_m, full.viewpoint});
        VfhParams params;
        params.viewpoint = full.viewpoint;
        const VfhHistogram expected = compute_vfh(points, normals.normals, params);
        const std::span<const float> row = db.vfh.row(i);
        ASSERT_TRUE(std::equal(row.begin(), row.end(), expected.begin())) << i;
        // And the ESF the recipe's sampler draws from the same points.
        EsfParams esf;
        esf.samples = config.features.esf.samples;
        esf.seed = config.features.esf.seed;
        const std::optional<EsfHistogram> shape = compute_esf(points, esf);
        ASSERT_TRUE(shape);
        const std::span<const float> esf_row = db.esf.row(i);
        ASSERT_TRUE(std::equal(esf_row.begin(), esf_row.end(), shape->begin())) << i;
    }
    // Downsampled at 1 cm: the 1 cm grid of the box stays about as dense.
    EXPECT_GT(db.full_models[1].points.cols(), 3000);
}

TEST(ModelDatabase, SameForOneAndTwoThreads) {
    const std::vector<ModelView> views = two_class_views();
    auto build = [&](std::size_t threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        return build_model_database(views);
    };
    const ModelDatabase one = build(1), two = build(2);
    ASSERT_EQ(one.entries.size(), two.entries.size());
    for (std::size_t i = 0; i < one.entries.size(); ++i) {
        EXPECT_EQ(one.entries[i].points, two.entries[i].points);
        EXPECT_EQ(one.entries[i].centroid, two.entries[i].centroid);
    }
    for (std::size_t f = 0; f < one.full_models.size(); ++f)
        EXPECT_EQ(one.full_models[f].points, two.full_models[f].points);
    EXPECT_EQ(std::memcmp(one.vfh.data(), two.vfh.data(), one.vfh.rows() * one.vfh.stride() * sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(one.esf.data(), two.esf.data(), one.esf.rows() * one.esf.stride() * sizeof(float)), 0);
}

TEST(PointMask, HoldsAscendingColumnsAsBits) {
    const Indices columns{0, 5, 63, 64, 129};
    const PointMask mask = PointMask::of(columns, 130);
    ASSERT_EQ(mask.words.size(), 3u);
    EXPECT_EQ(mask.words[0], (std::uint64_t{1} << 0) | (std::uint64_t{1} << 5) | (std::uint64_t{1} << 63));
    EXPECT_EQ(mask.words[1], std::uint64_t{1});
    EXPECT_EQ(mask.words[2], std::uint64_t{1} << 1);
    EXPECT_EQ(mask.size(), columns.size());
    EXPECT_EQ(mask.indices(), columns);
    EXPECT_TRUE(PointMask::of({}, 0).words.empty());
    EXPECT_THROW(PointMask::of({3, 2}, 10), std::invalid_argument);
    EXPECT_THROW(PointMask::of({2, 2}, 10), std::invalid_argument);
    EXPECT_THROW(PointMask::of({10}, 10), std::invalid_argument);
}

TEST(ModelDatabase, RefusesBadViewsAndParameters) {
    std::vector<ModelView> views = two_class_views();
    views[1].object_class.clear();
    EXPECT_THROW(build_model_database(views), std::invalid_argument);
    views = two_class_views();
    views[0].points = box_surface({0, 0, 0}, {0.02f, 0.02f, 0.02f});  // a handful of points
    const ModelDatabase skipped = build_model_database(views);
    EXPECT_EQ(skipped.skipped_views, std::vector<std::string>{views[0].name});
    EXPECT_EQ(skipped.full_models.size(), views.size() - 1);
    for (ModelView& view : views)
        if (view.object_class == views[0].object_class) view.points = views[0].points;
    try {
        build_model_database(views);
        ADD_FAILURE() << "a class with no view left was accepted";
    } catch (const std::invalid_argument& error) {
        EXPECT_NE(std::string(error.what()).find("every view of class '" + views[0].object_class + "' is too sparse"),
                  std::string::npos) << error.what();
    }
    DatabaseConfig bad;
    bad.features.normal_radius_m = 0;
    EXPECT_THROW(build_model_database(two_class_views(), bad), std::invalid_argument);
    bad = {};
    bad.features.min_points = 1;
    EXPECT_THROW(build_model_database(two_class_views(), bad), std::invalid_argument);
    EXPECT_TRUE(build_model_database(std::span<const ModelView>{}).entries.empty());
}

}  // namespace
}  // namespace vpod
