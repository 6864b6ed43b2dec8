#include "vpod/kernels/occlusion.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <vector>

namespace vpod {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
const Eigen::Vector3f kSensor(0, 0, 1.5f);

/// A wall x = `x` of points every `step` metres over y, z in [-1, 1] + 1.5.
Points wall(float x, float step) {
    const int n = static_cast<int>(2.0f / step) + 1;
    Points points(3, n * n);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            points.col(i * n + j) = Eigen::Vector3f(x, -1.0f + step * static_cast<float>(i), 0.5f + step * static_cast<float>(j));
    return points;
}

Indices all_of(const Points& points) {
    Indices indices(static_cast<std::size_t>(points.cols()));
    for (std::size_t i = 0; i < indices.size(); ++i) indices[i] = static_cast<std::uint32_t>(i);
    return indices;
}

std::vector<std::uint8_t> visible(const OcclusionScene& scene, const Points& model, std::uint32_t excluded) {
    std::vector<std::uint8_t> out(static_cast<std::size_t>(model.cols()), 7);
    scene.visible(model, excluded, out);
    return out;
}

TEST(OcclusionScene, APointBehindAWallIsHiddenAndInFrontVisible) {
    const Points world = wall(2.0f, 0.01f);
    Points model(3, 5);
    model.col(0) = Eigen::Vector3f(3.0f, 0.1f, 1.6f);    // behind the wall
    model.col(1) = Eigen::Vector3f(1.0f, 0.1f, 1.6f);    // in front
    model.col(2) = Eigen::Vector3f(2.02f, 0.1f, 1.6f);   // behind by less than the 3 cm gap
    model.col(3) = Eigen::Vector3f(2.05f, 0.1f, 1.6f);   // behind by more
    model.col(4) = Eigen::Vector3f(kNaN, 0.1f, 1.6f);    // invalid: never visible
    const std::vector<Indices> none;
    const OcclusionScene scene(world, none, kSensor);
    EXPECT_EQ(visible(scene, model, no_cluster), (std::vector<std::uint8_t>{0, 1, 1, 0, 0}));
    std::vector<std::uint8_t> oracle(5);
    visible_brute_force(world, none, kSensor, {}, model, no_cluster, oracle);
    EXPECT_EQ(oracle, (std::vector<std::uint8_t>{0, 1, 1, 0, 0}));
}

TEST(OcclusionScene, TheExcludedClusterNeverHides) {
    const Points world = wall(2.0f, 0.01f);
    const std::vector<Indices> clusters{all_of(world)};
    Points model(3, 2);
    model.col(0) = Eigen::Vector3f(3.0f, 0.1f, 1.6f);
    model.col(1) = Eigen::Vector3f(2.5f, -0.3f, 1.2f);
    const OcclusionScene scene(world, clusters, kSensor);
    EXPECT_EQ(visible(scene, model, no_cluster), (std::vector<std::uint8_t>{0, 0}));
    EXPECT_EQ(visible(scene, model, 0), (std::vector<std::uint8_t>{1, 1}));
    std::vector<std::uint8_t> oracle(2);
    visible_brute_force(world, clusters, kSensor, {}, model, 0, oracle);
    EXPECT_EQ(oracle, (std::vector<std::uint8_t>{1, 1}));
}

TEST(OcclusionScene, ClustersSharingAMaskBitStillHide) {
    // 40 clusters: one vertical strip of the wall each (the masks have 31 cluster bits, so
    // clusters 5 and 36 share one). Excluding 5 must still let 36 hide what is behind it.
    const Points world = wall(2.0f, 0.01f);
    std::vector<Indices> clusters(40);
    for (Eigen::Index i = 0; i < world.cols(); ++i) {
        const int strip = std::min(39, static_cast<int>((world(1, i) + 1.0f) / 0.05f));
        clusters[static_cast<std::size_t>(strip)].push_back(static_cast<std::uint32_t>(i));
    }
    // Behind the middles of strips 5 and 36 (y = -0.725 and 0.825 on the wall).
    Points model(3, 2);
    model.col(0) = Eigen::Vector3f(3.0f, -0.725f * 1.5f, 1.6f);
    model.col(1) = Eigen::Vector3f(3.0f, 0.825f * 1.5f, 1.6f);
    const OcclusionScene scene(world, clusters, kSensor);
    EXPECT_EQ(scene.cluster_count(), 40u);
    EXPECT_EQ(visible(scene, model, 5), (std::vector<std::uint8_t>{1, 0}));
    EXPECT_EQ(visible(scene, model, 36), (std::vector<std::uint8_t>{0, 1}));
    EXPECT_EQ(visible(scene, model, 7), (std::vector<std::uint8_t>{0, 0}));
}

TEST(OcclusionScene, SeveralExcludedClustersAllStopHiding) {
    // Two walls one behind the other, each its own cluster (of 40 strips for the near one, so
    // that excluded bits are shared), and a model point behind both: it shows only when both are
    // left out, as a candidate of two clusters verified together leaves both.
    const Points near_wall = wall(2.0f, 0.01f), far_wall = wall(2.5f, 0.01f);
    Points world(3, near_wall.cols() + far_wall.cols());
    world << near_wall, far_wall;
    std::vector<Indices> clusters(41);
    for (Eigen::Index i = 0; i < near_wall.cols(); ++i) {
        const int strip = std::min(39, static_cast<int>((world(1, i) + 1.0f) / 0.05f));
        clusters[static_cast<std::size_t>(strip)].push_back(static_cast<std::uint32_t>(i));
    }
    for (Eigen::Index i = near_wall.cols(); i < world.cols(); ++i) clusters[40].push_back(static_cast<std::uint32_t>(i));
    Points model(3, 2);
    model.col(0) = Eigen::Vector3f(3.0f, -0.725f * 1.5f, 1.6f);  // behind strip 5 and the far wall
    model.col(1) = Eigen::Vector3f(3.0f, 0.825f * 1.5f, 1.6f);   // behind strip 36 (sharing 5's bit) and the far wall
    const OcclusionScene scene(world, clusters, kSensor);
    const auto seen = [&](std::vector<std::uint32_t> excluded) {
        std::vector<std::uint8_t> out(2, 7), oracle(2, 7);
        scene.visible(model, excluded, out);
        visible_brute_force(world, clusters, kSensor, {}, model, excluded, oracle);
        EXPECT_EQ(out, oracle);
        return out;
    };
    EXPECT_EQ(seen({5}), (std::vector<std::uint8_t>{0, 0}));
    EXPECT_EQ(seen({40}), (std::vector<std::uint8_t>{0, 0}));
    EXPECT_EQ(seen({5, 40}), (std::vector<std::uint8_t>{1, 0}));
    EXPECT_EQ(seen({40, 36}), (std::vector<std::uint8_t>{0, 1}));
    EXPECT_EQ(seen({}), visible(scene, model, no_cluster));
    std::vector<std::uint8_t> out(2);
    EXPECT_THROW(scene.visible(model, std::vector<std::uint32_t>{5, 41}, out), std::invalid_argument);
}

// A generated scene: pan-tilt rays from kSensor against axis-aligned boxes.
struct Box {
    Eigen::Vector3f min, max;
};

std::optional<float> hit(const Box& box, const Eigen::Vector3f& dir) {
    float near = 0.0f, far = std::numeric_limits<float>::infinity();
    for (int a = 0; a < 3; ++a) {
        float t0 = (box.min[a] - kSensor[a]) / dir[a], t1 = (box.max[a] - kSensor[a]) / dir[a];
        if (t0 > t1) std::swap(t0, t1);
        near = std::max(near, t0);
        far = std::min(far, t1);
    }
    if (near > far || near <= 0.1f) return std::nullopt;
    return near;
}

/// First hits (range-jittered by a fixed pattern of +-5 mm) and the index of the box hit.
void scan(const std::vector<Box>& boxes, double step_deg, Points& points, std::vector<int>& box_of_point) {
    std::vector<Eigen::Vector3f> hits;
    box_of_point.clear();
    constexpr double degree = std::numbers::pi / 180.0;
    int ray = 0;
    for (double tilt = -50.0; tilt <= 20.0; tilt += step_deg)
        for (double pan = -50.0; pan <= 50.0; pan += step_deg, ++ray) {
            const Eigen::Vector3f dir = Eigen::Vector3d(std::cos(tilt * degree) * std::cos(pan * degree),
                                                        std::cos(tilt * degree) * std::sin(pan * degree), std::sin(tilt * degree))
                                            .cast<float>();
            float best = std::numeric_limits<float>::infinity();
            int which = -1;
            for (std::size_t b = 0; b < boxes.size(); ++b)
                if (const auto t = hit(boxes[b], dir); t && *t < best) {
                    best = *t;
                    which = static_cast<int>(b);
                }
            if (which < 0) continue;
            hits.push_back(kSensor + (best + 0.005f * static_cast<float>(ray % 3 - 1)) * dir);
            box_of_point.push_back(which);
        }
    points.resize(3, static_cast<Eigen::Index>(hits.size()));
    for (std::size_t i = 0; i < hits.size(); ++i) points.col(static_cast<Eigen::Index>(i)) = hits[i];
}

struct GeneratedScene : ::testing::Test {
    // Floor, back wall, a crate, and an object standing partly behind the crate.
    std::vector<Box> boxes{{{-1, -4, -0.05f}, {6, 4, 0}},
                           {{5, -4, 0}, {5.1f, 4, 2.6f}},
                           {{1.8f, -0.6f, 0}, {2.0f, 0.0f, 0.8f}},
                           {{2.6f, -0.7f, 0}, {3.0f, 0.5f, 1.0f}}};
    Points world, model;
    std::vector<int> box_of_world, box_of_model;
    std::vector<Indices> clusters{{}, {}};  // the crate, the object
    // Ground truth for the model: hidden when the full scene's first hit along its ray is not the object.
    std::vector<std::uint8_t> truly_visible;

