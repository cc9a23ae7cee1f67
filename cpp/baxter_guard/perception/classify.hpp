#pragma once
// Segmentation of the ROI into robot, object to operate and per-arm obstacles (eq. 9, 11, 12),
// and the previous method's fixed-radius rule (ref. [15]).

#include "baxter_guard/kinematics/skeleton.hpp"
#include "baxter_guard/perception/roi.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace baxter_guard {

/// The movable links of each arm (eq. 12): their segments and the x_k on them.
struct ArmLinks {
  std::array<std::vector<std::int32_t>, 2> segments;  // [0] left, [1] right
  std::array<std::vector<std::int32_t>, 2> spheres;
  std::array<std::int32_t, 2> end_segment = {-1, -1};  // the movable segment ending nearest the end-effector
  std::vector<std::uint8_t> movable_spheres;           // 1 for each x_k of a movable segment (an arm's or not)
  void build(const Skeleton& skeleton);
};

/// Exact distance from p to the nearest of `segment_ids`; `nearest` gets the closest point on it.
float distanceToSegments(const std::vector<SegmentF>& segments, const std::vector<std::int32_t>& segment_ids, float px,
                         float py, float pz, Eigen::Vector3f* nearest = nullptr);

/// The one of `segment_ids` nearest p (the first of equals); -1 when there is none.
std::int32_t nearestSegment(const std::vector<SegmentF>& segments, const std::vector<std::int32_t>& segment_ids,
                            const Eigen::Vector3f& p);

/// Per-point labels (Label codes) and obstacle-arm bit masks of the ROI points.
struct PointLabels {
  std::vector<std::uint8_t> label;
  std::vector<std::uint8_t> arms;   // bit 0 left, bit 1 right
  std::vector<std::uint8_t> robot;  // 1 for points of P_r
  std::vector<std::uint8_t> model;  // 1 for the points that update the sphere model (eq. 10)
};

/// Eq. 9, 11, 12 on the superpixels (`means`: 3 floats each, `sizes`: their point counts), then
/// onto their points. `superpixel_labels` gets Label codes or kEmptySuperpixel; `superpixel_arms`
/// the obstacle bit masks.
void classifySuperpixels(const RoiPoints& points, const std::vector<std::int32_t>& cluster,
                         const std::vector<float>& means, const std::vector<std::int64_t>& sizes,
                         const std::vector<SegmentF>& segments, const ArmLinks& links,
                         const Eigen::Matrix<double, 3, 2>& end_effectors, double robot_threshold_m,
                         double object_radius_m, double obstacle_radius_m, std::vector<std::int8_t>& superpixel_labels,
                         std::vector<std::uint8_t>& superpixel_arms, PointLabels& out);

/// The previous method: d(p) < R is robot; other ROI points within r_ROI of an arm's movable links
/// are that arm's obstacles; the rest is other.
void classifyPrevious(const RoiPoints& points, const std::vector<SegmentF>& segments, const ArmLinks& links,
                      double previous_radius_m, double roi_radius_m, PointLabels& out);

}  // namespace baxter_guard
