#pragma once
// Baseline ROI (eq. 5-7) from PCL primitives: a pcl::KdTreeFLANN over the frame's cloud and one
// radius search per interpolation point x_k, giving the paper's d(p) = min_k |p - x_k| (eq. 6).

#include "baxter_guard/kinematics/skeleton.hpp"
#include "baxter_guard/perception/cloud.hpp"
#include "baxter_guard/perception/roi.hpp"
#include "baxter_guard/perception/stages.hpp"

#include <pcl/kdtree/kdtree_flann.h>

#include <cstdint>
#include <vector>

namespace baxter_guard {

/// Same output as RoiFilter, but d(p) is the distance to the nearest x_k, not to the segments.
class PclRoiSearch : public RoiStage {
 public:
  /// Stores this frame's x_k (camera frame) and r_ROI.
  void setSkeleton(const Skeleton& skeleton, double roi_radius_m) override;
  /// Builds the k-d tree over `cloud` and fills `out` (raster order) with the points within r_ROI of some x_k.
  void filter(const Cloud& cloud, RoiPoints& out) override;

 private:
  pcl::KdTreeFLANN<pcl::PointXYZ> tree_;
  std::vector<pcl::PointXYZ> skeleton_points_;
  std::vector<std::int32_t> point_segment_;
  float radius_ = 0.0f;
  std::vector<float> best_distance2_;  // per cloud point
  std::vector<std::int32_t> best_point_;
  pcl::Indices found_;
  std::vector<float> found_distance2_;
};

}  // namespace baxter_guard
