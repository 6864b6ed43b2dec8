// Reads the PCL-written clouds in data/pcl and checks every value against
// tests/data/pcl_reference.json. That fixture comes from tests/oracle/pcd_reference.py, a decoder
// that shares no code with ours, so agreement means our reader is right, not merely unchanged.

#include "vpod/io/cloud_io.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <bit>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using nlohmann::json;

// The fixture hashes each field's little-endian bytes; re-encoding native values must match that.
static_assert(std::endian::native == std::endian::little);

const std::filesystem::path kPclDir = std::filesystem::path(VPOD_DATA_DIR) / "pcl";
const std::filesystem::path kFixturePath = std::filesystem::path(VPOD_TEST_DATA_DIR) / "pcl_reference.json";

const json& fixture() {
    static const json loaded = [] {
        std::ifstream in(kFixturePath);
        return in ? json::parse(in, nullptr, false) : json();
    }();
    return loaded;
}

// An unreadable fixture yields no file names, which GoogleTest reports as a failing, uninstantiated suite.
std::vector<std::string> fixture_file_names() {
    std::vector<std::string> names;
    if (fixture().is_object())
        for (const auto& [name, entry] : fixture().items()) names.push_back(name);
    return names;
}

vpod::CloudFormat format_of_encoding(const std::string& encoding) {
    if (encoding == "ascii") return vpod::CloudFormat::PcdAscii;
    if (encoding == "binary") return vpod::CloudFormat::PcdBinary;
    if (encoding == "binary_compressed") return vpod::CloudFormat::PcdCompressed;
    throw std::invalid_argument("fixture names an unknown PCD encoding: " + encoding);
}

class Fnv1a64 {
public:
    void add(const void* data, std::size_t size) {
        const auto* bytes = static_cast<const unsigned char*>(data);
        for (std::size_t i = 0; i < size; ++i) state_ = (state_ ^ bytes[i]) * 0x100000001b3u;
    }

    std::string hex() const {
        char text[17];
        std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(state_));
        return text;
    }

private:
    std::uint64_t state_ = 0xcbf29ce484222325u;
};

/// Feeds `value` to the hash as the element type the file declares for `field`.
template <class Value>
void add_as_declared(Fnv1a64& hash, Value value, const vpod::FieldInfo& field) {
    auto add = [&](auto element) { hash.add(&element, sizeof element); };
    switch (field.kind) {
        case vpod::ScalarKind::Float:
            if (field.size == 8) add(static_cast<double>(value));
            else add(static_cast<float>(value));
            return;
        case vpod::ScalarKind::Signed:
            switch (field.size) {
                case 1: add(static_cast<std::int8_t>(value)); return;
                case 2: add(static_cast<std::int16_t>(value)); return;
                case 4: add(static_cast<std::int32_t>(value)); return;
                default: add(static_cast<std::int64_t>(value)); return;
            }
        case vpod::ScalarKind::Unsigned:
            switch (field.size) {
                case 1: add(static_cast<std::uint8_t>(value)); return;
                case 2: add(static_cast<std::uint16_t>(value)); return;
                case 4: add(static_cast<std::uint32_t>(value)); return;
                default: add(static_cast<std::uint64_t>(value)); return;
            }
    }
}

/// The FNV-1a hash of the bytes the file would hold for `field`, rebuilt from our decoded cloud; a
/// description of what is missing when the cloud has no channel for it.
std::string field_hash_from_cloud(const vpod::PointCloud& cloud, const vpod::FieldInfo& field) {
    const std::size_t n = cloud.size();
    Fnv1a64 hash;
    auto hash_row = [&](const Eigen::Matrix3Xf& matrix, Eigen::Index row, const char* channel) {
        if (static_cast<std::size_t>(matrix.cols()) != n) return std::string("cloud has no ") + channel;
        for (Eigen::Index i = 0; i < matrix.cols(); ++i) add_as_declared(hash, matrix(row, i), field);
        return hash.hex();
    };
    auto hash_vector = [&](const auto& values, const char* channel) {
        if (values.size() != n) return std::string("cloud has no ") + channel;
        for (const auto value : values) add_as_declared(hash, value, field);
        return hash.hex();
    };

    const std::string& name = field.name;
    if (field.count != 1 && (name == "x" || name == "y" || name == "z"))
        return "field " + name + " has COUNT " + std::to_string(field.count);
    if (name == "x") return hash_row(cloud.points, 0, "points");
    if (name == "y") return hash_row(cloud.points, 1, "points");
    if (name == "z") return hash_row(cloud.points, 2, "points");
    if (field.count == 1) {
        if (name == "normal_x") return hash_row(cloud.normals, 0, "normals");
        if (name == "normal_y") return hash_row(cloud.normals, 1, "normals");
        if (name == "normal_z") return hash_row(cloud.normals, 2, "normals");
        if (name == "curvature") return hash_vector(cloud.curvature, "curvature");
        if (name == "intensity") return hash_vector(cloud.intensity, "intensity");
        if (name == "label") return hash_vector(cloud.label, "label");
        if ((name == "rgb" || name == "rgba") && field.size == 4) {
            // PCL stores packed colour bits under TYPE F as well as U: the bits are the value.
            if (cloud.rgba.size() != n) return "cloud has no rgba";
            for (const std::uint32_t bits : cloud.rgba) hash.add(&bits, sizeof bits);
            return hash.hex();
        }
    }
    for (const vpod::ExtraField& extra : cloud.extra_fields)
        if (extra.info.name == name) {
            hash.add(extra.values.data(), extra.values.size());
            return hash.hex();
        }
    return "cloud has no extra field " + name;
}

