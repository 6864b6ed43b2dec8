#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "../support/cloud_checks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <unistd.h>
#include <vector>

namespace vpod {
namespace {

const std::filesystem::path kName = "scan.xyz";

using test::bytes_of;

CloudFile parse(const std::string& text) { return parse_xyz(bytes_of(text), kName); }

float extra_value(const PointCloud& cloud, std::size_t extra, std::size_t point) {
    float value = 0;
    std::memcpy(&value, cloud.extra_fields[extra].values.data() + point * sizeof value, sizeof value);
    return value;
}

std::vector<std::string> field_names(const CloudFile& file) {
    std::vector<std::string> names;
    for (const FieldInfo& field : file.fields) names.push_back(field.name);
    return names;
}

TEST(XyzRoundTrip, KeepsCoordinatesExactlyAndDropsInvalidPoints) {
    PointCloud cloud = PointCloud::unorganized(5);
    cloud.points.col(0) = Eigen::Vector3f(0.1f, -1e-30f, 3.4e38f);
    cloud.points.col(1) = Eigen::Vector3f(1.f / 3.f, 2.f, 3.f);
    cloud.points.col(2) = Eigen::Vector3f(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f);
    cloud.points.col(3) = Eigen::Vector3f(123456.789f, -0.f, 7e-45f);
    cloud.points.col(4) = Eigen::Vector3f(5.f, 6.f, 7.f);
    cloud.intensity = {1, 2, 3, 4, 5};
    const std::string text = encode_cloud(cloud, CloudFormat::Xyz);
    EXPECT_EQ(text.find("nan"), std::string::npos);
    EXPECT_EQ(text.substr(0, text.find('\n')), "0.1 -1e-30 3.4e+38");
    const CloudFile read = parse(text);
    EXPECT_EQ(read.format, CloudFormat::Xyz);
    ASSERT_EQ(read.cloud.size(), 4u);
    EXPECT_EQ(read.cloud.width, 4u);
    EXPECT_EQ(read.cloud.height, 1u);
    Eigen::Index kept = 0;
    for (Eigen::Index i = 0; i < cloud.points.cols(); ++i) {
        if (cloud.points.col(i).hasNaN()) continue;
        for (Eigen::Index axis = 0; axis < 3; ++axis)
            EXPECT_EQ(std::signbit(cloud.points(axis, i)), std::signbit(read.cloud.points(axis, kept)));
        EXPECT_EQ(cloud.points.col(i), read.cloud.points.col(kept++));
    }
    EXPECT_FALSE(read.cloud.has_intensity());
}

TEST(XyzRoundTrip, GoesThroughAFile) {
    const std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("vpod_xyz_test_" + std::to_string(::getpid()) + ".xyz");
    PointCloud cloud = PointCloud::unorganized(2);
    cloud.points.col(0) = Eigen::Vector3f(1.5f, 2.5f, 3.5f);
    cloud.points.col(1) = Eigen::Vector3f(-4.f, -5.f, -6.f);
    write_cloud(path, cloud, CloudFormat::Xyz);
    const CloudFile read = read_cloud_file(path);
    std::filesystem::remove(path);
    EXPECT_EQ(read.format, CloudFormat::Xyz);
    EXPECT_EQ(read.cloud.points, cloud.points);
}

TEST(XyzRead, MapsNamedColumnsToChannels) {
    const CloudFile read = parse(
        "X,Y,Z,Nx,Ny,Nz,R,G,B,Intensity,label,quality\n"
        "1,2,3,0,0,1,255,128,0,0.5,7,9.25\n"
        "4,5,6,1,0,0,1,2,3,1.5,4000000000,-1\n");
    ASSERT_EQ(read.cloud.size(), 2u);
    EXPECT_EQ(read.cloud.points.col(1), Eigen::Vector3f(4, 5, 6));
    EXPECT_EQ(read.cloud.normals.col(0), Eigen::Vector3f(0, 0, 1));
    EXPECT_EQ(read.cloud.rgba, (std::vector<std::uint32_t>{0xffff8000u, 0xff010203u}));
    EXPECT_FALSE(read.cloud.rgba_has_alpha);
    EXPECT_EQ(read.cloud.intensity, (std::vector<float>{0.5f, 1.5f}));
    EXPECT_EQ(read.cloud.label, (std::vector<std::uint32_t>{7, 4000000000u}));
    ASSERT_EQ(read.cloud.extra_fields.size(), 1u);
    EXPECT_EQ(read.cloud.extra_fields[0].info.name, "quality");
    EXPECT_EQ(extra_value(read.cloud, 0, 1), -1.f);
    ASSERT_EQ(read.fields.size(), 12u);
    for (std::size_t f = 0; f < read.fields.size(); ++f) {
        EXPECT_EQ(read.fields[f].size, 4);
        EXPECT_EQ(read.fields[f].kind, f == 10 ? ScalarKind::Unsigned : ScalarKind::Float)
            << read.fields[f].name;
    }
}

TEST(XyzRead, AcceptsLongNamesAndKeepsIncompleteTriplesAsExtras) {
    const CloudFile read = parse("z y x normal_x red green blue i\n3 2 1 0.5 10 20 30 8\n");
    EXPECT_EQ(read.cloud.points.col(0), Eigen::Vector3f(1, 2, 3));
    EXPECT_EQ(read.cloud.rgba, std::vector<std::uint32_t>{0xff0a141eu});
    EXPECT_EQ(read.cloud.intensity, std::vector<float>{8});
    EXPECT_FALSE(read.cloud.has_normals());
    ASSERT_EQ(read.cloud.extra_fields.size(), 1u);
    EXPECT_EQ(read.cloud.extra_fields[0].info.name, "normal_x");
    EXPECT_EQ(extra_value(read.cloud, 0, 0), 0.5f);
}

TEST(XyzRead, NamesColumnsBeyondXyzWithoutAHeader) {
    const CloudFile read = parse(
        "# exported by a scanner\n// CloudCompare style comment\n\n"
        "1\t2\t3\t4\t5\r\n  6;7;8;9;10\r\n11, 12, 13, 14, 15\n");
    ASSERT_EQ(read.cloud.size(), 3u);
    EXPECT_EQ(read.cloud.points.col(1), Eigen::Vector3f(6, 7, 8));
    EXPECT_EQ(read.cloud.points.col(2), Eigen::Vector3f(11, 12, 13));
    EXPECT_EQ(field_names(read), (std::vector<std::string>{"x", "y", "z", "column_3", "column_4"}));
    ASSERT_EQ(read.cloud.extra_fields.size(), 2u);
    EXPECT_EQ(extra_value(read.cloud, 0, 2), 14.f);
    EXPECT_EQ(extra_value(read.cloud, 1, 1), 10.f);
}

TEST(XyzRead, ReadsAnEmptyFileAsAnEmptyCloud) {
    EXPECT_TRUE(parse("# nothing\n\n").cloud.empty());
    const CloudFile header_only = parse("x y z\n");
    EXPECT_TRUE(header_only.cloud.empty());
    EXPECT_EQ(header_only.fields.size(), 3u);
}

void expect_refused(const std::string& text, const std::string& problem) {
    try {
        parse(text);
        ADD_FAILURE() << "accepted; expected an error about '" << problem << "'";
    } catch (const IoError& error) {
        const std::string what = error.what();
        EXPECT_NE(what.find(kName.string()), std::string::npos) << what;
        EXPECT_NE(what.find(problem), std::string::npos) << "expected '" << problem << "' in: " << what;
    }
}

TEST(XyzBadInput, RefusesRaggedLines) {
    expect_refused("1 2 3\n4 5 6\n\n7 8\n", "line 4 has 2 columns, not 3");
    expect_refused("x y z\n1 2 3 4\n", "line 2 has 4 columns, not 3");
    expect_refused("1 2\n", "at least x, y and z");
}

TEST(XyzBadInput, RefusesNonNumbersAndBadValues) {
    expect_refused("1 2 3\n4 5 six\n", "line 2: 'six'");
    expect_refused("x y z\n1 2 3\nx y z\n", "line 3");
    expect_refused("1 2 3\n4 inf 6\n", "point 1 has an infinite coordinate");
    expect_refused("x y z r g b\n1 2 3 256 0 0\n", "from 0 to 255");
    expect_refused("x y z r g b\n1 2 3 1.5 0 0\n", "from 0 to 255");
    expect_refused("x y z label\n1 2 3 -1\n", "column 'label'");
}

TEST(XyzBadInput, RefusesHeadersWithoutCoordinatesOrWithRepeatedNames) {
    expect_refused("a b c\n1 2 3\n", "no 'x'");
    expect_refused("x y z X\n1 2 3 4\n", "appears twice");
}

}  // namespace
}  // namespace vpod
