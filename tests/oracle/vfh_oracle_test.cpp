// vpod's normals and VFH against PCL 1.13 (pcl::NormalEstimation, pcl::VFHEstimation) on PCL's
// real test clouds and on generated clusters:
//  - same points and normals: every VFH bin within 1e-3 of PCL's, over the option grid
//    {computed, given centroid} x {normalize_distances} x {size component};
//  - each side estimating its own normals (same k or radius): VFH L1 difference below 1 % of the
//    histogram's mass;
//  - normals: same valid set, angle and curvature deviations (maxima printed).
#include "vpod/io/cloud_io.hpp"
#include "vpod/kernels/normals.hpp"
#include "vpod/kernels/vfh.hpp"

#include "pcl_test_clouds.hpp"

#include <pcl/features/normal_3d.h>
#include <pcl/features/vfh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

namespace vpod {
namespace {


/// One input cluster; normals either come with it (file or generated) or are estimated.
struct Sample {
    std::string name;
    Points points;
    Eigen::Matrix3Xf normals;  // empty: estimate with `normal_params`
    NormalParams normal_params;
    Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();
};

NormalParams by_k(std::size_t k, const Eigen::Vector3f& viewpoint) {
    return {k, 0.0f, viewpoint};
}
NormalParams by_radius(float radius, const Eigen::Vector3f& viewpoint) {
    return {0, radius, viewpoint};
}

/// A noisy partial box (three faces) and a noisy half cylinder with analytic normals.
Sample generated_box(std::mt19937& random) {
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::normal_distribution<float> noise(0.0f, 0.002f);
    const int count = 6000;
    Sample sample{
        "generated_box", Points(3, count), Eigen::Matrix3Xf(3, count), {}, Eigen::Vector3f(0, 0, 0)};
    const Eigen::Vector3f size(0.3f, 0.2f, 0.4f), corner(1.0f, -0.2f, 0.5f);
    for (int i = 0; i < count; ++i) {
        const int face = i % 3;
        Eigen::Vector3f local(unit(random), unit(random), unit(random));
        local[face] = 0.0f;
        Eigen::Vector3f normal = Eigen::Vector3f::Zero();
        normal[face] = -1.0f;
        sample.points.col(i) = corner + local.cwiseProduct(size) + normal * noise(random);
        sample.normals.col(i) = normal;
    }
    return sample;
}

Sample generated_cylinder(std::mt19937& random) {
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    const int count = 20000;
    Sample sample{"generated_cylinder",
                  Points(3, count),
                  Eigen::Matrix3Xf(3, count),
                  {},
                  Eigen::Vector3f(0.2f, 0.1f, 1.5f)};
    for (int i = 0; i < count; ++i) {
        const float angle = 3.14159f * unit(random);
        const Eigen::Vector3f radial(std::cos(angle), -std::sin(angle), 0.0f);
        sample.points.col(i) = Eigen::Vector3f(-0.5f, 1.0f, 0.3f) + 0.08f * radial +
                               Eigen::Vector3f(0.0f, 0.0f, 0.25f * unit(random));
        sample.normals.col(i) = radial;
    }
    return sample;
}

/// cturtle split into its octants around the mean: eight partial views of one scene.
std::vector<Sample> cturtle_octants() {
    const Points points = test::finite_columns(test::pcl_test_cloud("cturtle").points);
    const Eigen::Vector3f mean = points.rowwise().mean();
    std::vector<Indices> parts(8);
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const Eigen::Vector3f p = points.col(i);
        const int octant = (p.x() > mean.x()) + 2 * (p.y() > mean.y()) + 4 * (p.z() > mean.z());
        parts[static_cast<std::size_t>(octant)].push_back(static_cast<std::uint32_t>(i));
    }
    std::vector<Sample> samples;
    for (std::size_t octant = 0; octant < 8; ++octant) {
        if (parts[octant].size() < 100) continue;
        samples.push_back({"cturtle_octant" + std::to_string(octant),
                           select_points(points, parts[octant]),
                           {},
                           by_radius(0.03f, Eigen::Vector3f::Zero()),
                           Eigen::Vector3f::Zero()});
    }
    return samples;
}

std::vector<Sample> real_samples() {
    std::vector<Sample> samples;
    samples.push_back({"milk",
                       test::finite_columns(test::pcl_test_cloud("milk").points),
                       {},
                       by_radius(0.03f, Eigen::Vector3f::Zero()),
                       Eigen::Vector3f::Zero()});
    // car6 is a sparse outdoor scan tens of metres from its origin.
    const Points car = test::finite_columns(test::pcl_test_cloud("car6").points);
    const Eigen::Vector3f car_viewpoint = car.rowwise().mean() + Eigen::Vector3f(5.0f, -8.0f, 2.0f);
    samples.push_back({"car6", car, {}, by_k(10, car_viewpoint), car_viewpoint});
    const PointCloud bunny = test::pcl_test_cloud("bun0");
    samples.push_back({"bun0_file_normals", bunny.points, bunny.normals, {}, Eigen::Vector3f(0, 0, 1)});
    samples.push_back(
        {"bun0", bunny.points, {}, by_k(10, Eigen::Vector3f(0, 0, 1)), Eigen::Vector3f(0, 0, 1)});
    // octants: eight points; their normals point away from the origin.
    const Points octants = test::pcl_test_cloud("octants").points;
    samples.push_back({"octants", octants, octants.colwise().normalized(), {}, Eigen::Vector3f(1, 2, 3)});
    for (Sample& octant : cturtle_octants()) samples.push_back(std::move(octant));
    return samples;
}

/// Random points with random unit normals: every f1 bin and many bin edges get hit.
Sample generated_random(std::mt19937& random) {
    std::normal_distribution<float> gaussian(0.0f, 1.0f);
    const int count = 100000;
    Sample sample{
        "generated_random", Points(3, count), Eigen::Matrix3Xf(3, count), {}, Eigen::Vector3f(3, -1, 2)};
    for (int i = 0; i < count; ++i) {
        sample.points.col(i) = 0.2f * Eigen::Vector3f(gaussian(random), gaussian(random), gaussian(random));
        sample.normals.col(i) =
            Eigen::Vector3f(gaussian(random), gaussian(random), gaussian(random)).normalized();
    }
    return sample;
}

std::vector<Sample> generated_samples() {
    std::mt19937 random(2024);
    std::vector<Sample> samples;
    samples.push_back(generated_random(random));
    samples.push_back(generated_box(random));
    samples.push_back(generated_cylinder(random));
    Sample box_estimated = generated_box(random);
    box_estimated.name = "generated_box_estimated";
    box_estimated.normals.resize(3, 0);
    box_estimated.normal_params = by_radius(0.02f, Eigen::Vector3f::Zero());
    samples.push_back(std::move(box_estimated));
    return samples;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const Points& points) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    cloud->resize(static_cast<std::size_t>(points.cols()));
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        (*cloud)[static_cast<std::size_t>(i)] = pcl::PointXYZ(points(0, i), points(1, i), points(2, i));
    cloud->width = static_cast<std::uint32_t>(points.cols());
    cloud->height = 1;
    cloud->is_dense = !points.hasNaN();
    return cloud;
}

