#include "baxter_guard/perception/cloud.hpp"

#include <gtest/gtest.h>

using namespace baxter_guard;

TEST(Cloud, Equation1AndDepthRange) {
  Intrinsics in;
  in.width = 4, in.height = 3, in.fx = 100, in.fy = 200, in.cx = 1.5, in.cy = 1.0;
  std::vector<std::uint16_t> depth(12, 0);
  depth[0] = 1000;          // (u, v) = (0, 0)
  depth[1 * 4 + 3] = 2500;  // (3, 1)
  depth[2 * 4 + 1] = 400;   // below min_depth_m = 0.5
  depth[2 * 4 + 2] = 4001;  // beyond max_depth_m = 4.0
  depth[2 * 4 + 3] = 4000;  // exactly max: valid
  Cloud cloud;
  depthToCloud(depth.data(), in, cloud);
  ASSERT_EQ(cloud.points.size(), 3u);
  EXPECT_EQ(cloud.pixels, (std::vector<std::int32_t>{0, 7, 11}));
  EXPECT_FLOAT_EQ(cloud.points[0].x, (0 - 1.5f) * 1.0f / 100);
  EXPECT_FLOAT_EQ(cloud.points[0].y, (0 - 1.0f) * 1.0f / 200);
  EXPECT_FLOAT_EQ(cloud.points[0].z, 1.0f);
  EXPECT_FLOAT_EQ(cloud.points[1].x, (3 - 1.5f) * 2.5f / 100);
  EXPECT_FLOAT_EQ(cloud.points[1].y, 0.0f);
  EXPECT_FLOAT_EQ(cloud.points[2].z, 4.0f);
  // Reused storage: a second call replaces, not appends.
  depthToCloud(depth.data(), in, cloud);
  EXPECT_EQ(cloud.points.size(), 3u);
}
