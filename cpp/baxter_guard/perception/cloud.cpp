#include "baxter_guard/perception/cloud.hpp"

#include <cmath>

namespace baxter_guard {

void depthToCloud(const std::uint16_t* depth, const Intrinsics& in, Cloud& out) {
  out.points.clear();
  out.pixels.clear();
  // Raw-unit bounds so that the range test needs no conversion per pixel.
  const auto min_raw = static_cast<std::uint32_t>(std::max(1.0, std::ceil(in.min_depth_m / in.depth_unit_m - 1e-9)));
  const auto max_raw = static_cast<std::uint32_t>(std::floor(in.max_depth_m / in.depth_unit_m + 1e-9));
  const float unit = static_cast<float>(in.depth_unit_m);
  const float inv_fx = static_cast<float>(1.0 / in.fx), inv_fy = static_cast<float>(1.0 / in.fy);
  const float cx = static_cast<float>(in.cx), cy = static_cast<float>(in.cy);
  for (int v = 0; v < in.height; ++v) {
    const std::uint16_t* row = depth + static_cast<std::ptrdiff_t>(v) * in.width;
    const float ry = (static_cast<float>(v) - cy) * inv_fy;
    for (int u = 0; u < in.width; ++u) {
      const std::uint32_t raw = row[u];
      if (raw < min_raw || raw > max_raw) continue;
      // Eq. 1: x = d (u - cx) / fx, y = d (v - cy) / fy, z = d.
      const float z = static_cast<float>(raw) * unit;
      out.points.push_back(pcl::PointXYZ((static_cast<float>(u) - cx) * inv_fx * z, ry * z, z));
      out.pixels.push_back(v * in.width + u);
    }
  }
}

}  // namespace baxter_guard
