// PCL 1.13 as the oracle for vpod's cloud files: every value vpod reads from a PCD file must be the
// value PCL reads from it, and every file vpod writes (PCD, PLY) must load in PCL with vpod's values,
// bit for bit, ascii included.

#include "vpod/io/cloud_io.hpp"
#include "vpod/io/error.hpp"
#include "vpod/io/point_cloud.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace {

namespace fs = std::filesystem;

const fs::path kPclDataDir = fs::path(VPOD_DATA_DIR) / "pcl";
constexpr std::uint32_t kAllColourBits = 0xffffffffu;
constexpr std::size_t kVfhBins = 308;

// ---------------------------------------------------------------------------------------------
// Comparing values

/// NaN payloads are not part of the contract (ascii "nan" has none), every other bit is.
bool same_float(float a, float b) {
    return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b) ||
           (std::isnan(a) && std::isnan(b));
}

bool same_double(double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b) ||
           (std::isnan(a) && std::isnan(b));
}

std::string describe(float value) {
    std::ostringstream out;
    out << std::hexfloat << value << std::defaultfloat << " (" << value << ", bits 0x" << std::hex
        << std::bit_cast<std::uint32_t>(value) << ")";
    return out.str();
}

std::string describe(double value) {
    std::ostringstream out;
    out << std::hexfloat << value << std::defaultfloat << " (" << value << ")";
    return out.str();
}

std::string describe_bits(std::uint32_t value) {
    std::ostringstream out;
    out << "0x" << std::hex << value;
    return out.str();
}

/// Counts disagreeing values and keeps the first few, so that a broken reader reports a readable
/// summary instead of a failure per point.
class Disagreements {
public:
    void note(const std::string& what) {
        if (count_ < kExamplesKept) examples_ += "\n    " + what;
        ++count_;
    }
    void float_value(std::size_t point, std::string_view field, float vpod_value, float pcl_value) {
        if (!same_float(vpod_value, pcl_value))
            note(at(point, field) + ": vpod " + describe(vpod_value) + ", PCL " + describe(pcl_value));
    }
    void bits(std::size_t point, std::string_view field, std::uint32_t vpod_value, std::uint32_t pcl_value,
              std::uint32_t mask = kAllColourBits) {
        if (((vpod_value ^ pcl_value) & mask) != 0)
            note(at(point, field) + ": vpod " + describe_bits(vpod_value) + ", PCL " +
                 describe_bits(pcl_value));
    }
    void expect_none(std::string_view context) const {
        EXPECT_EQ(count_, 0u) << context << ": " << count_ << " values disagree, the first:" << examples_;
    }

private:
    static std::string at(std::size_t point, std::string_view field) {
        return "point " + std::to_string(point) + " field " + std::string(field);
    }

    static constexpr std::size_t kExamplesKept = 6;
    std::size_t count_ = 0;
    std::string examples_;
};

// ---------------------------------------------------------------------------------------------
// PCL's untyped cloud (PCLPointCloud2) against vpod's channels

std::optional<std::uint8_t> pcl_datatype(const vpod::FieldInfo& field) {
    using F = pcl::PCLPointField;
    switch (field.kind) {
        case vpod::ScalarKind::Float:
            if (field.size == 4) return F::FLOAT32;
            if (field.size == 8) return F::FLOAT64;
            return std::nullopt;
        case vpod::ScalarKind::Signed:
            switch (field.size) {
                case 1: return F::INT8;
                case 2: return F::INT16;
                case 4: return F::INT32;
                case 8: return F::INT64;
            }
            return std::nullopt;
        case vpod::ScalarKind::Unsigned:
            switch (field.size) {
                case 1: return F::UINT8;
                case 2: return F::UINT16;
                case 4: return F::UINT32;
                case 8: return F::UINT64;
            }
            return std::nullopt;
    }
    return std::nullopt;
}

/// Reads one PCL element of `datatype` and converts it as vpod's readers do (static_cast).
template <class Destination>
Destination load_pcl_element(const std::uint8_t* element, std::uint8_t datatype) {
    auto as = [element]<class Source>(Source) {
        Source value;
        std::memcpy(&value, element, sizeof value);
        return static_cast<Destination>(value);
    };
    using F = pcl::PCLPointField;
    switch (datatype) {
        case F::INT8: return as(std::int8_t{});
        case F::UINT8: return as(std::uint8_t{});
        case F::INT16: return as(std::int16_t{});
        case F::UINT16: return as(std::uint16_t{});
        case F::INT32: return as(std::int32_t{});
        case F::UINT32: return as(std::uint32_t{});
        case F::INT64: return as(std::int64_t{});
        case F::UINT64: return as(std::uint64_t{});
        case F::FLOAT32: return as(float{});
        case F::FLOAT64: return as(double{});
        default:
            ADD_FAILURE() << "PCL datatype " << int{datatype} << " is not a number type";
            return Destination{};
    }
}

template <class T>
T load(const std::byte* source) {
    T value;
    std::memcpy(&value, source, sizeof value);
    return value;
}

enum class ValueType { Float, ColourBits, Uint32, Raw };

/// Where vpod keeps the values of one field: element 0 of point i at first + i * stride.
struct VpodChannel {
    ValueType type = ValueType::Float;
    const std::byte* first = nullptr;
    std::size_t stride = 0;
    vpod::FieldInfo raw_info;  ///< for Raw: the element type and count vpod kept
};