    void SetUp() override {
        scan(boxes, 0.4, world, box_of_world);
        for (std::size_t i = 0; i < box_of_world.size(); ++i)
            if (box_of_world[i] >= 2) clusters[static_cast<std::size_t>(box_of_world[i] - 2)].push_back(static_cast<std::uint32_t>(i));
        // The model: the object scanned alone, more finely.
        scan({boxes[3]}, 0.15, model, box_of_model);
        for (Eigen::Index i = 0; i < model.cols(); ++i) {
            const Eigen::Vector3f dir = (model.col(i) - kSensor).normalized();
            const float range = (model.col(i) - kSensor).norm();
            bool blocked = false;
            for (std::size_t b = 0; b < 3; ++b)
                if (const auto t = hit(boxes[b], dir); t && *t < range - 0.03f) blocked = true;
            truly_visible.push_back(blocked ? 0 : 1);
        }
    }
};

TEST_F(GeneratedScene, AgreesWithTheBruteForceConeOnMoreThan99Percent) {
    ASSERT_GT(world.cols(), 20000);
    ASSERT_GT(model.cols(), 10000);
    const OcclusionScene scene(world, clusters, kSensor);
    const std::vector<std::uint8_t> fast = visible(scene, model, 1);
    std::vector<std::uint8_t> oracle(fast.size());
    visible_brute_force(world, clusters, kSensor, {}, model, 1, oracle);
    std::size_t agree = 0, hidden = 0, correct = 0;
    for (std::size_t i = 0; i < fast.size(); ++i) {
        agree += fast[i] == oracle[i];
        hidden += fast[i] == 0;
        correct += fast[i] == truly_visible[i];
    }
    const double rate = static_cast<double>(agree) / static_cast<double>(fast.size());
    std::printf("agreement with the cone oracle: %zu of %zu (%.3f %%), hidden %zu, matches ray-cast truth %.3f %%\n",
                agree, fast.size(), 100.0 * rate, hidden, 100.0 * static_cast<double>(correct) / static_cast<double>(fast.size()));
    EXPECT_GT(rate, 0.99);
    // The crate really hides part of the object, and the result mostly matches the exact geometry.
    EXPECT_GT(hidden, fast.size() / 10);
    EXPECT_GT(static_cast<double>(correct) / static_cast<double>(fast.size()), 0.97);
}

TEST_F(GeneratedScene, WithoutExcludingTheClusterTheModelHidesBehindItself) {
    // The paper's reason to remove C from W: noisy own points in front of the model hide it.
    const OcclusionScene scene(world, clusters, kSensor);
    const std::vector<std::uint8_t> excluded = visible(scene, model, 1), kept = visible(scene, model, no_cluster);
    std::size_t visible_excluded = 0, visible_kept = 0;
    for (std::size_t i = 0; i < excluded.size(); ++i) {
        visible_excluded += excluded[i];
        visible_kept += kept[i];
        EXPECT_LE(kept[i], excluded[i]);  // removing occluders never hides a point
    }
    EXPECT_LT(visible_kept, visible_excluded);
}

TEST_F(GeneratedScene, SameMaskOnOneAndTwoThreads) {
    std::vector<std::uint8_t> one, two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        const OcclusionScene scene(world, clusters, kSensor);
        one = visible(scene, model, 1);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        const OcclusionScene scene(world, clusters, kSensor);
        two = visible(scene, model, 1);
    }
    EXPECT_EQ(one, two);
}

