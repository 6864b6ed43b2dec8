#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "../support/cloud_checks.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <unistd.h>
#include <vector>

namespace vpod {
namespace {

const std::filesystem::path kName = "sample.ply";

using test::bytes_of;

CloudFile parse(const std::string& text, const ReadOptions& options = {}) {
    return parse_ply(bytes_of(text), kName, options);
}

/// No point limit: what the checks against the file's size alone refuse.
const ReadOptions kNoPointLimit{std::numeric_limits<std::size_t>::max()};

template <class T>
void append_little_endian(std::string& out, T value) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof value);
    out.append(raw, sizeof raw);
}

template <class T>
void append_big_endian(std::string& out, T value) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof value);
    for (std::size_t i = sizeof(T); i > 0; --i) out += raw[i - 1];
}

template <class T>
ExtraField make_extra(const std::string& name, ScalarKind kind, std::uint32_t count, std::size_t points) {
    ExtraField extra{{name, kind, sizeof(T), count}, std::vector<std::byte>(points * count * sizeof(T))};
    for (std::size_t i = 0; i < points * count; ++i) {
        const auto value = static_cast<T>(static_cast<double>(i) * 1.75 + 1);
        std::memcpy(extra.values.data() + i * sizeof(T), &value, sizeof value);
    }
    return extra;
}

/// An organized 3 x 2 cloud using every channel PLY carries, a NaN point, extras of every PLY
/// type, and two extras PLY cannot carry (8-byte integers, several elements a point).
PointCloud every_channel_cloud() {
    constexpr std::size_t n = 6;
    PointCloud cloud = PointCloud::unorganized(n);
    cloud.width = 3;
    cloud.height = 2;
    cloud.normals.resize(3, n);
    cloud.curvature.resize(n);
    cloud.rgba.resize(n);
    cloud.rgba_has_alpha = true;
    cloud.intensity.resize(n);
    cloud.label.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        const float f = static_cast<float>(i);
        cloud.points.col(c) = Eigen::Vector3f(f / 3.f, -1e-7f * f, 12345.678f + f);
        cloud.normals.col(c) = Eigen::Vector3f(0.1f * f, 1.f, -0.3f).normalized();
        cloud.curvature[i] = f / 7.f;
        cloud.rgba[i] = 0x10203040u * static_cast<std::uint32_t>(i + 1) + 0x05u;
        cloud.intensity[i] = 1.f / (f + 0.3f);
        cloud.label[i] = static_cast<std::uint32_t>(i * 1000003 + 4000000000u);
    }
    cloud.points.col(4).setConstant(std::numeric_limits<float>::quiet_NaN());
    cloud.extra_fields = {make_extra<float>("quality", ScalarKind::Float, 1, n),
                          make_extra<double>("range", ScalarKind::Float, 1, n),
                          make_extra<std::int8_t>("flag", ScalarKind::Signed, 1, n),
                          make_extra<std::uint8_t>("byte", ScalarKind::Unsigned, 1, n),
                          make_extra<std::int16_t>("ring", ScalarKind::Signed, 1, n),
                          make_extra<std::uint16_t>("channel", ScalarKind::Unsigned, 1, n),
                          make_extra<std::int32_t>("offset", ScalarKind::Signed, 1, n),
                          make_extra<std::uint32_t>("stamp", ScalarKind::Unsigned, 1, n),
                          make_extra<std::int64_t>("big", ScalarKind::Signed, 1, n),
                          make_extra<float>("pair", ScalarKind::Float, 2, n)};
    cloud.viewpoint.origin = {512345.678, -5401234.5, 1.5};
    cloud.viewpoint.orientation = Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5);
    return cloud;
}

