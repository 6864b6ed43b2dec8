// Inputs that once hung, exhausted memory or lost data: FIFOs, devices, directories, files
// claiming more points than they could hold, nested JSON, forged viewpoints and double
// coordinates too large for float.

#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/input_file.hpp"
#include "vpod/io/json_text.hpp"
#include "vpod/io/mesh.hpp"
#include "../support/cloud_checks.hpp"
#include "../support/scratch_dir.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace vpod {
namespace {

using test::bytes_of;

/// The message of the IoError `read` throws, which must name `file`; "" (and a failure) if none.
std::string refusal(const std::function<void()>& read, const std::filesystem::path& file) {
    try {
        read();
    } catch (const IoError& error) {
        EXPECT_EQ(error.file(), file) << error.what();
        return error.what();
    }
    ADD_FAILURE() << file << " was accepted";
    return "";
}

class HostileInput : public test::ScratchDirTest {
protected:
    std::filesystem::path write(const std::string& name, const std::string& contents) const {
        const std::filesystem::path path = dir_ / name;
        std::ofstream(path, std::ios::binary) << contents;
        return path;
    }
    std::filesystem::path fifo(const std::string& name) const {
        const std::filesystem::path path = dir_ / name;
        EXPECT_EQ(::mkfifo(path.c_str(), 0600), 0) << std::strerror(errno);
        return path;
    }
};

// Opening a FIFO for reading waited for a writer that never came: these calls hung.
TEST_F(HostileInput, AFifoIsRefusedWithoutWaitingForAWriter) {
    for (const char* name : {"scan.pcd", "mesh.obj", "scene.json"}) {
        const std::filesystem::path path = fifo(name);
        EXPECT_NE(refusal([&] { const InputFile file(path); }, path).find("not a regular file (a FIFO)"), std::string::npos);
        EXPECT_NE(refusal([&] { read_cloud(path); }, path).find("not a regular file"), std::string::npos);
        EXPECT_NE(refusal([&] { read_mesh(path); }, path).find("not a regular file"), std::string::npos);
        EXPECT_NE(refusal([&] { read_json_file<nlohmann::json>(path); }, path).find("not a regular file"),
                  std::string::npos);
    }
}

TEST_F(HostileInput, DevicesAndDirectoriesAreRefusedByName) {
    // /dev/zero has no end: reading it ran until std::bad_alloc.
    EXPECT_NE(refusal([] { read_cloud("/dev/zero"); }, "/dev/zero").find("/dev/zero: not a regular file (a device)"),
              std::string::npos);
    EXPECT_NE(refusal([&] { read_cloud(dir_); }, dir_).find(dir_.string() + ": is a directory"), std::string::npos);
    const std::filesystem::path absent = dir_ / "absent.pcd";
    EXPECT_NE(refusal([&] { const InputFile file(absent); }, absent).find("cannot open"), std::string::npos);
}

TEST_F(HostileInput, CloudsBeyondThePointLimitAreRefusedBeforeAllocating) {
    // Headers that claim more than kDefaultMaxPoints: each is refused for the limit before its
    // data (which is not there) is looked at.
    const std::string count = std::to_string(kDefaultMaxPoints + 1);
    const std::filesystem::path pcd = write(
        "huge.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + count + "\nDATA binary_compressed\n");
    EXPECT_NE(refusal([&] { read_cloud(pcd); }, pcd).find("claims " + count + " points, more than the limit of 20000000"),
              std::string::npos);
    const std::filesystem::path ply = write("huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex " + count +
                                                            "\nproperty float x\nproperty float y\nproperty float z\nend_header\n");
    EXPECT_NE(refusal([&] { read_cloud(ply); }, ply).find("more than the limit of 20000000 points"), std::string::npos);

    // The limit is the caller's to set; every reader honours it.
    const ReadOptions two{2};
    const std::string three_points = "0 0 0\n1 0 0\n0 1 0\n";
    EXPECT_NE(refusal([&] { parse_xyz(bytes_of(three_points), "three.xyz", two); }, "three.xyz")
                  .find("XYZ line 3: more than the limit of 2 points"),
              std::string::npos);
    const std::string pcd_three = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nDATA ascii\n" + three_points;
    EXPECT_NE(refusal([&] { parse_pcd(bytes_of(pcd_three), "three.pcd", two); }, "three.pcd").find("limit of 2"),
              std::string::npos);
    EXPECT_EQ(parse_pcd(bytes_of(pcd_three), "three.pcd", ReadOptions{3}).cloud.size(), 3u);
    const std::string ply_three = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                  "property float z\nend_header\n" + three_points;
    EXPECT_NE(refusal([&] { parse_ply(bytes_of(ply_three), "three.ply", two); }, "three.ply").find("limit of 2"),
              std::string::npos);
}

TEST(HostileXyz, AThirtyMillionColumnLineIsRefusedAtTheColumnLimit) {
    // 30 M columns once took 2.1 GB; 4097 show the bound without the size.
    std::string line = "0";
    for (int c = 1; c <= 4096; ++c) line += " 0";
    EXPECT_NE(refusal([&] { parse_xyz(bytes_of(line + "\n"), "wide.xyz"); }, "wide.xyz")
                  .find("XYZ line 1 has more than 4096 columns"),
              std::string::npos);
}

// VIEWPOINT NaN 0 0 1 0 0 0 was read as given, and detect then blamed --sensor-pose.
TEST(HostileViewpoint, NonFiniteOrZeroViewpointsAreRefusedNamingTheValue) {
    auto pcd = [](const std::string& viewpoint) {
        return "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nVIEWPOINT " + viewpoint +
               "\nDATA ascii\n0 0 0\n";
    };
    EXPECT_NE(refusal([&] { parse_pcd(bytes_of(pcd("nan 0 0 1 0 0 0")), "v.pcd"); }, "v.pcd")
                  .find("VIEWPOINT origin x is not finite: 'nan'"),
              std::string::npos);
    EXPECT_NE(refusal([&] { parse_pcd(bytes_of(pcd("0 0 0 1 inf 0 0")), "v.pcd"); }, "v.pcd")
                  .find("VIEWPOINT orientation x is not finite"),
              std::string::npos);
    EXPECT_NE(refusal([&] { parse_pcd(bytes_of(pcd("0 0 0 0 0 0 0")), "v.pcd"); }, "v.pcd")
                  .find("VIEWPOINT orientation is the zero quaternion"),
              std::string::npos);
    EXPECT_NE(refusal([&] { parse_pcd(bytes_of(pcd("0 0 0 1 0 0")), "v.pcd"); }, "v.pcd").find("needs 7 numbers"),
              std::string::npos);
    const std::string ply = "ply\nformat ascii 1.0\ncomment vpod viewpoint 0 0 0 0 0 0 0\nelement vertex 1\n"
                            "property float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
    EXPECT_NE(refusal([&] { parse_ply(bytes_of(ply), "v.ply"); }, "v.ply")
                  .find("PLY comment 'vpod viewpoint': orientation is the zero quaternion"),
              std::string::npos);
}

/// A PCD of F8 coordinates (ascii, so that the values are exact in the text).
std::string utm_pcd(const std::vector<Eigen::Vector3d>& points, const std::string& viewpoint) {
    std::string text = "FIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + std::to_string(points.size()) +
                       "\nVIEWPOINT " + viewpoint + "\nDATA ascii\n";
    char line[128];
    for (const Eigen::Vector3d& p : points) {
        std::snprintf(line, sizeof line, "%.3f %.3f %.3f\n", p.x(), p.y(), p.z());
        text += line;
    }
    return text;
}

// UTM-sized F8 coordinates were rounded to float (0.03 m at a northing of 5.4e6): detect was
// 45 times slower and found nothing. They are recentred, and written back where they were.
TEST(HostileDoubles, LargeDoubleCoordinatesAreRecentredAndWrittenBack) {
    const std::vector<Eigen::Vector3d> points = {
        {512345.678, 5401234.567, 101.25}, {512347.001, 5401236.002, 102.5}, {512344.5, 5401233.25, 100.0}};
    const std::string text = utm_pcd(points, "512346 5401235 101.5 1 0 0 0");
    const CloudFile read = parse_pcd(bytes_of(text), "utm.pcd");
    const PointCloud& cloud = read.cloud;
    EXPECT_EQ(cloud.origin_offset, Eigen::Vector3d(512346, 5401235, 0));  // z is small: left as it is
    for (std::size_t i = 0; i < points.size(); ++i)
        EXPECT_LT((cloud.points.col(static_cast<Eigen::Index>(i)).cast<double>() + cloud.origin_offset - points[i])
                      .cwiseAbs()
                      .maxCoeff(),
                  1e-5)
            << "point " << i;
    EXPECT_EQ(cloud.viewpoint.origin, Eigen::Vector3d(0, 0, 101.5));

    for (CloudFormat format : {CloudFormat::PcdBinary, CloudFormat::PcdCompressed, CloudFormat::PcdAscii,
                               CloudFormat::PlyBinary, CloudFormat::PlyAscii, CloudFormat::Xyz}) {
        const std::string written = encode_cloud(cloud, format);
        const CloudFile again = format == CloudFormat::Xyz   ? parse_xyz(bytes_of(written), "again.xyz")
                                : format >= CloudFormat::PlyBinary ? parse_ply(bytes_of(written), "again.ply")
                                                                   : parse_pcd(bytes_of(written), "again.pcd");
        SCOPED_TRACE(std::string(format_name(format)));
        EXPECT_EQ(again.cloud.origin_offset, cloud.origin_offset);
        test::expect_same_bits(cloud.points, again.cloud.points);
        if (format != CloudFormat::Xyz) {
            EXPECT_EQ(again.cloud.viewpoint.origin, cloud.viewpoint.origin);
        }
    }
}

TEST(HostileDoubles, DoublesSpanningMoreThanFloatKeepsToAMillimetreAreRefused) {
    // Recentred on 20000, the first x still loses 0.95 mm.
    const std::string text = utm_pcd({{0.001, 0, 0}, {40000.123, 0, 0}, {12345.678, 0, 0}}, "0 0 0 1 0 0 0");
    EXPECT_NE(refusal([&] { parse_pcd(bytes_of(text), "wide.pcd"); }, "wide.pcd")
                  .find("double field 'x' spans 0.001 to 40000.123: vpod holds coordinates as float"),
              std::string::npos);
    EXPECT_NE(refusal([&] { parse_pcd(bytes_of(utm_pcd({{1e39, 0, 0}}, "0 0 0 1 0 0 0")), "huge.pcd"); }, "huge.pcd")
                  .find("point 0: double field 'x' holds 1e+39, beyond float's range"),
              std::string::npos);
    // Doubles float holds to half a millimetre, large or not, are read as before, not recentred.
    EXPECT_TRUE(parse_pcd(bytes_of(utm_pcd({{8000.001, -3, 1}}, "0 0 0 1 0 0 0")), "near.pcd").cloud.origin_offset.isZero());
    EXPECT_TRUE(parse_pcd(bytes_of(utm_pcd({{512344.5, std::ldexp(1.0, 100), 1}}, "0 0 0 1 0 0 0")), "exact.pcd").cloud.origin_offset.isZero());
}

TEST(HostileDoubles, XyzTextCoordinatesAreRecentredToo) {
    const CloudFile read = parse_xyz(bytes_of("512345.678 5401234.567 1.5\n512346.5 5401235.25 2\n"), "utm.xyz");
    EXPECT_EQ(read.cloud.origin_offset, Eigen::Vector3d(512346, 5401235, 0));
    EXPECT_NEAR(read.cloud.points(0, 0), -0.322f, 1e-5f);
    EXPECT_NEAR(read.cloud.points(1, 0), -0.433f, 1e-5f);
}

TEST(HostileJson, DeepNestingIsRefusedBeforeParsing) {
    const std::string deep = std::string(100000, '[') + std::string(100000, ']');
    EXPECT_TRUE(json_nests_deeper_than(deep, kMaxJsonDepth));
    EXPECT_NE(refusal([&] { parse_json_bounded<nlohmann::json>(deep, "deep.json"); }, "deep.json")
                  .find("deep.json: JSON nests deeper than 64"),
              std::string::npos);
    // Brackets in strings are text, escaped quotes do not end a string.
    EXPECT_FALSE(json_nests_deeper_than("{\"a\": \"[[[[\\\"[[[[\"}", 1));
    EXPECT_TRUE(json_nests_deeper_than("[[1]]", 1));
    EXPECT_EQ(parse_json_bounded<nlohmann::json>("{\"a\": [[1]]}", "ok.json")["a"][0][0], 1);
}

TEST(HostileJson, NumberOverflowNamesTheFile) {
    EXPECT_NE(refusal([] { parse_json_bounded<nlohmann::json>("{\"x\": 1e400}", "big.json"); }, "big.json")
                  .find("big.json: not valid JSON"),
              std::string::npos);
}

}  // namespace
}  // namespace vpod