pcl::PointCloud<pcl::Normal>::Ptr to_pcl_normals(const Eigen::Matrix3Xf& normals) {
    pcl::PointCloud<pcl::Normal>::Ptr cloud(new pcl::PointCloud<pcl::Normal>);
    cloud->resize(static_cast<std::size_t>(normals.cols()));
    for (Eigen::Index i = 0; i < normals.cols(); ++i)
        (*cloud)[static_cast<std::size_t>(i)] = pcl::Normal(normals(0, i), normals(1, i), normals(2, i));
    cloud->width = static_cast<std::uint32_t>(normals.cols());
    cloud->height = 1;
    return cloud;
}

pcl::PointCloud<pcl::Normal>::Ptr pcl_normals(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
                                              const NormalParams& params) {
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimation;
    estimation.setInputCloud(cloud);
    estimation.setSearchMethod(
        pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>(false)));
    if (params.k > 0)
        estimation.setKSearch(static_cast<int>(params.k));
    else
        estimation.setRadiusSearch(static_cast<double>(params.radius));  // the same float radius
    estimation.setViewPoint(params.viewpoint.x(), params.viewpoint.y(), params.viewpoint.z());
    pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
    estimation.compute(*normals);
    return normals;
}

VfhHistogram pcl_vfh(const Points& points, const Eigen::Matrix3Xf& normals, const VfhParams& params) {
    pcl::VFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308> estimation;
    estimation.setInputCloud(to_pcl(points));
    estimation.setInputNormals(to_pcl_normals(normals));
    estimation.setViewPoint(params.viewpoint.x(), params.viewpoint.y(), params.viewpoint.z());
    estimation.setNormalizeBins(params.normalize_bins);
    estimation.setNormalizeDistance(params.normalize_distances);
    estimation.setFillSizeComponent(params.fill_size_component);
    if (params.centroid) {
        estimation.setUseGivenCentroid(true);
        estimation.setCentroidToUse(*params.centroid);
    }
    if (params.centroid_normal) {
        estimation.setUseGivenNormal(true);
        estimation.setNormalToUse(*params.centroid_normal);
    }
    pcl::PointCloud<pcl::VFHSignature308> output;
    estimation.compute(output);
    EXPECT_EQ(output.size(), 1u);
    VfhHistogram histogram{};
    if (output.size() == 1)
        std::copy(std::begin(output[0].histogram), std::end(output[0].histogram), histogram.begin());
    return histogram;
}