/// Compares what PLY carries: every channel and the extras of count 1 with a PLY type.
void expect_same_cloud(const PointCloud& expected, const PointCloud& actual) {
    test::expect_same_channels(expected, actual);
    std::vector<const ExtraField*> carried;
    for (const ExtraField& extra : expected.extra_fields)
        if (extra.info.count == 1 && !(extra.info.size == 8 && extra.info.kind != ScalarKind::Float))
            carried.push_back(&extra);
    ASSERT_EQ(carried.size(), actual.extra_fields.size());
    for (std::size_t e = 0; e < carried.size(); ++e) {
        EXPECT_EQ(carried[e]->info.name, actual.extra_fields[e].info.name);
        EXPECT_EQ(carried[e]->info.kind, actual.extra_fields[e].info.kind);
        EXPECT_EQ(carried[e]->info.size, actual.extra_fields[e].info.size);
        EXPECT_EQ(carried[e]->values, actual.extra_fields[e].values) << carried[e]->info.name;
    }
}

std::string header_of(const std::string& file) { return file.substr(0, file.find("end_header\n")); }

class PlyRoundTrip : public ::testing::TestWithParam<CloudFormat> {};

TEST_P(PlyRoundTrip, KeepsEveryChannelBitForBit) {
    const PointCloud cloud = every_channel_cloud();
    const CloudFile read = parse(encode_cloud(cloud, GetParam()));
    EXPECT_EQ(read.format, GetParam());
    expect_same_cloud(cloud, read.cloud);
    std::vector<std::string> names;
    for (const FieldInfo& field : read.fields) names.push_back(field.name);
    const std::vector<std::string> expected = {
        "x",     "y",    "z",     "nx",        "ny",        "nz",     "red",
        "green", "blue", "alpha", "intensity", "curvature", "label",  "quality",
        "range", "flag", "byte",  "ring",      "channel",   "offset", "stamp"};
    EXPECT_EQ(names, expected);
}

TEST_P(PlyRoundTrip, KeepsAnUnorganizedCloudWithoutAlphaOrExtras) {
    PointCloud cloud = PointCloud::unorganized(3);
    cloud.points << 1, 2, 3, 4, 5, 6, 7, 8, 9;
    cloud.rgba = {0xff112233u, 0xff445566u, 0xffabcdefu};
    const std::string file = encode_cloud(cloud, GetParam());
    EXPECT_EQ(header_of(file).find("organized"), std::string::npos);
    EXPECT_EQ(header_of(file).find("alpha"), std::string::npos);
    const CloudFile read = parse(file);
    expect_same_cloud(cloud, read.cloud);
    EXPECT_FALSE(read.cloud.is_organized());
}

TEST_P(PlyRoundTrip, KeepsAnEmptyCloud) {
    const CloudFile read = parse(encode_cloud(PointCloud::unorganized(0), GetParam()));
    EXPECT_TRUE(read.cloud.empty());
    EXPECT_EQ(read.cloud.width, 0u);
}

TEST_P(PlyRoundTrip, GoesThroughAFile) {
    const std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("vpod_ply_test_" + std::to_string(::getpid()) + ".ply");
    const PointCloud cloud = every_channel_cloud();
    write_cloud(path, cloud, GetParam());
    const CloudFile read = read_cloud_file(path);
    std::filesystem::remove(path);
    EXPECT_EQ(read.format, GetParam());
    expect_same_cloud(cloud, read.cloud);
}

INSTANTIATE_TEST_SUITE_P(PlyEncodings, PlyRoundTrip,
                         ::testing::Values(CloudFormat::PlyBinary, CloudFormat::PlyAscii),
                         [](const auto& test) {
                             return test.param == CloudFormat::PlyBinary ? "Binary" : "Ascii";
                         });