std::optional<VpodChannel> vpod_channel(const vpod::PointCloud& cloud, std::string_view name) {
    auto bytes = [](const auto* values) {
        return reinterpret_cast<const std::byte*>(values);
    };
    constexpr std::array<std::string_view, 3> axes = {"x", "y", "z"};
    constexpr std::array<std::string_view, 3> normal_axes = {"normal_x", "normal_y", "normal_z"};
    for (std::size_t axis = 0; axis < 3; ++axis) {
        if (name == axes[axis])
            return VpodChannel{ValueType::Float, bytes(cloud.points.data() + axis), 3 * sizeof(float), {}};
        if (name == normal_axes[axis] && cloud.has_normals())
            return VpodChannel{ValueType::Float, bytes(cloud.normals.data() + axis), 3 * sizeof(float), {}};
    }
    if (name == "curvature" && cloud.has_curvature())
        return VpodChannel{ValueType::Float, bytes(cloud.curvature.data()), sizeof(float), {}};
    if ((name == "rgb" || name == "rgba") && cloud.has_rgba() && (name == "rgba") == cloud.rgba_has_alpha)
        return VpodChannel{ValueType::ColourBits, bytes(cloud.rgba.data()), sizeof(std::uint32_t), {}};
    if (name == "intensity" && cloud.has_intensity())
        return VpodChannel{ValueType::Float, bytes(cloud.intensity.data()), sizeof(float), {}};
    if (name == "label" && cloud.has_label())
        return VpodChannel{ValueType::Uint32, bytes(cloud.label.data()), sizeof(std::uint32_t), {}};
    for (const vpod::ExtraField& extra : cloud.extra_fields)
        if (extra.info.name == name)
            return VpodChannel{ValueType::Raw, extra.values.data(),
                               std::size_t{extra.info.size} * extra.info.count, extra.info};
    return std::nullopt;
}

std::size_t vpod_channel_count(const vpod::PointCloud& cloud) {
    return 3 + (cloud.has_normals() ? 3 : 0) + (cloud.has_curvature() ? 1 : 0) + (cloud.has_rgba() ? 1 : 0) +
           (cloud.has_intensity() ? 1 : 0) + (cloud.has_label() ? 1 : 0) + cloud.extra_fields.size();
}

void compare_field(const vpod::PointCloud& cloud, const pcl::PCLPointCloud2& blob,
                   const pcl::PCLPointField& field, const VpodChannel& channel, std::uint32_t colour_mask,
                   Disagreements& disagreements) {
    const auto element_size = static_cast<std::size_t>(pcl::getFieldSize(field.datatype));
    const std::uint32_t elements = channel.type == ValueType::Raw ? channel.raw_info.count : 1;
    if (field.count != elements) {
        disagreements.note("field " + field.name + ": vpod has " + std::to_string(elements) +
                           " elements, PCL " + std::to_string(field.count));
        return;
    }
    if (channel.type == ValueType::Raw && pcl_datatype(channel.raw_info) != field.datatype) {
        disagreements.note("field " + field.name + ": vpod keeps another element type than PCL's datatype " +
                           std::to_string(field.datatype));
        return;
    }
    if (channel.type == ValueType::ColourBits && element_size != 4) {
        disagreements.note("field " + field.name + ": PCL's colour has " + std::to_string(element_size) +
                           " bytes");
        return;
    }
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const std::uint8_t* pcl_point = blob.data.data() + i * blob.point_step + field.offset;
        const std::byte* vpod_point = channel.first + i * channel.stride;
        for (std::uint32_t e = 0; e < elements; ++e) {
            const std::uint8_t* pcl_element = pcl_point + e * element_size;
            const std::byte* vpod_element = vpod_point + e * element_size;
            const std::string name = elements == 1 ? field.name : field.name + "[" + std::to_string(e) + "]";
            switch (channel.type) {
                case ValueType::Float:
                    disagreements.float_value(i, name, load<float>(vpod_element),
                                              load_pcl_element<float>(pcl_element, field.datatype));
                    break;
                case ValueType::ColourBits:
                    disagreements.bits(
                        i, name, load<std::uint32_t>(vpod_element),
                        load_pcl_element<std::uint32_t>(pcl_element, pcl::PCLPointField::UINT32),
                        colour_mask);
                    break;
                case ValueType::Uint32:
                    disagreements.bits(i, name, load<std::uint32_t>(vpod_element),
                                       load_pcl_element<std::uint32_t>(pcl_element, field.datatype));
                    break;
                case ValueType::Raw:
                    if (field.datatype == pcl::PCLPointField::FLOAT32) {
                        disagreements.float_value(i, name, load<float>(vpod_element),
                                                  load_pcl_element<float>(pcl_element, field.datatype));
                    } else if (field.datatype == pcl::PCLPointField::FLOAT64) {
                        const auto vpod_value = load<double>(vpod_element);
                        const auto pcl_value = load_pcl_element<double>(pcl_element, field.datatype);
                        if (!same_double(vpod_value, pcl_value))
                            disagreements.note("point " + std::to_string(i) + " field " + name + ": vpod " +
                                               describe(vpod_value) + ", PCL " + describe(pcl_value));
                    } else if (std::memcmp(vpod_element, pcl_element, element_size) != 0) {
                        disagreements.note("point " + std::to_string(i) + " field " + name +
                                           ": the bytes differ");
                    }
                    break;
            }
        }
    }
}

/// Every field PCL read (bar `_` padding) must be a vpod channel with the same values at every
/// point, and vpod must have no channel PCL lacks. `colour_mask` selects the colour bits that must
/// agree (PCL's PLY reader leaves alpha zero for rgb).
void expect_cloud_equals_blob(const vpod::PointCloud& cloud, const pcl::PCLPointCloud2& blob,
                              std::uint32_t colour_mask = kAllColourBits) {
    ASSERT_EQ(cloud.size(), std::size_t{blob.width} * blob.height);
    ASSERT_GE(blob.data.size(), cloud.size() * blob.point_step);
    EXPECT_EQ(cloud.width, blob.width);
    EXPECT_EQ(cloud.height, blob.height);
    std::size_t matched_channels = 0;
    for (const pcl::PCLPointField& field : blob.fields) {
        if (field.name == "_") continue;
        const std::optional<VpodChannel> channel = vpod_channel(cloud, field.name);
        if (!channel) {
            ADD_FAILURE() << "vpod has no channel for PCL's field '" << field.name << "'";
            continue;
        }
        ++matched_channels;
        Disagreements disagreements;
        compare_field(cloud, blob, field, *channel, colour_mask, disagreements);
        disagreements.expect_none("field '" + field.name + "'");
    }
    EXPECT_EQ(matched_channels, vpod_channel_count(cloud)) << "vpod has channels that PCL did not read";
}