TEST(OcclusionScene, RejectsBadInput) {
    const Points world = wall(2.0f, 0.1f);
    const std::vector<Indices> out_of_range{{0, 9999}}, twice{{0, 1}, {1}}, none;
    EXPECT_THROW(OcclusionScene(world, out_of_range, kSensor), std::invalid_argument);
    EXPECT_THROW(OcclusionScene(world, twice, kSensor), std::invalid_argument);
    EXPECT_THROW(OcclusionScene(world, none, Eigen::Vector3f(kNaN, 0, 0)), std::invalid_argument);
    EXPECT_THROW(OcclusionScene(world, none, kSensor, {.cone_half_angle_deg = 0}), std::invalid_argument);
    EXPECT_THROW(OcclusionScene(world, none, kSensor, {.min_gap = -1}), std::invalid_argument);
    const OcclusionScene scene(world, none, kSensor);
    Points model(3, 2);
    model.setZero();
    std::vector<std::uint8_t> wrong(1), right(2);
    EXPECT_THROW(scene.visible(model, no_cluster, wrong), std::invalid_argument);
    EXPECT_THROW(scene.visible(model, 0, right), std::invalid_argument);
    // An empty world hides nothing; an empty model is fine.
    const OcclusionScene empty(Points(3, 0), none, kSensor);
    model.col(0) = Eigen::Vector3f(3, 0, 1);
    model.col(1) = Eigen::Vector3f(1, 1, 1);
    empty.visible(model, no_cluster, right);
    EXPECT_EQ(right, (std::vector<std::uint8_t>{1, 1}));
    empty.visible(Points(3, 0), no_cluster, {});
}

