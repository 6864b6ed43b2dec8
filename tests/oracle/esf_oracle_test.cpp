// vpod's ESF against PCL 1.13's pcl::ESFEstimation. PCL draws its triples from rand() seeded
// by the clock, so the two can only agree in distribution: on PCL's real test clouds and a
// generated box, vpod and PCL must be as close as two of vpod's own seeds are (their sampling
// noise), every one of the ten blocks must hold the same mass, and each cloud's pair must be
// closer than any two different clouds.
#include "vpod/io/cloud_io.hpp"
#include "vpod/kernels/esf.hpp"
#include "vpod/kernels/histogram_search.hpp"

#include "../support/box_surface.hpp"
#include "pcl_test_clouds.hpp"

#include <pcl/features/esf.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <gtest/gtest.h>

#include <iostream>
#include <numeric>
#include <string>
#include <vector>

namespace vpod {
namespace {


struct Sample {
    std::string name;
    Points points;
};

std::vector<Sample> samples() {
    std::vector<Sample> out;
    for (const char* stem : {"milk", "bun0", "car6", "cturtle"})
        out.push_back({stem, test::finite_pcl_test_cloud(stem)});
    out.push_back({"box", test::box_surface({0, 0, 0}, {0.4f, 0.5f, 0.8f})});
    return out;
}

EsfHistogram pcl_esf(const Points& points) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    for (Eigen::Index i = 0; i < points.cols(); ++i)
        cloud->push_back(pcl::PointXYZ(points(0, i), points(1, i), points(2, i)));
    pcl::ESFEstimation<pcl::PointXYZ, pcl::ESFSignature640> estimation;
    estimation.setInputCloud(cloud);
    pcl::PointCloud<pcl::ESFSignature640> signature;
    estimation.compute(signature);
    EsfHistogram h;
    std::copy(std::begin(signature[0].histogram), std::end(signature[0].histogram), h.begin());
    return h;
}

float block_mass(const EsfHistogram& h, std::size_t block) {
    return std::accumulate(h.begin() + static_cast<std::ptrdiff_t>(block * 64),
                           h.begin() + static_cast<std::ptrdiff_t>((block + 1) * 64), 0.0f);
}

TEST(EsfOracle, AgreesWithPclInDistribution) {
    const std::vector<Sample> clouds = samples();
    std::vector<EsfHistogram> ours, theirs;
    EsfParams second_seed;
    second_seed.seed = 987654321;
    for (const Sample& s : clouds) {
        SCOPED_TRACE(s.name);
        ours.push_back(*compute_esf(s.points));
        theirs.push_back(pcl_esf(s.points));
        const float noise = chi_squared_distance(ours.back(), *compute_esf(s.points, second_seed));
        const float to_pcl = chi_squared_distance(ours.back(), theirs.back());
        std::cout << s.name << " (" << s.points.cols() << " points): chi-squared to PCL " << to_pcl
                  << ", between two vpod seeds " << noise << '\n';
        EXPECT_LT(to_pcl, 3 * noise + 0.005f);
        for (std::size_t block = 0; block < 10; ++block)
            EXPECT_NEAR(block_mass(ours.back(), block), block_mass(theirs.back(), block), 0.02f) << "block " << block;
    }
    for (std::size_t a = 0; a < clouds.size(); ++a)
        for (std::size_t b = 0; b < clouds.size(); ++b)
            if (a != b)
                EXPECT_LT(chi_squared_distance(ours[a], theirs[a]), chi_squared_distance(ours[a], theirs[b]))
                    << clouds[a].name << " is nearer PCL's " << clouds[b].name << " than PCL's own";
}

}  // namespace
}  // namespace vpod