TEST(PlyWrite, UsesTheStandardPropertyNamesOtherProgramsRead) {
    const std::string header = header_of(encode_cloud(every_channel_cloud(), CloudFormat::PlyBinary));
    const std::string expected =
        "ply\nformat binary_little_endian 1.0\ncomment written by vpod\n"
        "comment vpod viewpoint 512345.678 -5401234.5 1.5 0.5 0.5 -0.5 0.5\ncomment vpod organized 3 2\n"
        "element vertex 6\nproperty float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n"
        "property float intensity\nproperty float curvature\nproperty uint label\n"
        "property float quality\nproperty double range\nproperty char flag\nproperty uchar byte\n"
        "property short ring\nproperty ushort channel\nproperty int offset\nproperty uint stamp\n";
    EXPECT_EQ(header, expected);
    const std::string ascii = encode_cloud(every_channel_cloud(), CloudFormat::PlyAscii);
    EXPECT_TRUE(ascii.starts_with("ply\nformat ascii 1.0\n"));
    // Points with NaN coordinates stay, so that the organized shape survives.
    EXPECT_NE(ascii.find("\nnan nan nan "), std::string::npos);
}

TEST(PlyWrite, WritesBinaryRowsLittleEndianInPropertyOrder) {
    PointCloud cloud = PointCloud::unorganized(1);
    cloud.points << 1.5f, -2.f, 3.25f;
    cloud.rgba = {0x80112233u};
    cloud.rgba_has_alpha = true;
    cloud.label = {0x01020304u};
    const std::string file = encode_cloud(cloud, CloudFormat::PlyBinary);
    std::string row;
    for (float value : {1.5f, -2.f, 3.25f}) append_little_endian(row, value);
    row += "\x11\x22\x33\x80";
    append_little_endian(row, std::uint32_t{0x01020304u});
    ASSERT_GE(file.size(), row.size());
    EXPECT_EQ(file.substr(file.size() - row.size()), row);
    EXPECT_EQ(file.find("end_header\n") + 11 + row.size(), file.size());
}

TEST(PlyRead, ReadsBigEndianBinary) {
    std::string file =
        "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
        "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty short "
        "label\n"
        "property ushort ring\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    for (int i = 0; i < 2; ++i) {
        append_big_endian(file, 1.25 + i);
        append_big_endian(file, -2.5 * i);
        append_big_endian(file, 100.f + static_cast<float>(i));
        file += i == 0 ? "\x01\x02\x03" : "\xfd\xfe\xff";
        append_big_endian(file, static_cast<std::int16_t>(300 + i));
        append_big_endian(file, static_cast<std::uint16_t>(0xbeef));
    }
    file += '\x03';
    for (std::int32_t index : {0, 1, 0}) append_big_endian(file, index);

    const CloudFile read = parse(file);
    EXPECT_EQ(read.format, CloudFormat::PlyBinary);
    ASSERT_EQ(read.cloud.size(), 2u);
    EXPECT_EQ(read.cloud.points.col(0), Eigen::Vector3f(1.25f, 0.f, 100.f));
    EXPECT_EQ(read.cloud.points.col(1), Eigen::Vector3f(2.25f, -2.5f, 101.f));
    EXPECT_EQ(read.cloud.rgba, (std::vector<std::uint32_t>{0xff010203u, 0xfffdfeffu}));
    EXPECT_FALSE(read.cloud.rgba_has_alpha);
    EXPECT_EQ(read.cloud.label, (std::vector<std::uint32_t>{300, 301}));
    ASSERT_EQ(read.cloud.extra_fields.size(), 1u);
    EXPECT_EQ(read.cloud.extra_fields[0].info.name, "ring");
    std::uint16_t ring = 0;
    std::memcpy(&ring, read.cloud.extra_fields[0].values.data() + 2, 2);
    EXPECT_EQ(ring, 0xbeef);
    ASSERT_EQ(read.fields.size(), 8u);
    EXPECT_EQ(read.fields[0].kind, ScalarKind::Float);
    EXPECT_EQ(read.fields[0].size, 8);
    EXPECT_EQ(read.fields[6].kind, ScalarKind::Signed);
    EXPECT_EQ(read.fields[6].size, 2);
}

