// The Kinect v1 raw-depth model against its defining formula 1/z = a − b·raw.

#include "baxter_guard/io/kinect_raw.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using baxter_guard::io::KinectRawModel;

namespace {
constexpr double a = 3.3309495161;  // written out again: the test restates the published constants
constexpr double b = 0.0030711016;
}  // namespace

TEST(KinectRaw, DepthFollowsTheInverseDepthLine) {
  for (int raw : {0, 100, 433, 700, 1003, 1050}) {
    EXPECT_NEAR(KinectRawModel::depthM(static_cast<std::uint16_t>(raw)), 1.0 / (a - b * raw), 1e-12) << raw;
  }
  EXPECT_NEAR(KinectRawModel::depthM(0), 0.3002, 1e-4);  // the nearest depth raw can say
}

TEST(KinectRaw, NoReadingAndOutOfRangeValuesAreZero) {
  EXPECT_EQ(KinectRawModel::depthM(2047), 0.0);
  EXPECT_EQ(KinectRawModel::depthM(1085), 0.0);  // 1/z would be negative
  const int beyond_10m = static_cast<int>(std::ceil((a - 0.1) / b));
  EXPECT_EQ(KinectRawModel::depthM(static_cast<std::uint16_t>(beyond_10m)), 0.0);
  EXPECT_GT(KinectRawModel::depthM(static_cast<std::uint16_t>(beyond_10m - 1)), 9.9);
  const auto& table = KinectRawModel::depthMmTable();
  EXPECT_EQ(table[2047], 0);
  EXPECT_EQ(table[1084], 0);
  EXPECT_EQ(table[433], static_cast<std::uint16_t>(std::lround(1000.0 / (a - b * 433))));
}

TEST(KinectRaw, RawFromDepthIsTheNearestLatticeValue) {
  for (double z = 0.35; z < 9.5; z += 0.0173) {
    const std::uint16_t raw = KinectRawModel::rawFromDepthM(z);
    ASSERT_LT(raw, 2047) << z;
    const double step = b * z * z;  // depth of one raw step at z
    EXPECT_LE(std::abs(KinectRawModel::depthM(raw) - z), 0.5 * step * 1.02 + 1e-9) << z;
    // no other raw value is nearer in inverse depth
    EXPECT_LE(std::abs((a - b * raw) - 1.0 / z), 0.5 * b + 1e-12) << z;
  }
}

TEST(KinectRaw, DepthsTheSensorCannotReportGiveNoReading) {
  for (double z : {0.0, -1.0, 0.2, 10.5, std::numeric_limits<double>::infinity(), std::nan("")}) {
    EXPECT_EQ(KinectRawModel::rawFromDepthM(z), KinectRawModel::kNoReading) << z;
  }
}