/// The fields as the file declared them, padding aside: names, element types and counts.
void expect_same_field_list(std::span<const vpod::FieldInfo> vpod_fields,
                            const std::vector<pcl::PCLPointField>& pcl_fields) {
    std::vector<std::string> vpod_list, pcl_list;
    for (const vpod::FieldInfo& field : vpod_fields) {
        if (field.name == "_") continue;
        const std::optional<std::uint8_t> datatype = pcl_datatype(field);
        vpod_list.push_back(field.name + " type " + std::to_string(datatype.value_or(0)) + " count " +
                            std::to_string(field.count));
    }
    for (const pcl::PCLPointField& field : pcl_fields) {
        if (field.name == "_") continue;
        pcl_list.push_back(field.name + " type " + std::to_string(field.datatype) + " count " +
                           std::to_string(field.count));
    }
    EXPECT_EQ(vpod_list, pcl_list);
}

/// PCL keeps the viewpoint in floats; vpod's doubles must round to exactly those floats.
void expect_same_viewpoint(const vpod::Viewpoint& viewpoint, const Eigen::Vector4f& origin,
                           const Eigen::Quaternionf& orientation) {
    Disagreements disagreements;
    const Eigen::Quaterniond& q = viewpoint.orientation;
    const std::array<std::pair<double, float>, 7> pairs = {{{viewpoint.origin.x(), origin.x()},
                                                            {viewpoint.origin.y(), origin.y()},
                                                            {viewpoint.origin.z(), origin.z()},
                                                            {q.w(), orientation.w()},
                                                            {q.x(), orientation.x()},
                                                            {q.y(), orientation.y()},
                                                            {q.z(), orientation.z()}}};
    constexpr std::array<std::string_view, 7> names = {"tx", "ty", "tz", "qw", "qx", "qy", "qz"};
    for (std::size_t i = 0; i < pairs.size(); ++i)
        disagreements.float_value(0, names[i], static_cast<float>(pairs[i].first), pairs[i].second);
    disagreements.expect_none("VIEWPOINT");
    EXPECT_EQ(origin.w(), 0.0f);
}

struct PclBlob {
    pcl::PCLPointCloud2 cloud;
    Eigen::Vector4f origin;
    Eigen::Quaternionf orientation;
};

PclBlob load_pcd_with_pcl(const fs::path& path) {
    PclBlob blob;
    EXPECT_EQ(pcl::io::loadPCDFile(path.string(), blob.cloud, blob.origin, blob.orientation), 0)
        << "PCL cannot load " << path;
    return blob;
}

/// PCDReader's data_type: 0 ascii, 1 binary, 2 binary_compressed.
int pcd_data_type(const fs::path& path) {
    pcl::PCLPointCloud2 header;
    Eigen::Vector4f origin;
    Eigen::Quaternionf orientation;
    int version = 0, data_type = -1;
    unsigned int data_index = 0;
    pcl::PCDReader reader;
    EXPECT_EQ(reader.readHeader(path.string(), header, origin, orientation, version, data_type, data_index),
              0);
    return data_type;
}

int pcd_data_type(vpod::CloudFormat format) {
    switch (format) {
        case vpod::CloudFormat::PcdAscii: return 0;
        case vpod::CloudFormat::PcdBinary: return 1;
        case vpod::CloudFormat::PcdCompressed: return 2;
        default: return -1;
    }
}

// ---------------------------------------------------------------------------------------------
// PCL's typed clouds against vpod's channels

template <class Point>
pcl::PointCloud<Point> load_typed(const fs::path& path) {
    pcl::PointCloud<Point> cloud;
    EXPECT_EQ(pcl::io::loadPCDFile<Point>(path.string(), cloud), 0) << "PCL cannot load " << path;
    return cloud;
}

template <class Point>
void check_xyz(Disagreements& d, const vpod::PointCloud& cloud, std::size_t i, const Point& point) {
    d.float_value(i, "x", cloud.points(0, i), point.x);
    d.float_value(i, "y", cloud.points(1, i), point.y);
    d.float_value(i, "z", cloud.points(2, i), point.z);
}

template <class Point>
void check_normal_and_curvature(Disagreements& d, const vpod::PointCloud& cloud, std::size_t i,
                                const Point& point) {
    d.float_value(i, "normal_x", cloud.normals(0, i), point.normal_x);
    d.float_value(i, "normal_y", cloud.normals(1, i), point.normal_y);
    d.float_value(i, "normal_z", cloud.normals(2, i), point.normal_z);
    d.float_value(i, "curvature", cloud.curvature[i], point.curvature);
}

/// Shape, viewpoint and, through `check_point(disagreements, i, point)`, every point.
template <class Point, class CheckPoint>
void expect_typed_cloud(const vpod::PointCloud& cloud, const pcl::PointCloud<Point>& typed,
                        CheckPoint check_point, bool expect_viewpoint = true) {
    ASSERT_EQ(cloud.size(), typed.size());
    EXPECT_EQ(cloud.width, typed.width);
    EXPECT_EQ(cloud.height, typed.height);
    EXPECT_EQ(typed.is_dense, cloud.invalid_point_count() == 0);
    if (expect_viewpoint)
        expect_same_viewpoint(cloud.viewpoint, typed.sensor_origin_, typed.sensor_orientation_);
    Disagreements disagreements;
    for (std::size_t i = 0; i < cloud.size(); ++i) check_point(disagreements, i, typed[i]);
    disagreements.expect_none("typed cloud");
}

// ---------------------------------------------------------------------------------------------
// Test clouds

/// Deterministic values over many magnitudes, so that the ascii encodings see long mantissas,
/// tiny and huge exponents and both signs.
class ValueSource {
public:
    explicit ValueSource(unsigned seed) : engine_(seed) {}