TEST(PlyRead, SkipsAnAsciiFaceElementBeforeTheVertices) {
    const CloudFile read = parse(
        "ply\r\nformat ascii 1.0\r\nelement face 2\r\nproperty list uchar int vertex_indices\r\n"
        "property uchar flags\r\nelement vertex 3\r\nproperty float x\r\nproperty float y\r\nproperty float "
        "z\r\n"
        "end_header\r\n3 0 1 2 7\r\n4 0 1 2 0 9\r\n\r\n0 0 0\r\n1 0.5 -2\r\n+3 4e2 nan\r\n");
    EXPECT_EQ(read.format, CloudFormat::PlyAscii);
    ASSERT_EQ(read.cloud.size(), 3u);
    EXPECT_EQ(read.cloud.points.col(1), Eigen::Vector3f(1.f, 0.5f, -2.f));
    EXPECT_EQ(read.cloud.points(1, 2), 400.f);
    EXPECT_TRUE(std::isnan(read.cloud.points(2, 2)));
}

TEST(PlyRead, WalksBinaryListsOfElementsBeforeTheVertices) {
    std::string file =
        "ply\nformat binary_little_endian 1.0\nelement camera 2\nproperty list ushort float path\n"
        "property int id\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
        "property list uchar float texture\nproperty float quality\nend_header\n";
    append_little_endian(file, std::uint16_t{3});
    for (float value : {1.f, 2.f, 3.f}) append_little_endian(file, value);
    append_little_endian(file, std::int32_t{7});
    append_little_endian(file, std::uint16_t{0});
    append_little_endian(file, std::int32_t{8});
    for (float value : {4.f, 5.f, 6.f}) append_little_endian(file, value);
    file += '\x02';
    for (float value : {0.25f, 0.75f}) append_little_endian(file, value);
    append_little_endian(file, 0.5f);

    const CloudFile read = parse(file);
    ASSERT_EQ(read.cloud.size(), 1u);
    EXPECT_EQ(read.cloud.points.col(0), Eigen::Vector3f(4.f, 5.f, 6.f));
    ASSERT_EQ(read.cloud.extra_fields.size(), 1u);
    float quality = 0;
    std::memcpy(&quality, read.cloud.extra_fields[0].values.data(), 4);
    EXPECT_EQ(quality, 0.5f);
    EXPECT_EQ(read.fields.size(), 4u);  // the vertex list is no field of the cloud
}

TEST(PlyRead, ReadsCloudCompareHeaders) {
    std::string file =
        "ply\nformat binary_little_endian 1.0\ncomment Author: CloudCompare (TELECOM PARISTECH/EDF R&D)\n"
        "obj_info Generated by CloudCompare!\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
        "property float scalar_Intensity\nproperty float scalar_Classification\nend_header\n";
    for (int i = 0; i < 2; ++i) {
        for (float value : {1.f, 2.f, 3.f + static_cast<float>(i)}) append_little_endian(file, value);
        file += "\x0a\x0b\x0c";
        append_little_endian(file, 0.25f * static_cast<float>(i + 1));
        append_little_endian(file, 6.f);
    }
    const CloudFile read = parse(file);
    EXPECT_EQ(read.cloud.intensity, (std::vector<float>{0.25f, 0.5f}));
    EXPECT_EQ(read.cloud.rgba, (std::vector<std::uint32_t>{0xff0a0b0cu, 0xff0a0b0cu}));
    ASSERT_EQ(read.cloud.extra_fields.size(), 1u);
    EXPECT_EQ(read.cloud.extra_fields[0].info.name, "scalar_Classification");
    EXPECT_EQ(read.cloud.points(2, 1), 4.f);
}

