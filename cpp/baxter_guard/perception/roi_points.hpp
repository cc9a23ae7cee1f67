#pragma once
// The region of interest's points (eq. 5-7) with what each stage after needs of them.

#include <cstdint>
#include <vector>

namespace baxter_guard {

/// ROI points in structure-of-arrays layout (raster order), for the vectorisable loops after.
struct RoiPoints {
  std::vector<float> x, y, z;
  std::vector<float> distance;                // d(p), eq. 6 with exact point-to-segment distances
  std::vector<std::int32_t> pixel;            // v * width + u
  std::vector<std::int32_t> segment;          // the nearest segment
  std::vector<std::int32_t> nearest_point;    // k*(p) = argmin_k |p - x_k|
  std::vector<float> nearest_point_distance;  // |p - x_k*|
  std::size_t size() const { return x.size(); }
  void clear();
};

}  // namespace baxter_guard