bool is_valid(const vpod::PointCloud& cloud, Eigen::Index i) {
    return !cloud.points.col(i).hasNaN();
}

// GoogleTest rounds the doubles it prints, so a mismatch names both to full precision itself.
void expect_point_eq(const Eigen::Vector3f& ours, const json& expected, const char* what) {
    ASSERT_EQ(expected.size(), 3u) << what;
    for (Eigen::Index axis = 0; axis < 3; ++axis) {
        const double reference = expected[axis].get<double>();
        EXPECT_EQ(static_cast<double>(ours[axis]), reference)
            << what << " axis " << axis << std::setprecision(17) << ": ours " << ours[axis] << ", reference "
            << reference;
    }
}

class SharedPclCloud : public testing::TestWithParam<std::string> {
protected:
    void SetUp() override {
        expected_ = fixture().at(GetParam());
        file_ = vpod::read_cloud_file(kPclDir / GetParam());
    }

    json expected_;
    vpod::CloudFile file_;
};

TEST_P(SharedPclCloud, HeaderMatches) {
    EXPECT_EQ(file_.format, format_of_encoding(expected_.at("encoding").get<std::string>()));
    const json& fields = expected_.at("fields");
    ASSERT_EQ(file_.fields.size(), fields.size());
    for (std::size_t f = 0; f < fields.size(); ++f) {
        SCOPED_TRACE("field " + std::to_string(f));
        EXPECT_EQ(file_.fields[f].name, fields[f].at("name").get<std::string>());
        EXPECT_EQ(std::string(1, static_cast<char>(file_.fields[f].kind)),
                  fields[f].at("type").get<std::string>());
        EXPECT_EQ(file_.fields[f].size, fields[f].at("size").get<unsigned>());
        EXPECT_EQ(file_.fields[f].count, fields[f].at("count").get<std::uint32_t>());
    }
    EXPECT_EQ(file_.cloud.width, expected_.at("width").get<std::uint32_t>());
    EXPECT_EQ(file_.cloud.height, expected_.at("height").get<std::uint32_t>());
    EXPECT_EQ(file_.cloud.size(), expected_.at("points").get<std::size_t>());
    EXPECT_EQ(file_.cloud.inconsistency(), "");
}

TEST_P(SharedPclCloud, ViewpointMatches) {
    const vpod::Viewpoint& viewpoint = file_.cloud.viewpoint;
    const std::vector<double> ours = {viewpoint.origin.x(),      viewpoint.origin.y(),
                                      viewpoint.origin.z(),      viewpoint.orientation.w(),
                                      viewpoint.orientation.x(), viewpoint.orientation.y(),
                                      viewpoint.orientation.z()};
    EXPECT_EQ(ours, expected_.at("viewpoint").get<std::vector<double>>());
}

TEST_P(SharedPclCloud, InvalidPointCountMatches) {
    EXPECT_EQ(file_.cloud.invalid_point_count(), expected_.at("invalid_points").get<std::size_t>());
}

TEST_P(SharedPclCloud, ValidPointExtentsMatch) {
    const vpod::PointCloud& cloud = file_.cloud;
    std::optional<Eigen::Index> first_valid, last_valid;
    constexpr float kInfinity = std::numeric_limits<float>::infinity();
    Eigen::Vector3f low = Eigen::Vector3f::Constant(kInfinity), high = Eigen::Vector3f::Constant(-kInfinity);
    for (Eigen::Index i = 0; i < cloud.points.cols(); ++i) {
        if (!is_valid(cloud, i)) continue;
        if (!first_valid) first_valid = i;
        last_valid = i;
        low = low.cwiseMin(cloud.points.col(i));
        high = high.cwiseMax(cloud.points.col(i));
    }
    ASSERT_EQ(first_valid.has_value(), expected_.contains("first_valid"));
    if (!first_valid) return;
    expect_point_eq(low, expected_.at("bbox_min"), "bounding box minimum");
    expect_point_eq(high, expected_.at("bbox_max"), "bounding box maximum");
    expect_point_eq(cloud.points.col(*first_valid), expected_.at("first_valid"), "first valid point");
    expect_point_eq(cloud.points.col(*last_valid), expected_.at("last_valid"), "last valid point");
}

TEST_P(SharedPclCloud, EveryFieldHashMatches) {
    const json& hashes = expected_.at("field_fnv1a64");
    ASSERT_EQ(hashes.size(), file_.fields.size());
    for (const vpod::FieldInfo& field : file_.fields)
        EXPECT_EQ(field_hash_from_cloud(file_.cloud, field), hashes.at(field.name).get<std::string>())
            << "field " << field.name;
}

std::string test_name_of_file(const testing::TestParamInfo<std::string>& info) {
    std::string name = info.param;
    for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    return name;
}

INSTANTIATE_TEST_SUITE_P(PclData, SharedPclCloud, testing::ValuesIn(fixture_file_names()), test_name_of_file);

// A cloud added to data/pcl without regenerating the fixture would otherwise go untested.
TEST(SharedPclFixture, CoversEveryPclFile) {
    ASSERT_TRUE(fixture().is_object()) << "cannot read " << kFixturePath;
    for (const auto& entry : std::filesystem::directory_iterator(kPclDir)) {
        if (entry.path().extension() != ".pcd") continue;
        EXPECT_TRUE(fixture().contains(entry.path().filename().string()))
            << entry.path().filename() << " is missing from " << kFixturePath
            << "; run tests/oracle/pcd_reference.py";
    }
}

}  // namespace