    float coordinate() {
        const float mantissa = std::uniform_real_distribution<float>(-1.0f, 1.0f)(engine_);
        return std::ldexp(mantissa, std::uniform_int_distribution<int>(-24, 20)(engine_));
    }
    float unit() { return std::uniform_real_distribution<float>(-1.0f, 1.0f)(engine_); }
    float positive() { return std::uniform_real_distribution<float>(0.0f, 1.0f)(engine_); }
    std::uint32_t bits32() { return static_cast<std::uint32_t>(engine_()); }
    std::uint32_t below(std::uint32_t bound) {
        return std::uniform_int_distribution<std::uint32_t>(0, bound - 1)(engine_);
    }

private:
    std::mt19937 engine_;
};

/// Values whose text forms are easy to get wrong: non-terminating binary fractions, -0, values
/// that need all 9 digits, the extremes of the exponent range.
constexpr std::array<float, 12> kAwkwardFloats = {0.1f,     1.0f / 3.0f, -0.0f,      123456.789f,
                                                  1e-30f,   -3e38f,      16777216.f, 0.33333334f,
                                                  -2.5e-8f, 7.0f,        1e10f,      -0.999999f};

vpod::PointCloud make_xyz_cloud(std::size_t n, unsigned seed) {
    ValueSource values(seed);
    vpod::PointCloud cloud = vpod::PointCloud::unorganized(n);
    for (std::size_t i = 0; i < n; ++i)
        for (Eigen::Index axis = 0; axis < 3; ++axis)
            cloud.points(axis, static_cast<Eigen::Index>(i)) = values.coordinate();
    for (std::size_t k = 0; k < kAwkwardFloats.size() && k < 3 * n; ++k)
        cloud.points.data()[k] = kAwkwardFloats[k];
    return cloud;
}

void add_normals_and_curvature(vpod::PointCloud& cloud, unsigned seed) {
    ValueSource values(seed);
    cloud.normals.resize(3, cloud.points.cols());
    for (Eigen::Index i = 0; i < cloud.normals.cols(); ++i) {
        const Eigen::Vector3f normal =
            Eigen::Vector3f(values.unit(), values.unit(), values.unit()).normalized();
        cloud.normals.col(i) = normal;
        cloud.curvature.push_back(values.positive() / 3.0f);
    }
}

void add_colours(vpod::PointCloud& cloud, bool with_alpha, unsigned seed) {
    ValueSource values(seed);
    cloud.rgba_has_alpha = with_alpha;
    for (std::size_t i = 0; i < cloud.size(); ++i)
        cloud.rgba.push_back(with_alpha ? values.bits32() : (0xff000000u | (values.bits32() & 0x00ffffffu)));
}

vpod::PointCloud make_cloud_with_everything(std::size_t n, bool with_alpha) {
    vpod::PointCloud cloud = make_xyz_cloud(n, 101);
    add_normals_and_curvature(cloud, 102);
    add_colours(cloud, with_alpha, 103);
    ValueSource values(104);
    for (std::size_t i = 0; i < n; ++i) {
        cloud.intensity.push_back(values.positive() * 4096.0f);
        cloud.label.push_back(values.below(1000));
    }
    return cloud;
}

/// An RGB-D-like organized cloud: rows of a camera image, with no-return pixels (NaN x, y, z)
/// along the top row and scattered through the image.
vpod::PointCloud make_organized_cloud_with_holes(std::uint32_t width, std::uint32_t height) {
    vpod::PointCloud cloud = make_xyz_cloud(std::size_t{width} * height, 201);
    cloud.width = width;
    cloud.height = height;
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    for (std::uint32_t row = 0; row < height; ++row)
        for (std::uint32_t column = 0; column < width; ++column)
            if (row == 0 || (row * 7 + column * 3) % 11 == 0)
                cloud.points.col(static_cast<Eigen::Index>(row * width + column)).setConstant(nan);
    add_colours(cloud, false, 202);
    return cloud;
}

/// A descriptor-like extra field (308 floats, as VFHSignature308) and a georeferenced viewpoint
/// whose coordinates need more than PCL's 6 printed digits.
vpod::PointCloud make_cloud_with_histogram_and_far_viewpoint(std::size_t n) {
    vpod::PointCloud cloud = make_xyz_cloud(n, 301);
    ValueSource values(302);
    vpod::ExtraField histogram;
    histogram.info = {"vfh", vpod::ScalarKind::Float, 4, static_cast<std::uint32_t>(kVfhBins)};
    histogram.values.resize(n * kVfhBins * sizeof(float));
    for (std::size_t k = 0; k < n * kVfhBins; ++k) {
        const float bin = values.positive() * 100.0f;
        std::memcpy(histogram.values.data() + k * sizeof(float), &bin, sizeof bin);
    }
    cloud.extra_fields.push_back(std::move(histogram));
    cloud.viewpoint.origin = {512345.678, 5401234.5, 231.125};
    cloud.viewpoint.orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1.0, 2.0, 3.0).normalized()));
    return cloud;
}

