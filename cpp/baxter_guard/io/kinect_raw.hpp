#pragma once
// The Kinect v1's raw 11-bit depth (libfreenect's FREENECT_DEPTH_11BIT) and millimetres.
//
// The sensor reports a value linear in inverse depth (a shifted disparity in 1/8 pixel):
//   1/z = a − b·raw,   a = 3.3309495161 m⁻¹, b = 0.0030711016 m⁻¹
// (N. Burrus's published Kinect v1 calibration). raw 2047 means no reading; values whose 1/z is
// not positive, and depths beyond libfreenect's FREENECT_DEPTH_MM_MAX_VALUE (10 m) or nearer than
// raw 0 allows (0.300 m), are no reading too. One raw step is b·z² of depth: 3 mm at 1 m, 12 mm
// at 2 m, 28 mm at 3 m. libfreenect's own MM mode uses the device's factory calibration instead.

#include <array>
#include <cstdint>

namespace baxter_guard::io {

struct KinectRawModel {
  static constexpr std::uint16_t kNoReading = 2047;            ///< FREENECT_DEPTH_RAW_NO_VALUE
  static constexpr std::uint16_t kMaxDepthMm = 10000;          ///< FREENECT_DEPTH_MM_MAX_VALUE
  static constexpr double kInverseDepthAtZero = 3.3309495161;  ///< a, 1/m
  static constexpr double kInverseDepthPerRaw = 0.0030711016;  ///< b, 1/m per raw unit

  /// Depth in metres of a raw value; 0 for no reading.
  static double depthM(std::uint16_t raw);
  /// Depth in millimetres, rounded (0 = no reading), as the 2048-entry lookup the source applies.
  static const std::array<std::uint16_t, 2048>& depthMmTable();
  /// The raw value whose depth is nearest `z_m` (kNoReading for z ≤ 0, non-finite or out of range).
  static std::uint16_t rawFromDepthM(double z_m);
};

}  // namespace baxter_guard::io
