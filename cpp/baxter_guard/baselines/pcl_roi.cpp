#include "baxter_guard/baselines/pcl_roi.hpp"

#include <cmath>
#include <limits>

namespace baxter_guard {

void PclRoiSearch::setSkeleton(const Skeleton& skeleton, double roi_radius_m) {
  const Eigen::Index n = skeleton.points_camera.cols();
  skeleton_points_.resize(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k)
    skeleton_points_[k] = pcl::PointXYZ(static_cast<float>(skeleton.points_camera(0, k)),
                                        static_cast<float>(skeleton.points_camera(1, k)),
                                        static_cast<float>(skeleton.points_camera(2, k)));
  point_segment_ = skeleton.point_segment;
  radius_ = static_cast<float>(roi_radius_m);
}

void PclRoiSearch::filter(const Cloud& cloud, RoiPoints& out) {
  out.clear();
  const std::size_t n = cloud.points.size();
  if (n == 0) return;
  tree_.setInputCloud(cloud.points.makeShared());
  best_distance2_.assign(n, std::numeric_limits<float>::infinity());
  best_point_.assign(n, -1);
  // Eq. 6-7: every cloud point within r_ROI of x_k, keeping the nearest x_k of each.
  for (std::size_t k = 0; k < skeleton_points_.size(); ++k) {
    tree_.radiusSearch(skeleton_points_[k], radius_, found_, found_distance2_);
    for (std::size_t j = 0; j < found_.size(); ++j) {
      const auto i = static_cast<std::size_t>(found_[j]);
      if (found_distance2_[j] < best_distance2_[i]) {
        best_distance2_[i] = found_distance2_[j];
        best_point_[i] = static_cast<std::int32_t>(k);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (best_point_[i] < 0) continue;
    const pcl::PointXYZ& p = cloud.points[i];
    const float d = std::sqrt(best_distance2_[i]);
    out.x.push_back(p.x);
    out.y.push_back(p.y);
    out.z.push_back(p.z);
    out.distance.push_back(d);
    out.pixel.push_back(cloud.pixels[i]);
    out.segment.push_back(point_segment_[best_point_[i]]);
    out.nearest_point.push_back(best_point_[i]);
    out.nearest_point_distance.push_back(d);
  }
}

}  // namespace baxter_guard