/// A fresh directory per test, removed afterwards; ctest runs tests in parallel processes.
class TempDir {
public:
    TempDir() {
        static int serial = 0;
        path_ = fs::temp_directory_path() /
                ("vpod_pcd_oracle_" + std::to_string(::getpid()) + "_" + std::to_string(serial++));
        fs::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ignored;
        fs::remove_all(path_, ignored);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    fs::path file(std::string_view name) const { return path_ / name; }

private:
    fs::path path_;
};

std::string test_name_from(std::string_view text) {
    std::string name;
    for (char c : text) name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    return name;
}

std::string read_text(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// ---------------------------------------------------------------------------------------------
// The comparisons themselves must catch a single wrong bit, or every test below proves nothing.

template <class Check>
std::vector<std::string> failures_of(Check check) {
    testing::TestPartResultArray results;
    {
        const testing::ScopedFakeTestPartResultReporter intercept(
            testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &results);
        check();
    }
    std::vector<std::string> messages;
    for (int i = 0; i < results.size(); ++i) messages.emplace_back(results.GetTestPartResult(i).message());
    return messages;
}

TEST(OracleComparison, CatchesOneUlpOneBitAndAMissingChannel) {
    const fs::path office = kPclDataDir / "office1.pcd";
    const PclBlob pcl_file = load_pcd_with_pcl(office);
    const vpod::PointCloud original = vpod::read_cloud(office);
    ASSERT_TRUE(failures_of([&] {
                    expect_cloud_equals_blob(original, pcl_file.cloud);
                }).empty());

    Eigen::Index valid = 0;
    while (valid < original.points.cols() && original.points.col(valid).hasNaN()) ++valid;
    ASSERT_LT(valid, original.points.cols());
    vpod::PointCloud nudged = original;
    nudged.points(2, valid) = std::nextafter(nudged.points(2, valid), 1e9f);
    const std::vector<std::string> z_failures = failures_of([&] {
        expect_cloud_equals_blob(nudged, pcl_file.cloud);
    });
    ASSERT_EQ(z_failures.size(), 1u);
    EXPECT_NE(z_failures[0].find("field 'z': 1 values disagree"), std::string::npos) << z_failures[0];

    vpod::PointCloud recoloured = original;
    recoloured.rgba[7] ^= 0x00000100u;
    EXPECT_EQ(failures_of([&] {
                  expect_cloud_equals_blob(recoloured, pcl_file.cloud);
              }).size(),
              1u);

    vpod::PointCloud colourless = original;
    colourless.rgba.clear();
    EXPECT_EQ(failures_of([&] {
                  expect_cloud_equals_blob(colourless, pcl_file.cloud);
              }).size(),
              1u);

    vpod::PointCloud with_extra_channel = original;
    with_extra_channel.intensity.assign(original.size(), 0.0f);
    EXPECT_EQ(failures_of([&] {
                  expect_cloud_equals_blob(with_extra_channel, pcl_file.cloud);
              }).size(),
              1u);

    vpod::Viewpoint moved = original.viewpoint;
    moved.origin.x() = 1e-3;
    EXPECT_EQ(failures_of([&] {
                  expect_same_viewpoint(moved, pcl_file.origin, pcl_file.orientation);
              }).size(),
              1u);
}

// ---------------------------------------------------------------------------------------------
// a. PCL's own test clouds read by vpod

std::vector<fs::path> pcl_test_clouds() {
    std::vector<fs::path> files;
    for (const fs::directory_entry& entry : fs::directory_iterator(kPclDataDir))
        if (entry.path().extension() == ".pcd") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    return files;
}

TEST(PclTestClouds, AreAllThere) {
    // An empty data folder would otherwise leave the parameterised suite below with no test at all.
    EXPECT_EQ(pcl_test_clouds().size(), 11u);
}

class PclTestCloud : public testing::TestWithParam<fs::path> {};

TEST_P(PclTestCloud, VpodReadsWhatPclReads) {
    const PclBlob pcl_file = load_pcd_with_pcl(GetParam());
    const vpod::CloudFile vpod_file = vpod::read_cloud_file(GetParam());
    EXPECT_EQ(pcd_data_type(vpod_file.format), pcd_data_type(GetParam()));
    expect_same_field_list(vpod_file.fields, pcl_file.cloud.fields);
    expect_cloud_equals_blob(vpod_file.cloud, pcl_file.cloud);
    expect_same_viewpoint(vpod_file.cloud.viewpoint, pcl_file.origin, pcl_file.orientation);
}

INSTANTIATE_TEST_SUITE_P(DataPcl, PclTestCloud, testing::ValuesIn(pcl_test_clouds()),
                         [](const testing::TestParamInfo<fs::path>& info) {
                             return test_name_from(info.param.stem().string());
                         });

// ---------------------------------------------------------------------------------------------
// b. PCD files vpod writes, read by PCL

class VpodPcdInPcl : public testing::TestWithParam<vpod::CloudFormat> {
protected:
    /// Writes `cloud` in the test's encoding and checks that PCL's untyped reader sees the same
    /// encoding, fields, shape, values and viewpoint.
    fs::path write_and_check_blob(const vpod::PointCloud& cloud, std::string_view name) {
        const fs::path path = dir_.file(std::string(name) + ".pcd");
        vpod::write_cloud(path, cloud, GetParam());
        EXPECT_EQ(pcd_data_type(path), pcd_data_type(GetParam()));
        const PclBlob blob = load_pcd_with_pcl(path);
        expect_same_field_list(cloud.fields(), blob.cloud.fields);
        expect_cloud_equals_blob(cloud, blob.cloud);
        expect_same_viewpoint(cloud.viewpoint, blob.origin, blob.orientation);
        return path;
    }

private:
    TempDir dir_;
};

TEST_P(VpodPcdInPcl, XyzOnly) {
    const vpod::PointCloud cloud = make_xyz_cloud(2000, 1);
    const fs::path path = write_and_check_blob(cloud, "xyz");
    expect_typed_cloud(cloud, load_typed<pcl::PointXYZ>(path),
                       [&](Disagreements& d, std::size_t i, const pcl::PointXYZ& p) {
                           check_xyz(d, cloud, i, p);
                       });
}

TEST_P(VpodPcdInPcl, XyzNormalsCurvature) {
    vpod::PointCloud cloud = make_xyz_cloud(2000, 2);
    add_normals_and_curvature(cloud, 3);
    const fs::path path = write_and_check_blob(cloud, "normals");
    expect_typed_cloud(cloud, load_typed<pcl::PointNormal>(path),
                       [&](Disagreements& d, std::size_t i, const pcl::PointNormal& p) {
                           check_xyz(d, cloud, i, p);
                           check_normal_and_curvature(d, cloud, i, p);
                       });
}

TEST_P(VpodPcdInPcl, XyzRgb) {
    vpod::PointCloud cloud = make_xyz_cloud(2000, 4);
    add_colours(cloud, false, 5);
    const fs::path path = write_and_check_blob(cloud, "rgb");
    expect_typed_cloud(cloud, load_typed<pcl::PointXYZRGB>(path),
                       [&](Disagreements& d, std::size_t i, const pcl::PointXYZRGB& p) {
                           check_xyz(d, cloud, i, p);
                           d.bits(i, "rgb", cloud.rgba[i], p.rgba);
                       });
}

TEST_P(VpodPcdInPcl, XyzNormalsRgb) {
    vpod::PointCloud cloud = make_xyz_cloud(2000, 6);
    add_normals_and_curvature(cloud, 7);
    add_colours(cloud, false, 8);
    const fs::path path = write_and_check_blob(cloud, "rgb_normals");
    expect_typed_cloud(cloud, load_typed<pcl::PointXYZRGBNormal>(path),
                       [&](Disagreements& d, std::size_t i, const pcl::PointXYZRGBNormal& p) {
                           check_xyz(d, cloud, i, p);
                           check_normal_and_curvature(d, cloud, i, p);
                           d.bits(i, "rgb", cloud.rgba[i], p.rgba);
                       });
}

TEST_P(VpodPcdInPcl, XyzRgbaIntensityLabel) {
    vpod::PointCloud cloud = make_xyz_cloud(2000, 9);
    add_colours(cloud, true, 10);
    ValueSource values(11);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        cloud.intensity.push_back(values.coordinate());
        cloud.label.push_back(values.bits32());
    }
    const fs::path path = write_and_check_blob(cloud, "rgba_intensity_label");
    // No PCL point type has all three; PointXYZRGBL carries rgba and label, PointXYZI intensity.
    expect_typed_cloud(cloud, load_typed<pcl::PointXYZRGBL>(path),
                       [&](Disagreements& d, std::size_t i, const pcl::PointXYZRGBL& p) {
                           check_xyz(d, cloud, i, p);
                           d.bits(i, "rgba", cloud.rgba[i], p.rgba);
                           d.bits(i, "label", cloud.label[i], p.label);
                       });
    expect_typed_cloud(cloud, load_typed<pcl::PointXYZRGBA>(path),
                       [&](Disagreements& d, std::size_t i, const pcl::PointXYZRGBA& p) {
                           d.bits(i, "rgba", cloud.rgba[i], p.rgba);
                       });
    expect_typed_cloud(cloud, load_typed<pcl::PointXYZI>(path),
                       [&](Disagreements& d, std::size_t i, const pcl::PointXYZI& p) {
                           d.float_value(i, "intensity", cloud.intensity[i], p.intensity);
                       });
}

TEST_P(VpodPcdInPcl, OrganizedWithNoReturnPixels) {
    const vpod::PointCloud cloud = make_organized_cloud_with_holes(160, 120);
    ASSERT_GT(cloud.invalid_point_count(), 160u);
    const fs::path path = write_and_check_blob(cloud, "organized");
    const auto typed = load_typed<pcl::PointXYZRGB>(path);
    EXPECT_TRUE(typed.isOrganized());
    EXPECT_FALSE(typed.is_dense);
    expect_typed_cloud(cloud, typed, [&](Disagreements& d, std::size_t i, const pcl::PointXYZRGB& p) {
        check_xyz(d, cloud, i, p);
        d.bits(i, "rgb", cloud.rgba[i], p.rgba);
    });
    EXPECT_TRUE(std::isnan(typed.at(5, 0).x));
    EXPECT_FALSE(std::isnan(typed.at(1, 1).x));
}

TEST_P(VpodPcdInPcl, HistogramFieldAndFarViewpoint) {
    const vpod::PointCloud cloud = make_cloud_with_histogram_and_far_viewpoint(300);
    const fs::path path = write_and_check_blob(cloud, "vfh");
    const std::byte* histograms = cloud.extra_fields.front().values.data();
    expect_typed_cloud(cloud, load_typed<pcl::VFHSignature308>(path),
                       [&](Disagreements& d, std::size_t i, const pcl::VFHSignature308& p) {
                           for (std::size_t bin = 0; bin < kVfhBins; ++bin)
                               d.float_value(i, "vfh[" + std::to_string(bin) + "]",
                                             load<float>(histograms + (i * kVfhBins + bin) * sizeof(float)),
                                             p.histogram[bin]);
                       });
    const auto xyz = load_typed<pcl::PointXYZ>(path);
    EXPECT_EQ(xyz.sensor_origin_.x(), 512345.678f);
    EXPECT_EQ(xyz.sensor_origin_.y(), 5401234.5f);
}

INSTANTIATE_TEST_SUITE_P(AllPcdEncodings, VpodPcdInPcl,
                         testing::Values(vpod::CloudFormat::PcdAscii, vpod::CloudFormat::PcdBinary,
                                         vpod::CloudFormat::PcdCompressed),
                         [](const testing::TestParamInfo<vpod::CloudFormat>& info) {
                             return test_name_from(vpod::format_name(info.param));
                         });

// ---------------------------------------------------------------------------------------------
// c. PLY files vpod writes, read by PCL

class VpodPlyInPcl : public testing::TestWithParam<vpod::CloudFormat> {
protected:
    void write_and_check(const vpod::PointCloud& cloud, std::string_view name, std::uint32_t colour_mask) {
        const fs::path path = dir_.file(std::string(name) + ".ply");
        vpod::write_cloud(path, cloud, GetParam());
        const bool binary = GetParam() == vpod::CloudFormat::PlyBinary;
        EXPECT_NE(read_text(path).find(binary ? "format binary_little_endian 1.0" : "format ascii 1.0"),
                  std::string::npos);
        pcl::PCLPointCloud2 blob;
        ASSERT_EQ(pcl::io::loadPLYFile(path.string(), blob), 0) << "PCL cannot load " << path;
        expect_cloud_equals_blob(cloud, blob, colour_mask);
    }

private:
    TempDir dir_;
};

TEST_P(VpodPlyInPcl, XyzNormalsRgbIntensityCurvatureLabel) {
    // PCL packs red, green and blue as r << 16 | g << 8 | b and leaves the alpha byte zero.
    write_and_check(make_cloud_with_everything(1500, false), "rgb", 0x00ffffffu);
}

TEST_P(VpodPlyInPcl, XyzNormalsRgbaIntensityCurvatureLabel) {
    write_and_check(make_cloud_with_everything(1500, true), "rgba", kAllColourBits);
}

TEST_P(VpodPlyInPcl, XyzOnly) {
    write_and_check(make_xyz_cloud(1500, 12), "xyz", kAllColourBits);
}

INSTANTIATE_TEST_SUITE_P(BothPlyEncodings, VpodPlyInPcl,
                         testing::Values(vpod::CloudFormat::PlyBinary, vpod::CloudFormat::PlyAscii),
                         [](const testing::TestParamInfo<vpod::CloudFormat>& info) {
                             return test_name_from(vpod::format_name(info.param));
                         });

// ---------------------------------------------------------------------------------------------
// d. PCD files PCL writes, read by vpod

enum class PclWriter { Ascii, Binary, Compressed };

template <class Point>
void save_with_pcl(const fs::path& path, const pcl::PointCloud<Point>& cloud, PclWriter writer) {
    const std::string name = path.string();
    const int status = writer == PclWriter::Ascii    ? pcl::io::savePCDFileASCII(name, cloud)
                       : writer == PclWriter::Binary ? pcl::io::savePCDFileBinary(name, cloud)
                                                     : pcl::io::savePCDFileBinaryCompressed(name, cloud);
    ASSERT_EQ(status, 0) << "PCL cannot write " << path;
}

template <class Point>
void set_far_viewpoint(pcl::PointCloud<Point>& cloud) {
    cloud.sensor_origin_ = Eigen::Vector4f(512345.678f, 5401234.5f, -17.125f, 0.0f);
    cloud.sensor_orientation_ =
        Eigen::Quaternionf(Eigen::AngleAxisf(1.1f, Eigen::Vector3f(0.0f, 0.6f, 0.8f)));
}

template <class Point>
void fill_xyz(pcl::PointCloud<Point>& cloud, ValueSource& values) {
    for (Point& point : cloud) {
        point.x = values.coordinate();
        point.y = values.coordinate();
        point.z = values.coordinate();
    }
    if (!cloud.empty()) {
        cloud[0].x = 1.0f / 3.0f;
        cloud[0].y = -0.0f;
        cloud[0].z = 123456.789f;
    }
}

template <class Point>
void fill_normals(pcl::PointCloud<Point>& cloud, ValueSource& values) {
    for (Point& point : cloud) {
        const Eigen::Vector3f normal =
            Eigen::Vector3f(values.unit(), values.unit(), values.unit()).normalized();
        point.normal_x = normal.x();
        point.normal_y = normal.y();
        point.normal_z = normal.z();
        point.curvature = values.positive() / 3.0f;
    }
}

class PclPcdInVpod : public testing::TestWithParam<PclWriter> {
protected:
    /// Saves `cloud` with PCL, reads it with vpod and with PCL, and checks that both agree; for
    /// the binary encodings vpod must also return the very values PCL saved (PCL's ascii prints 8
    /// digits, which loses bits).
    template <class Point, class CheckPoint>
    void save_and_check(const pcl::PointCloud<Point>& cloud, std::string_view name, CheckPoint check_point) {
        const fs::path path = dir_.file(std::string(name) + ".pcd");
        save_with_pcl(path, cloud, GetParam());
        const vpod::CloudFile vpod_file = vpod::read_cloud_file(path);
        EXPECT_EQ(pcd_data_type(vpod_file.format), static_cast<int>(GetParam()));
        const PclBlob pcl_file = load_pcd_with_pcl(path);
        expect_same_field_list(vpod_file.fields, pcl_file.cloud.fields);
        expect_cloud_equals_blob(vpod_file.cloud, pcl_file.cloud);
        expect_same_viewpoint(vpod_file.cloud.viewpoint, pcl_file.origin, pcl_file.orientation);
        // The viewpoint is not compared with the saved cloud's: PCL prints it with 6 digits.
        if (GetParam() != PclWriter::Ascii)
            expect_typed_cloud(
                vpod_file.cloud, cloud,
                [&](Disagreements& d, std::size_t i, const Point& p) {
                    check_point(d, vpod_file.cloud, i, p);
                },
                false);
    }

private:
    TempDir dir_;
};

TEST_P(PclPcdInVpod, OrganizedXyzWithNoReturnPixels) {
    pcl::PointCloud<pcl::PointXYZ> cloud(64, 48);
    ValueSource values(401);
    fill_xyz(cloud, values);
    for (std::size_t i = 0; i < cloud.size(); i += 5) cloud[i].x = cloud[i].y = cloud[i].z = std::nanf("");
    cloud.is_dense = false;
    set_far_viewpoint(cloud);
    save_and_check(cloud, "xyz",
                   [](Disagreements& d, const vpod::PointCloud& c, std::size_t i, const pcl::PointXYZ& p) {
                       check_xyz(d, c, i, p);
                   });
}

TEST_P(PclPcdInVpod, XyzRgbNormal) {
    pcl::PointCloud<pcl::PointXYZRGBNormal> cloud(1500, 1);
    ValueSource values(402);
    fill_xyz(cloud, values);
    fill_normals(cloud, values);
    for (auto& point : cloud) point.rgba = 0xff000000u | (values.bits32() & 0x00ffffffu);
    save_and_check(
        cloud, "rgb_normal",
        [](Disagreements& d, const vpod::PointCloud& c, std::size_t i, const pcl::PointXYZRGBNormal& p) {
            check_xyz(d, c, i, p);
            check_normal_and_curvature(d, c, i, p);
            d.bits(i, "rgb", c.rgba[i], p.rgba);
        });
}

TEST_P(PclPcdInVpod, XyzRgbaWithTranslucentColours) {
    pcl::PointCloud<pcl::PointXYZRGBA> cloud(1500, 1);
    ValueSource values(403);
    fill_xyz(cloud, values);
    for (auto& point : cloud) point.rgba = values.bits32();
    set_far_viewpoint(cloud);
    save_and_check(
        cloud, "rgba",
        [](Disagreements& d, const vpod::PointCloud& c, std::size_t i, const pcl::PointXYZRGBA& p) {
            check_xyz(d, c, i, p);
            d.bits(i, "rgba", c.rgba[i], p.rgba);
        });
}

TEST_P(PclPcdInVpod, XyzIntensityNormal) {
    pcl::PointCloud<pcl::PointXYZINormal> cloud(1500, 1);
    ValueSource values(404);
    fill_xyz(cloud, values);
    fill_normals(cloud, values);
    for (auto& point : cloud) point.intensity = values.coordinate();
    save_and_check(
        cloud, "intensity_normal",
        [](Disagreements& d, const vpod::PointCloud& c, std::size_t i, const pcl::PointXYZINormal& p) {
            check_xyz(d, c, i, p);
            check_normal_and_curvature(d, c, i, p);
            d.float_value(i, "intensity", c.intensity[i], p.intensity);
        });
}

TEST_P(PclPcdInVpod, XyzRgbLabel) {
    pcl::PointCloud<pcl::PointXYZRGBL> cloud(1500, 1);
    ValueSource values(405);
    fill_xyz(cloud, values);
    for (auto& point : cloud) {
        point.rgba = values.bits32();
        point.label = values.bits32();
    }
    save_and_check(
        cloud, "rgb_label",
        [](Disagreements& d, const vpod::PointCloud& c, std::size_t i, const pcl::PointXYZRGBL& p) {
            check_xyz(d, c, i, p);
            d.bits(i, "rgba", c.rgba[i], p.rgba);
            d.bits(i, "label", c.label[i], p.label);
        });
}

std::string pcl_writer_name(const testing::TestParamInfo<PclWriter>& info) {
    constexpr std::array<std::string_view, 3> names = {"ascii", "binary", "compressed"};
    return std::string(names[static_cast<std::size_t>(info.param)]);
}

INSTANTIATE_TEST_SUITE_P(AllPclWriters, PclPcdInVpod,
                         testing::Values(PclWriter::Ascii, PclWriter::Binary, PclWriter::Compressed),
                         pcl_writer_name);

/// PCL's untyped writer copies the in-memory point layout, alignment gaps included, and declares
/// each gap as a `_` field; vpod must skip those and still find every real field.
class PclUntypedPcdInVpod : public testing::TestWithParam<bool> {};

TEST_P(PclUntypedPcdInVpod, PaddingFieldsAreSkipped) {
    const bool binary = GetParam();
    pcl::PointCloud<pcl::PointXYZRGB> typed(800, 1);
    ValueSource values(501);
    fill_xyz(typed, values);
    for (auto& point : typed) point.rgba = values.bits32();
    pcl::PCLPointCloud2 blob;
    pcl::toPCLPointCloud2(typed, blob);
    const Eigen::Vector4f origin(512345.678f, 5401234.5f, 3.0f, 0.0f);
    const Eigen::Quaternionf orientation(Eigen::AngleAxisf(0.7f, Eigen::Vector3f::UnitZ()));

    const TempDir dir;
    const fs::path path = dir.file("untyped.pcd");
    ASSERT_EQ(pcl::io::savePCDFile(path.string(), blob, origin, orientation, binary), 0);
    if (binary)
        EXPECT_NE(read_text(path).find("FIELDS x y z _ rgb _\n"), std::string::npos)
            << "PCL wrote no padding fields; the test is moot";

    const vpod::CloudFile vpod_file = vpod::read_cloud_file(path);
    const PclBlob pcl_file = load_pcd_with_pcl(path);
    expect_same_field_list(vpod_file.fields, pcl_file.cloud.fields);
    expect_cloud_equals_blob(vpod_file.cloud, pcl_file.cloud);
    expect_same_viewpoint(vpod_file.cloud.viewpoint, pcl_file.origin, pcl_file.orientation);
    if (binary)
        expect_typed_cloud(
            vpod_file.cloud, typed,
            [&](Disagreements& d, std::size_t i, const pcl::PointXYZRGB& p) {
                check_xyz(d, vpod_file.cloud, i, p);
                d.bits(i, "rgb", vpod_file.cloud.rgba[i], p.rgba);
            },
            false);
}

INSTANTIATE_TEST_SUITE_P(BothModes, PclUntypedPcdInVpod, testing::Bool(),
                         [](const testing::TestParamInfo<bool>& info) {
                             return std::string(info.param ? "binary" : "ascii");
                         });

TEST(PclUntypedPcd, OutOfOrderLayoutIsRefusedNotMisread) {
    // PointXYZRGBNormal lists rgb (offset 32) before the normals (offset 16); PCL 1.13's untyped
    // binary writer does not sort by offset and declares a `_` gap of COUNT -20. PCL then reads
    // shifted garbage; vpod must refuse the file instead.
    pcl::PointCloud<pcl::PointXYZRGBNormal> typed(10, 1);
    pcl::PCLPointCloud2 blob;
    pcl::toPCLPointCloud2(typed, blob);
    const TempDir dir;
    const fs::path path = dir.file("out_of_order.pcd");
    ASSERT_EQ(pcl::io::savePCDFile(path.string(), blob, Eigen::Vector4f::Zero(),
                                   Eigen::Quaternionf::Identity(), true),
              0);
    ASSERT_NE(read_text(path).find("COUNT 1 1 1 20 1 -20"), std::string::npos)
        << "PCL's writer changed; drop this test";
    EXPECT_THROW(vpod::read_cloud_file(path), vpod::IoError);
}

}  // namespace