TEST(PlyRead, ReadsMeshLabHeaders) {
    const CloudFile read = parse(
        "ply\nformat ascii 1.0\ncomment VCGLIB generated\nelement vertex 3\nproperty float x\nproperty float "
        "y\n"
        "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"
        "property uchar green\nproperty uchar blue\nproperty uchar alpha\nproperty float quality\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0 0 0 1 255 0 0 128 0.5 \n1 0 0 0 1 0 0 255 0 255 1.5 \n0 1 0 1 0 0 0 0 255 0 2.5 \n3 0 1 2 \n");
    ASSERT_EQ(read.cloud.size(), 3u);
    EXPECT_EQ(read.cloud.normals.col(0), Eigen::Vector3f(0, 0, 1));
    EXPECT_EQ(read.cloud.normals.col(2), Eigen::Vector3f(1, 0, 0));
    EXPECT_EQ(read.cloud.rgba, (std::vector<std::uint32_t>{0x80ff0000u, 0xff00ff00u, 0x000000ffu}));
    EXPECT_TRUE(read.cloud.rgba_has_alpha);
    ASSERT_EQ(read.cloud.extra_fields.size(), 1u);
    EXPECT_EQ(read.cloud.extra_fields[0].info.name, "quality");
}

TEST(PlyRead, ReadsPclStyleNamesAndSizedTypeAliases) {
    const CloudFile read = parse(
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float32 x\nproperty float32 y\nproperty float64 "
        "z\n"
        "property float32 normal_x\nproperty float32 normal_y\nproperty float32 normal_z\n"
        "property float32 curvature\nproperty uint8 label\nproperty float32 scalar_intensity\n"
        "property float32 red\nend_header\n1 2 3 0 1 0 0.125 9 7.5 0.3\n");
    EXPECT_EQ(read.cloud.normals.col(0), Eigen::Vector3f(0, 1, 0));
    EXPECT_EQ(read.cloud.curvature, std::vector<float>{0.125f});
    EXPECT_EQ(read.cloud.label, std::vector<std::uint32_t>{9});
    EXPECT_EQ(read.cloud.intensity, std::vector<float>{7.5f});
    // A colour that is not three uchar components is no colour: it stays an extra field.
    EXPECT_FALSE(read.cloud.has_rgba());
    ASSERT_EQ(read.cloud.extra_fields.size(), 1u);
    EXPECT_EQ(read.cloud.extra_fields[0].info.name, "red");
}

void expect_refused(const std::string& file, const std::string& problem, const ReadOptions& options = {}) {
    try {
        parse(file, options);
        ADD_FAILURE() << "accepted; expected an error about '" << problem << "'";
    } catch (const IoError& error) {
        const std::string what = error.what();
        EXPECT_NE(what.find(kName.string()), std::string::npos) << what;
        EXPECT_NE(what.find(problem), std::string::npos) << "expected '" << problem << "' in: " << what;
    }
}

const std::string kAsciiHead =
    "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n";
const std::string kBinaryHead =
    "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
    "property float y\nproperty float z\nend_header\n";

TEST(PlyBadInput, RefusesBrokenHeaders) {
    expect_refused("plyx\nformat ascii 1.0\n", "not a PLY file");
    expect_refused("ply\nformat binary_middle_endian 1.0\nend_header\n", "binary_middle_endian");
    expect_refused("ply\nformat ascii 2.0\nend_header\n", "version");
    expect_refused("ply\nformat ascii 1.0\nelement vertex 1\nproperty float16 x\nend_header\n", "float16");
    expect_refused("ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int x\nend_header\n",
                   "list length type");
    expect_refused("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no end_header");
    expect_refused("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", "count");
    expect_refused("ply\nformat ascii 1.0\nproperty float x\nend_header\n", "before any element");
    expect_refused(
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty double x\nend_header\n",
        "declared twice");
    expect_refused("ply\nformat ascii 1.0\nelement vertex 0\nelement vertex 0\nend_header\n",
                   "declared twice");
    expect_refused("ply\nformat ascii 1.0\nelement vertex 1\nend_header\n1\n", "no properties");
    expect_refused("ply\nformat ascii 1.0\nbogus line\nend_header\n", "line 3");
    expect_refused("ply\nformat ascii 1.0\nelement vertex 1 2\nend_header\n", "unexpected text");
}