/// Our normals and the columns where they are valid.
struct Estimated {
    Points points;
    Eigen::Matrix3Xf normals;
};

Estimated keep_valid(const Points& points, const Eigen::Matrix3Xf& normals,
                     const std::vector<std::uint8_t>& valid) {
    Indices kept;
    for (std::size_t i = 0; i < valid.size(); ++i)
        if (valid[i]) kept.push_back(static_cast<std::uint32_t>(i));
    return {select_points(points, kept), select_points(normals, kept)};
}

std::vector<VfhParams> option_grid(const Sample& sample, const Points& points) {
    std::vector<VfhParams> grid;
    const Eigen::Vector3f mean = points.rowwise().mean();
    const Eigen::Vector3f extent = points.rowwise().maxCoeff() - points.rowwise().minCoeff();
    for (int given = 0; given < 3; ++given)
        for (bool normalize_distances : {false, true})
            for (bool size : {false, true}) {
                VfhParams params;
                params.viewpoint = sample.viewpoint;
                params.normalize_distances = normalize_distances;
                params.fill_size_component = size;
                // The exact mean given explicitly differs from the computed one (w = 0 vs 1).
                if (given == 1) params.centroid = mean;
                if (given == 2)
                    params.centroid = mean + 0.1f * extent.cwiseProduct(Eigen::Vector3f(1, -0.5f, 0.3f));
                grid.push_back(params);
            }
    VfhParams raw;
    raw.viewpoint = sample.viewpoint;
    raw.normalize_bins = false;
    raw.fill_size_component = true;
    grid.push_back(raw);
    VfhParams given_normal;
    given_normal.viewpoint = sample.viewpoint;
    given_normal.centroid_normal = Eigen::Vector3f(0.3f, -0.5f, 0.8f).normalized();
    grid.push_back(given_normal);
    return grid;
}

