#pragma once
// Depth image to point cloud (paper eq. 1).

#include "baxter_guard/perception/config.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <vector>

namespace baxter_guard {

/// The valid points of a depth image, in raster order, with the pixel index (v * width + u) of each.
struct Cloud {
  pcl::PointCloud<pcl::PointXYZ> points;
  std::vector<std::int32_t> pixels;
};

/// Eq. 1 for every pixel with a reading inside [min_depth_m, max_depth_m]; `depth` is
/// intrinsics.height x intrinsics.width, row-major. Reuses `out`'s storage.
void depthToCloud(const std::uint16_t* depth, const Intrinsics& intrinsics, Cloud& out);

}  // namespace baxter_guard