TEST(PlyBadInput, RefusesMissingVerticesOrCoordinates) {
    expect_refused(
        "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n",
        "no vertex element");
    expect_refused(
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
        "'z'");
    expect_refused(
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
        "property list uchar float z\nend_header\n1 2 1 3\n",
        "'z'");
}

TEST(PlyBadInput, RefusesCountsTheFileCannotHoldWithoutAllocatingForThem) {
    expect_refused(
        "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n0123456789ab",
        "truncated", kNoPointLimit);
    expect_refused(
        "ply\nformat ascii 1.0\nelement vertex 18446744073709551615\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n1 2 3\n",
        "truncated", kNoPointLimit);
    std::string huge_list =
        "ply\nformat binary_little_endian 1.0\nelement face 1\n"
        "property list uint int vertex_indices\nelement vertex 0\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n";
    append_little_endian(huge_list, std::uint32_t{0xffffffffu});
    huge_list += "0123";
    expect_refused(huge_list, "list of 4294967295 items");
    std::string negative_list =
        "ply\nformat binary_little_endian 1.0\nelement face 1\n"
        "property list char int vertex_indices\nelement vertex 0\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n\xff";
    expect_refused(negative_list, "negative length");
}

TEST(PlyBadInput, RefusesTruncatedData) {
    std::string binary = kBinaryHead;
    for (float value : {1.f, 2.f, 3.f, 4.f, 5.f}) append_little_endian(binary, value);
    expect_refused(binary, "truncated");
    expect_refused(kAsciiHead + "1000 2000 3000\n", "ends after 1 of 2");
    std::string list_cut =
        "ply\nformat binary_little_endian 1.0\nelement face 1\n"
        "property list uchar int vertex_indices\nelement vertex 0\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n\x03";
    append_little_endian(list_cut, std::int32_t{0});
    expect_refused(list_cut, "runs past the end");
}

TEST(PlyBadInput, RefusesMalformedAsciiLines) {
    expect_refused(kAsciiHead + "1.0 2.0 3.0\n4.0 5.0\n", "line 9");
    expect_refused(kAsciiHead + "1.0 2.0 3.0\n4.0 5.0\n", "too few values");
    expect_refused(kAsciiHead + "1 2 3 4\n4 5 6\n", "line 8");
    expect_refused(kAsciiHead + "1 2 3 4\n4 5 6\n", "too many values");
    expect_refused(kAsciiHead + "1 2 3\n4 five 6\n", "'five'");
    expect_refused(
        "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
        "element vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n3 0 1\n",
        "too few values");
    expect_refused(
        "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
        "element vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n300 0 1\n",
        "length of list");
}

TEST(PlyBadInput, RefusesInfiniteCoordinatesButKeepsNaNPoints) {
    expect_refused(kAsciiHead + "1 2 3\n4 -inf 6\n", "point 1 has an infinite coordinate");
    EXPECT_EQ(parse(kAsciiHead + "1 2 3\n4 nan 6\n").cloud.invalid_point_count(), 1u);
}

TEST(PlyBadInput, RefusesVpodCommentsThatDisagreeWithTheData) {
    const std::string body =
        "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
        "end_header\n1 2 3\n4 5 6\n";
    expect_refused("ply\nformat ascii 1.0\ncomment vpod organized 3 2\n" + body,
                   "disagrees with the 2 vertices");
    expect_refused("ply\nformat ascii 1.0\ncomment vpod viewpoint 1 2 3\n" + body, "needs 7 numbers");
    const CloudFile organized = parse("ply\nformat ascii 1.0\ncomment vpod organized 1 2\n" + body);
    EXPECT_EQ(organized.cloud.width, 1u);
    EXPECT_EQ(organized.cloud.height, 2u);
}

}  // namespace
}  // namespace vpod