float max_bin_difference(const VfhHistogram& a, const VfhHistogram& b) {
    float worst = 0.0f;
    for (std::size_t i = 0; i < kVfhBins; ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
    return worst;
}

Estimated inputs_of(const Sample& sample) {
    if (sample.normals.cols() != 0) return {sample.points, sample.normals};
    const SurfaceNormals normals = estimate_normals(sample.points, sample.normal_params);
    return keep_valid(sample.points, normals.normals, normals.valid);
}

void check_same_inputs(const std::vector<Sample>& samples) {
    float worst = 0.0f;
    int compared = 0;
    for (const Sample& sample : samples) {
        const Estimated input = inputs_of(sample);
        for (const VfhParams& params : option_grid(sample, input.points)) {
            const VfhHistogram ours = compute_vfh(input.points, input.normals, params);
            const VfhHistogram theirs = pcl_vfh(input.points, input.normals, params);
            const float difference = max_bin_difference(ours, theirs);
            worst = std::max(worst, difference);
            ++compared;
            EXPECT_LE(difference, 1e-3f)
                << sample.name << " centroid " << (params.centroid ? "given" : "computed")
                << " normalize_distances " << params.normalize_distances << " size "
                << params.fill_size_component << " normalize_bins " << params.normalize_bins;
        }
    }
    std::cout << "[ figures  ] VFH on the same points and normals: " << compared
              << " histograms, max bin difference " << worst << "\n";
    ::testing::Test::RecordProperty("max_bin_difference", std::to_string(worst));
}

TEST(VfhOracle, SameInputsRealClouds) {
    check_same_inputs(real_samples());
}

TEST(VfhOracle, SameInputsGeneratedClusters) {
    check_same_inputs(generated_samples());
}

/// Each side estimates normals (same neighbourhood), then its own VFH from its valid normals.
TEST(VfhOracle, OwnNormalsL1BelowOnePercent) {
    std::vector<Sample> samples = real_samples();
    std::vector<Sample> generated = generated_samples();
    samples.push_back(generated.back());
    double worst = 0.0;
    for (const Sample& sample : samples) {
        if (sample.normals.cols() != 0) continue;
        const SurfaceNormals ours = estimate_normals(sample.points, sample.normal_params);
        const Estimated our_input = keep_valid(sample.points, ours.normals, ours.valid);
        const auto theirs = pcl_normals(to_pcl(sample.points), sample.normal_params);
        Indices pcl_valid;
        for (std::size_t i = 0; i < theirs->size(); ++i)
            if (std::isfinite((*theirs)[i].normal_x)) pcl_valid.push_back(static_cast<std::uint32_t>(i));
        Eigen::Matrix3Xf pcl_normal_matrix(3, theirs->size());
        for (std::size_t i = 0; i < theirs->size(); ++i)
            pcl_normal_matrix.col(static_cast<Eigen::Index>(i)) = (*theirs)[i].getNormalVector3fMap();
        const Points pcl_points = select_points(sample.points, pcl_valid);
        const Eigen::Matrix3Xf pcl_normals_valid = select_points(pcl_normal_matrix, pcl_valid);

        for (bool size : {false, true}) {
            VfhParams params;
            params.viewpoint = sample.viewpoint;
            params.fill_size_component = size;
            const VfhHistogram mine = compute_vfh(our_input.points, our_input.normals, params);
            const VfhHistogram reference = pcl_vfh(pcl_points, pcl_normals_valid, params);
            double l1 = 0.0, mass = 0.0;
            for (std::size_t i = 0; i < kVfhBins; ++i) {
                l1 += std::abs(double(mine[i]) - double(reference[i]));
                mass += reference[i];
            }
            worst = std::max(worst, l1 / mass);
            EXPECT_LT(l1 / mass, 0.01) << sample.name << " size " << size;
        }
    }
    std::cout << "[ figures  ] VFH with each side's own normals: max L1 / mass " << worst << "\n";
    ::testing::Test::RecordProperty("max_relative_l1", std::to_string(worst));
}

/// For k-search: whether the k-th and (k+1)-th nearest distances tie, so that which neighbour
/// is kept depends on the tree's traversal and the two libraries may use different sets.
std::vector<std::uint8_t> boundary_ties(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, std::size_t k) {
    std::vector<std::uint8_t> ties(cloud->size(), 0);
    pcl::search::KdTree<pcl::PointXYZ> tree;
    tree.setInputCloud(cloud);
    pcl::Indices found;
    std::vector<float> distances;
    for (std::size_t i = 0; i < cloud->size(); ++i) {
        if (tree.nearestKSearch((*cloud)[i], static_cast<int>(k + 1), found, distances) > static_cast<int>(k))
            ties[i] = distances[k - 1] == distances[k];
    }
    return ties;
}

/// Normals against pcl::NormalEstimation: same valid set, direction and curvature.
TEST(NormalsOracle, AgreesWithPclNormalEstimation) {
    std::vector<Sample> samples = real_samples();
    Sample office{
        "office1", test::finite_columns(test::pcl_test_cloud("office1").points), {}, by_k(10, Eigen::Vector3f::Zero()), {}};
    samples.push_back(office);
    office.name = "office1_radius";
    office.normal_params = by_radius(0.03f, Eigen::Vector3f::Zero());
    samples.push_back(office);
    samples.push_back(generated_samples().back());

    for (const Sample& sample : samples) {
        if (sample.normals.cols() != 0) continue;
        const SurfaceNormals ours = estimate_normals(sample.points, sample.normal_params);
        const auto cloud = to_pcl(sample.points);
        const auto theirs = pcl_normals(cloud, sample.normal_params);
        ASSERT_EQ(theirs->size(), ours.size());
        const bool k_search = sample.normal_params.k > 0;
        const std::vector<std::uint8_t> ties = k_search ? boundary_ties(cloud, sample.normal_params.k)
                                                        : std::vector<std::uint8_t>(ours.size(), 0);
        double worst_angle = 0.0, worst_curvature = 0.0, worst_tied_angle = 0.0;
        std::size_t valid = 0, identical = 0, beyond_1e3 = 0, tied = 0;
        for (std::size_t i = 0; i < ours.size(); ++i) {
            const pcl::Normal& reference = (*theirs)[i];
            const bool pcl_valid = std::isfinite(reference.normal_x);
            if (!ties[i]) {
                ASSERT_EQ(ours.valid[i] == 1, pcl_valid) << sample.name << " point " << i;
            }
            if (!pcl_valid || !ours.valid[i]) continue;
            const Eigen::Vector3d mine = ours.normals.col(static_cast<Eigen::Index>(i)).cast<double>();
            const Eigen::Vector3d expected = reference.getNormalVector3fMap().cast<double>();
            const double angle = std::atan2(mine.cross(expected).norm(), mine.dot(expected));
            if (ties[i]) {
                ++tied;
                worst_tied_angle = std::max(worst_tied_angle, angle);
                continue;
            }
            ++valid;
            identical += ours.normals.col(static_cast<Eigen::Index>(i)) == reference.getNormalVector3fMap() &&
                         ours.curvature[i] == reference.curvature;
            worst_angle = std::max(worst_angle, angle);
            beyond_1e3 += angle > 1e-3;
            worst_curvature =
                std::max(worst_curvature, std::abs(double(ours.curvature[i]) - reference.curvature));
        }
        std::cout << "[ figures  ] normals " << sample.name << (k_search ? " k " : " radius ")
                  << (k_search ? double(sample.normal_params.k) : double(sample.normal_params.radius)) << ": "
                  << valid << " compared of " << ours.size() << ", " << identical
                  << " bit-identical, max angle " << worst_angle << " rad, " << beyond_1e3
                  << " beyond 1e-3 rad, max curvature difference " << worst_curvature << "; " << tied
                  << " with a tie at the k-th neighbour (max angle " << worst_tied_angle << ")\n";
        // Without boundary ties the neighbour sets match; only their order (radius search, tree
        // traversal) or ties inside the list (k) can differ, moving the covariance in its last
        // bits, which nearly isotropic neighbourhoods amplify.
        EXPECT_LE(double(beyond_1e3), 1e-3 * double(valid)) << sample.name;
        EXPECT_LE(worst_curvature, 1e-4) << sample.name;
        if (k_search) EXPECT_GE(double(identical), 0.99 * double(valid)) << sample.name;
    }
}

}  // namespace
}  // namespace vpod
