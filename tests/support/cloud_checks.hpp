#pragma once
// Comparisons and conversions every io test uses.

#include "vpod/io/point_cloud.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace vpod::test {

inline std::span<const std::byte> bytes_of(const std::string& text) {
    return {reinterpret_cast<const std::byte*>(text.data()), text.size()};
}

/// Bit-for-bit equality, except that any NaN matches any NaN.
inline void expect_same_bits(const Eigen::Matrix3Xf& expected, const Eigen::Matrix3Xf& actual) {
    ASSERT_EQ(expected.cols(), actual.cols());
    for (Eigen::Index i = 0; i < expected.size(); ++i) {
        if (std::isnan(expected.data()[i]))
            EXPECT_TRUE(std::isnan(actual.data()[i])) << "element " << i;
        else
            EXPECT_EQ(std::bit_cast<std::uint32_t>(expected.data()[i]), std::bit_cast<std::uint32_t>(actual.data()[i]))
                << "element " << i;
    }
}

/// Every named channel, the shape and the viewpoint; extra fields are left to the caller,
/// because what survives depends on the format.
inline void expect_same_channels(const PointCloud& expected, const PointCloud& actual) {
    expect_same_bits(expected.points, actual.points);
    expect_same_bits(expected.normals, actual.normals);
    EXPECT_EQ(expected.curvature, actual.curvature);
    EXPECT_EQ(expected.rgba, actual.rgba);
    EXPECT_EQ(expected.rgba_has_alpha, actual.rgba_has_alpha);
    EXPECT_EQ(expected.intensity, actual.intensity);
    EXPECT_EQ(expected.label, actual.label);
    EXPECT_EQ(expected.width, actual.width);
    EXPECT_EQ(expected.height, actual.height);
    EXPECT_EQ(expected.viewpoint.origin, actual.viewpoint.origin);
    EXPECT_EQ(expected.viewpoint.orientation.coeffs(), actual.viewpoint.orientation.coeffs());
}

}  // namespace vpod::test
