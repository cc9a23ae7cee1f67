#pragma once
// Test fixture shared by the ROI tests of the core and of the PCL baseline.

#include "baxter_guard/kinematics/skeleton.hpp"
#include "baxter_guard/perception/cloud.hpp"

#include <cmath>
#include <random>
#include <utility>
#include <vector>

namespace baxter_guard::test {

// A skeleton of two chains built by hand: an L-shaped arm and a short body segment.
inline Skeleton handSkeleton(double spacing) {
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> segs = {
      {{0, 0, 2}, {0.5, 0, 2}}, {{0.5, 0, 2}, {0.5, 0.4, 2}}, {{-0.3, -0.3, 2.2}, {-0.3, 0.3, 2.2}}};
  const std::vector<bool> closes = {false, true, true};
  Skeleton s;
  s.segment_start_camera.resize(3, 3);
  s.segment_end_camera.resize(3, 3);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 3; ++i) {
    s.segment_start_camera.col(i) = segs[i].first;
    s.segment_end_camera.col(i) = segs[i].second;
    s.segment_arm.push_back(i < 2 ? 1 : 0);
    s.segment_movable.push_back(i < 2);
    const int m = static_cast<int>(std::ceil((segs[i].second - segs[i].first).norm() / spacing - 1e-9));
    s.segment_first_point.push_back(static_cast<int>(points.size()));
    s.segment_divisions.push_back(m);
    s.segment_closes_chain.push_back(closes[i]);
    for (int j = 0; j <= (closes[i] ? m : m - 1); ++j) {
      points.push_back(segs[i].first + (double(j) / m) * (segs[i].second - segs[i].first));
      s.point_segment.push_back(i);
    }
  }
  s.points_camera.resize(3, static_cast<Eigen::Index>(points.size()));
  for (std::size_t k = 0; k < points.size(); ++k) s.points_camera.col(k) = points[k];
  return s;
}

/// `n` points uniform in a box around handSkeleton(), pixel index = point index.
inline Cloud uniformCloud(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(-1.0f, 1.2f), uy(-1.0f, 1.0f), uz(1.3f, 2.9f);
  Cloud cloud;
  for (int i = 0; i < n; ++i) {
    cloud.points.push_back(pcl::PointXYZ(ux(rng), uy(rng), uz(rng)));
    cloud.pixels.push_back(i);
  }
  return cloud;
}

}  // namespace baxter_guard::test