// Embree aborts on a ray from beyond ~1.8e18 m: such a viewpoint must be an error, not a crash.
TEST(OcclusionScene, FarCoordinatesAreRefusedBeforeEmbreeSeesThem) {
    const Points world = wall(2.0f, 0.1f);
    const std::vector<Indices> none;
    Points model(3, 3);
    model.col(0) = Eigen::Vector3f(3, 0, 1.5f);
    model.col(1) = Eigen::Vector3f(2e18f, 0, 0);
    model.col(2) = Eigen::Vector3f(0, -3e38f, 0);
    std::vector<std::uint8_t> out(3, 7);
    for (const Eigen::Vector3f& far : {Eigen::Vector3f(2e18f, 0, 1.5f), Eigen::Vector3f(0, 0, -2e6f)}) {
        EXPECT_THROW(
            {
                const OcclusionScene scene(world, none, far);
                scene.visible(model, no_cluster, out);
            },
            std::invalid_argument);
        EXPECT_THROW(visible_brute_force(world, none, far, {}, model, no_cluster, out), std::invalid_argument);
    }
    Points far_world = world;
    far_world.col(5) = Eigen::Vector3f(0, 2e18f, 0);
    EXPECT_THROW(OcclusionScene(far_world, none, kSensor), std::invalid_argument);
    EXPECT_THROW(visible_brute_force(far_world, none, kSensor, {}, model, no_cluster, out), std::invalid_argument);
    // Model points beyond the bound count as invalid, like NaN ones: not visible, never traced.
    const OcclusionScene scene(world, none, Eigen::Vector3f(0, 0, max_occlusion_coordinate));
    scene.visible(model, no_cluster, out);
    EXPECT_EQ(out[1], 0);
    EXPECT_EQ(out[2], 0);
    std::vector<std::uint8_t> exact(3, 7);
    visible_brute_force(world, none, kSensor, {}, model, no_cluster, exact);
    EXPECT_EQ(exact, (std::vector<std::uint8_t>{0, 0, 0}));
}

}  // namespace
}  // namespace vpod
