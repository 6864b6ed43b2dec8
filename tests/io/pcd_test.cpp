#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "../support/cloud_checks.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

namespace vpod {
namespace {

const std::filesystem::path kName = "sample.pcd";

using test::bytes_of;

CloudFile parse(const std::string& text, const ReadOptions& options = {}) {
    return parse_pcd(bytes_of(text), kName, options);
}

/// No point limit: what the checks against the file's size alone refuse.
const ReadOptions kNoPointLimit{std::numeric_limits<std::size_t>::max()};

/// An organized 4 x 3 cloud using every channel, NaN points and extra fields of several types.
PointCloud every_channel_cloud() {
    PointCloud cloud = PointCloud::unorganized(12);
    cloud.width = 4;
    cloud.height = 3;
    cloud.normals.resize(3, 12);
    cloud.curvature.resize(12);
    cloud.rgba.resize(12);
    cloud.rgba_has_alpha = true;
    cloud.intensity.resize(12);
    cloud.label.resize(12);
    ExtraField histogram;
    histogram.info = {"histogram", ScalarKind::Signed, 2, 3};
    histogram.values.resize(12 * 6);
    ExtraField weight;
    weight.info = {"weight", ScalarKind::Float, 8, 1};
    weight.values.resize(12 * 8);
    std::mt19937 random(7);
    std::uniform_real_distribution<float> coordinate(-50.f, 50.f);
    for (int i = 0; i < 12; ++i) {
        cloud.points.col(i) = Eigen::Vector3f(coordinate(random), coordinate(random), 1.f / float(i + 3));
        cloud.normals.col(i) = Eigen::Vector3f(coordinate(random), 0.5f, -0.25f).normalized();
        cloud.curvature[i] = float(i) / 7.f;
        cloud.rgba[i] = 0xff000000u + static_cast<std::uint32_t>(random() & 0xffffff);
        cloud.intensity[i] = coordinate(random);
        cloud.label[i] = static_cast<std::uint32_t>(i * 1000003);
        const std::int16_t bins[3] = {static_cast<std::int16_t>(-i), 7, static_cast<std::int16_t>(i * 300)};
        std::memcpy(histogram.values.data() + i * 6, bins, 6);
        const double w = 1e300 / (i + 1);
        std::memcpy(weight.values.data() + i * 8, &w, 8);
    }
    cloud.points.col(5).setConstant(std::numeric_limits<float>::quiet_NaN());
    cloud.points.col(9).setConstant(std::numeric_limits<float>::quiet_NaN());
    cloud.extra_fields = {histogram, weight};
    cloud.viewpoint.origin = {512345.678, 5401234.5, 1.5};
    cloud.viewpoint.orientation = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
    return cloud;
}

void expect_same_cloud(const PointCloud& expected, const PointCloud& actual) {
    test::expect_same_channels(expected, actual);
    ASSERT_EQ(expected.extra_fields.size(), actual.extra_fields.size());
    for (std::size_t e = 0; e < expected.extra_fields.size(); ++e) {
        EXPECT_EQ(expected.extra_fields[e].info.name, actual.extra_fields[e].info.name);
        EXPECT_EQ(expected.extra_fields[e].info.count, actual.extra_fields[e].info.count);
        EXPECT_EQ(expected.extra_fields[e].values, actual.extra_fields[e].values);
    }
}

class PcdRoundTrip : public ::testing::TestWithParam<CloudFormat> {};

TEST_P(PcdRoundTrip, KeepsEveryChannelBitForBit) {
    const PointCloud cloud = every_channel_cloud();
    const CloudFile read = parse(encode_cloud(cloud, GetParam()));
    EXPECT_EQ(read.format, GetParam());
    EXPECT_EQ(read.cloud.invalid_point_count(), 2u);
    expect_same_cloud(cloud, read.cloud);
}

TEST_P(PcdRoundTrip, KeepsAnEmptyCloud) {
    const CloudFile read = parse(encode_cloud(PointCloud::unorganized(0), GetParam()));
    EXPECT_TRUE(read.cloud.empty());
    EXPECT_EQ(read.cloud.width, 0u);
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, PcdRoundTrip,
                         ::testing::Values(CloudFormat::PcdAscii, CloudFormat::PcdBinary, CloudFormat::PcdCompressed),
                         [](const auto& tested) { return std::string(tested.param == CloudFormat::PcdAscii    ? "ascii"
                                                                   : tested.param == CloudFormat::PcdBinary ? "binary"
                                                                                                          : "compressed"); });

TEST(PcdRead, WritesPclHeaderLayout) {
    PointCloud cloud = PointCloud::unorganized(1);
    cloud.rgba = {0xff102030u};
    const std::string text = encode_cloud(cloud, CloudFormat::PcdAscii);
    EXPECT_EQ(text,
              "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\n"
              "TYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n"
              "0 0 0 4279246896\n");
}

TEST(PcdRead, ConvertsDeclaredTypesAndKeepsUnknownFields) {
    const CloudFile read = parse(
        "VERSION .7\r\nFIELDS x y z intensity label rgb reflect\r\nSIZE 8 2 4 1 2 4 4\r\nTYPE F I F U I F U\r\n"
        "COUNT 1 1 1 1 1 1 2\r\nWIDTH 2\r\nHEIGHT 1\r\nPOINTS 2\r\nDATA ascii\r\n"
        "0.1 -3 2.5 200 7 4.2108e+06 1 2\r\n"
        "-1e3 32767 nan 0 -1 0 3 4\r\n");
    const PointCloud& cloud = read.cloud;
    ASSERT_EQ(cloud.size(), 2u);
    EXPECT_EQ(cloud.points(0, 0), static_cast<float>(0.1));
    EXPECT_EQ(cloud.points(1, 0), -3.f);
    EXPECT_EQ(cloud.points(0, 1), -1000.f);
    EXPECT_EQ(cloud.points(1, 1), 32767.f);
    EXPECT_TRUE(std::isnan(cloud.points(2, 1)));
    EXPECT_EQ(cloud.intensity, (std::vector<float>{200.f, 0.f}));
    EXPECT_EQ(cloud.label, (std::vector<std::uint32_t>{7u, 0xffffffffu}));
    EXPECT_EQ(cloud.rgba[0], std::bit_cast<std::uint32_t>(4.2108e+06f));
    ASSERT_EQ(cloud.extra_fields.size(), 1u);
    EXPECT_EQ(cloud.extra_fields[0].info.name, "reflect");
    const std::uint32_t expected[4] = {1, 2, 3, 4};
    EXPECT_EQ(std::memcmp(cloud.extra_fields[0].values.data(), expected, sizeof expected), 0);
    ASSERT_EQ(read.fields.size(), 7u);
    EXPECT_EQ(read.fields[0].size, 8u);
}

TEST(PcdRead, SkipsPaddingFieldsAndStopsAtTheFirstDataLine) {
    // PCL's PCLPointCloud2 writer emits '_' padding; the payload itself spells a header keyword.
    std::string text = "FIELDS x y z _\nSIZE 4 4 4 1\nTYPE F F F U\nCOUNT 1 1 1 4\nWIDTH 1\nPOINTS 1\nDATA binary\n";
    const float xyz[3] = {1.5f, -2.f, 3.25f};
    text.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
    text += "DATA";
    const PointCloud cloud = parse(text).cloud;
    EXPECT_EQ(cloud.points.col(0), Eigen::Vector3f(1.5f, -2.f, 3.25f));
    EXPECT_TRUE(cloud.extra_fields.empty());

    const std::string keyword_payload =
        "FIELDS x y z\nSIZE 4 4 4\nTYPE U U U\nWIDTH 1\nPOINTS 1\nDATA binary\nDATA ascii\n\n";
    const PointCloud tricky = parse(keyword_payload).cloud;
    std::uint32_t first_word;
    std::memcpy(&first_word, "DATA", 4);
    EXPECT_EQ(tricky.points(0, 0), static_cast<float>(first_word));
}

TEST(PcdRead, DefaultsMissingHeightAndPointsAsPclDoes) {
    const PointCloud cloud = parse("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n").cloud;
    EXPECT_EQ(cloud.width, 2u);
    EXPECT_EQ(cloud.height, 1u);
    EXPECT_EQ(cloud.points.col(1), Eigen::Vector3f(4, 5, 6));
}

// Every malformed input is refused with an IoError that names the file.
void expect_refused(const std::string& text, const std::string& problem, const ReadOptions& options = {}) {
    try {
        parse(text, options);
        ADD_FAILURE() << "accepted: " << problem;
    } catch (const IoError& error) {
        EXPECT_EQ(error.file(), kName);
        EXPECT_NE(std::string(error.what()).find(kName.string()), std::string::npos);
        EXPECT_NE(error.problem().find(problem), std::string::npos) << "message was: " << error.what();
    }
}

const std::string kXyzHeader = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

std::string binary_file(std::size_t points, std::size_t payload_bytes) {
    return kXyzHeader + "WIDTH " + std::to_string(points) + "\nHEIGHT 1\nPOINTS " + std::to_string(points) +
           "\nDATA binary\n" + std::string(payload_bytes, '\0');
}

TEST(PcdBadInput, RefusesTruncatedData) {
    expect_refused(binary_file(10, 119), "truncated");
    expect_refused(kXyzHeader + "WIDTH 3\nPOINTS 3\nDATA ascii\n1 2 3\n4 5 6\n", "truncated");
    std::string compressed = encode_cloud(every_channel_cloud(), CloudFormat::PcdCompressed);
    compressed.resize(compressed.size() - 10);
    expect_refused(compressed, "overruns the file");
    expect_refused(kXyzHeader + "WIDTH 3\nPOINTS 3\nDATA binary_compressed\n\x01", "size words");
    expect_refused(kXyzHeader + "WIDTH 3\n", "no DATA");
}

TEST(PcdBadInput, RefusesInconsistentShape) {
    expect_refused(kXyzHeader + "WIDTH 3\nHEIGHT 2\nPOINTS 5\nDATA ascii\n", "disagrees with WIDTH x HEIGHT");
    expect_refused(kXyzHeader + "HEIGHT 2\nPOINTS 5\nDATA ascii\n", "HEIGHT without WIDTH");
    expect_refused(kXyzHeader + "WIDTH -1\nDATA ascii\n", "WIDTH");
}

TEST(PcdBadInput, RefusesUnknownTypesSizesAndCounts) {
    expect_refused("FIELDS x y z\nSIZE 4 4 4\nTYPE F F X\nWIDTH 1\nDATA ascii\n0 0 0\n", "TYPE 'X'");
    expect_refused("FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nDATA ascii\n0 0 0\n", "SIZE '3'");
    expect_refused("FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nWIDTH 1\nDATA ascii\n0 0 0\n", "TYPE F with SIZE 2");
    expect_refused(kXyzHeader.substr(0, kXyzHeader.size() - 6) + "0 1 1\nWIDTH 1\nDATA ascii\n0 0 0\n", "COUNT '0'");
    expect_refused("FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n", "fewer values");
    expect_refused("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA gzip\n", "DATA 'gzip'");
    expect_refused("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nSHAPE 2\nDATA ascii\n", "unknown header line");
}

TEST(PcdBadInput, RefusesMissingOrRepeatedCoordinates) {
    expect_refused("FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n0 0\n", "no x, y and z");
    expect_refused("FIELDS x y z y\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 1\nDATA ascii\n0 0 0 0\n", "declared twice");
    expect_refused("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 2 1 1\nWIDTH 1\nDATA ascii\n0 0 0 0\n", "COUNT 1");
}

TEST(PcdBadInput, RefusesCorruptCompressedPayloads) {
    const std::string good = encode_cloud(every_channel_cloud(), CloudFormat::PcdCompressed);
    const std::size_t payload = good.find("binary_compressed\n") + 18 + 8;
    std::string corrupt = good;
    for (std::size_t i = payload; i < corrupt.size(); i += 3) corrupt[i] = static_cast<char>(0xff);
    expect_refused(corrupt, "corrupt");

    std::string wrong_raw_size = good;
    wrong_raw_size[payload - 4] = static_cast<char>(wrong_raw_size[payload - 4] + 1);
    expect_refused(wrong_raw_size, "uncompressed size");
}

TEST(PcdBadInput, RefusesAbsurdHeadersWithoutAllocatingForThem) {
    expect_refused(binary_file(0, 0).replace(kXyzHeader.size(), 7, "WIDTH 4000000000") , "POINTS", kNoPointLimit);
    expect_refused(kXyzHeader + "WIDTH 1000000000000\nDATA binary\n", "WIDTH");
    expect_refused(kXyzHeader + "WIDTH 4000000000\nHEIGHT 1\nPOINTS 4000000000\nDATA binary\n" + std::string(64, '\0'),
                   "truncated", kNoPointLimit);
    expect_refused(kXyzHeader + "WIDTH 4000000000\nPOINTS 4000000000\nDATA ascii\n1 2 3\n", "truncated", kNoPointLimit);
    // 36 claimed bytes per 8 compressed is fine; 4 GiB from a 16-byte payload is not.
    std::string inflated = kXyzHeader + "WIDTH 357913941\nPOINTS 357913941\nDATA binary_compressed\n";
    const std::uint32_t sizes[2] = {16, 357913941u * 12u};
    inflated.append(reinterpret_cast<const char*>(sizes), 8).append(16, '\0');
    expect_refused(inflated, "impossible", kNoPointLimit);

    std::string many_fields = "FIELDS";
    for (int i = 0; i < 1000000; ++i) many_fields += " f";
    expect_refused(many_fields + "\nDATA ascii\n", "more than 4096 fields");
    expect_refused("FIELDS x y z big\nSIZE 4 4 4 8\nTYPE F F F F\nCOUNT 1 1 1 1000000\nWIDTH 1\nDATA binary\n",
                   "exceed the limit");
}

TEST(PcdBadInput, RefusesBinaryGarbage) {
    std::mt19937 random(3);
    for (int trial = 0; trial < 20; ++trial) {
        std::string garbage(512, '\0');
        for (char& c : garbage) c = static_cast<char>(random());
        EXPECT_THROW(parse(garbage), IoError);
    }
}

TEST(PcdBadInput, RefusesInfiniteCoordinatesButKeepsNaNPoints) {
    expect_refused(kXyzHeader + "WIDTH 2\nDATA ascii\n1 2 3\n1 inf 3\n", "point 1 has an infinite coordinate");
    std::string binary = binary_file(1, 0);
    const float xyz[3] = {0.f, -std::numeric_limits<float>::infinity(), 0.f};
    binary.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
    expect_refused(binary, "infinite");
    EXPECT_EQ(parse(kXyzHeader + "WIDTH 2\nDATA ascii\nnan nan nan\n1 2 3\n").cloud.invalid_point_count(), 1u);
}

TEST(PcdBadInput, RefusesMalformedAsciiLines) {
    expect_refused(kXyzHeader + "WIDTH 1\nDATA ascii\n1 2\n", "too few values");
    expect_refused(kXyzHeader + "WIDTH 1\nDATA ascii\n1 2 3 4\n", "too many values");
    expect_refused(kXyzHeader + "WIDTH 1\nDATA ascii\n1 2 x3\n", "'x3' is not a valid value");
    expect_refused(kXyzHeader + "WIDTH 1\nDATA ascii\n1 2 3\n4 5 6\n", "more than the 1 points");
    expect_refused("FIELDS x y z label\nSIZE 4 4 4 1\nTYPE F F F U\nWIDTH 1\nDATA ascii\n1 2 3 256\n",
                   "not a valid value for field 'label'");
}

TEST(PcdWrite, ReplacesFilesAtomicallyAndKeepsTheOldOneOnFailure) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "vpod_pcd_write_test";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const std::filesystem::path path = dir / "cloud.pcd";
    write_cloud(path, every_channel_cloud(), CloudFormat::PcdBinary);
    const std::uintmax_t first_size = std::filesystem::file_size(path);

    PointCloud broken = every_channel_cloud();
    broken.label.pop_back();
    EXPECT_THROW(write_cloud(path, broken, CloudFormat::PcdAscii), IoError);
    EXPECT_EQ(std::filesystem::file_size(path), first_size);
    expect_same_cloud(every_channel_cloud(), read_cloud(path));
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1)
        << "a temporary file was left behind";
    EXPECT_THROW(write_cloud(dir / "missing" / "cloud.pcd", every_channel_cloud(), CloudFormat::PcdAscii), IoError);
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vpod
