#pragma once
// The point cloud every vpod module passes around.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vpod {

/// Sensor pose as PCD's VIEWPOINT stores it: origin, then orientation (w first on disk).
struct Viewpoint {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

/// Element type of a file field, as PCD's TYPE letter: signed, unsigned or floating point.
enum class ScalarKind : char { Signed = 'I', Unsigned = 'U', Float = 'F' };

/// One field as a file declares it (PCD FIELDS/TYPE/SIZE/COUNT, or a PLY vertex property).
struct FieldInfo {
    std::string name;
    ScalarKind kind = ScalarKind::Float;
    std::uint8_t size = 4;     ///< bytes per element: 1, 2, 4 or 8
    std::uint32_t count = 1;   ///< elements per point
};

/// A field vpod has no named slot for, carried through reads and writes unchanged.
struct ExtraField {
    FieldInfo info;
    std::vector<std::byte> values;  ///< point-major, info.size * info.count bytes per point
};

/// A cloud of N points in structure-of-arrays form. `points` is one packed float xyz buffer
/// (3 x N, column-major), ready for Eigen, nanoflann and Embree. Every optional channel is
/// either empty or holds exactly N entries.
///
/// A point whose x, y or z is NaN is invalid (no return): organized clouds keep such points so
/// that index = row * width + column stays true. Readers refuse infinite coordinates.
///
/// Double coordinates far from the origin (UTM eastings and northings) would lose millimetres
/// as float, so readers recentre them: a point's coordinates in the file are points + origin_offset,
/// the viewpoint's are viewpoint.origin + origin_offset, and writers add the offset back.
struct PointCloud {
    Eigen::Matrix3Xf points;
    Eigen::Matrix3Xf normals;               ///< optional: normal_x normal_y normal_z
    std::vector<float> curvature;           ///< optional
    std::vector<std::uint32_t> rgba;        ///< optional: PCL packing, 0xAARRGGBB
    bool rgba_has_alpha = false;            ///< field named "rgba" rather than "rgb"
    std::vector<float> intensity;           ///< optional
    std::vector<std::uint32_t> label;       ///< optional: e.g. object instance id
    std::vector<ExtraField> extra_fields;

    std::uint32_t width = 0;   ///< columns; equals size() for an unorganized cloud
    std::uint32_t height = 1;  ///< rows; 1 for an unorganized cloud
    Viewpoint viewpoint;                    ///< in the cloud's (recentred) frame
    /// Whole metres a reader subtracted from the file's coordinates; zero unless it recentred.
    Eigen::Vector3d origin_offset = Eigen::Vector3d::Zero();

    std::size_t size() const noexcept { return static_cast<std::size_t>(points.cols()); }
    bool empty() const noexcept { return points.cols() == 0; }
    bool is_organized() const noexcept { return height > 1; }
    bool has_normals() const noexcept { return normals.cols() != 0; }
    bool has_curvature() const noexcept { return !curvature.empty(); }
    bool has_rgba() const noexcept { return !rgba.empty(); }
    bool has_intensity() const noexcept { return !intensity.empty(); }
    bool has_label() const noexcept { return !label.empty(); }

    /// Makes an unorganized cloud of `point_count` points (all zero), with no optional channel.
    static PointCloud unorganized(std::size_t point_count);

    /// Number of points with a NaN coordinate.
    std::size_t invalid_point_count() const;

    /// Empty when the channels and the width x height shape agree with size(); otherwise what is
    /// wrong, for an error message.
    std::string inconsistency() const;

    /// The fields this cloud writes, in vpod's canonical order and types:
    /// x y z [normal_x normal_y normal_z] [curvature] [rgb|rgba] [intensity] [label] [extras];
    /// x y z are float, or double for a recentred cloud (so that the offset can be added back).
    std::vector<FieldInfo> fields() const;
};

}  // namespace vpod
