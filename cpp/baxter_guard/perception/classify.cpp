#include "baxter_guard/perception/classify.hpp"

#include "baxter_guard/perception/frame_result.hpp"

#include <cmath>
#include <limits>

namespace baxter_guard {

void ArmLinks::build(const Skeleton& skeleton) {
  for (int arm = 0; arm < 2; ++arm) {
    segments[arm].clear();
    spheres[arm].clear();
  }
  for (std::size_t s = 0; s < skeleton.segment_arm.size(); ++s) {
    const int arm = skeleton.segment_arm[s] - 1;  // Arm::Left = 1, Arm::Right = 2
    if (arm < 0 || !skeleton.segment_movable[s]) continue;
    segments[arm].push_back(static_cast<std::int32_t>(s));
  }
  for (int arm = 0; arm < 2; ++arm) {
    end_segment[arm] = -1;
    double nearest = std::numeric_limits<double>::infinity();
    for (const std::int32_t s : segments[arm]) {
      const double d = (skeleton.segment_end_camera.col(s) - skeleton.end_effectors_camera.col(arm)).norm();
      if (d < nearest) nearest = d, end_segment[arm] = s;
    }
  }
  movable_spheres.resize(skeleton.point_segment.size());
  for (std::size_t k = 0; k < skeleton.point_segment.size(); ++k) {
    const int s = skeleton.point_segment[k];
    const int arm = skeleton.segment_arm[s] - 1;
    movable_spheres[k] = skeleton.segment_movable[s];
    if (arm >= 0 && skeleton.segment_movable[s]) spheres[arm].push_back(static_cast<std::int32_t>(k));
  }
}

float distanceToSegments(const std::vector<SegmentF>& segments, const std::vector<std::int32_t>& segment_ids, float px,
                         float py, float pz, Eigen::Vector3f* nearest) {
  float best2 = std::numeric_limits<float>::infinity();
  for (const std::int32_t id : segment_ids) {
    const SegmentF& s = segments[id];
    const float t = segmentParameter(s, px, py, pz);
    const float d2 = segmentDistance2(s, px, py, pz, t);
    if (d2 < best2) {
      best2 = d2;
      if (nearest) {
        const float c = std::clamp(t, 0.0f, 1.0f);
        *nearest = Eigen::Vector3f(s.ax + c * s.dx, s.ay + c * s.dy, s.az + c * s.dz);
      }
    }
  }
  return std::sqrt(best2);
}

std::int32_t nearestSegment(const std::vector<SegmentF>& segments, const std::vector<std::int32_t>& segment_ids,
                            const Eigen::Vector3f& p) {
  std::int32_t nearest = -1;
  float best2 = std::numeric_limits<float>::infinity();
  for (const std::int32_t id : segment_ids) {
    const float d2 = segmentDistance2(segments[id], p.x(), p.y(), p.z());
    if (d2 < best2) best2 = d2, nearest = id;
  }
  return nearest;
}

void classifySuperpixels(const RoiPoints& points, const std::vector<std::int32_t>& cluster,
                         const std::vector<float>& means, const std::vector<std::int64_t>& sizes,
                         const std::vector<SegmentF>& segments, const ArmLinks& links,
                         const Eigen::Matrix<double, 3, 2>& end_effectors, double robot_threshold_m,
                         double object_radius_m, double obstacle_radius_m, std::vector<std::int8_t>& superpixel_labels,
                         std::vector<std::uint8_t>& superpixel_arms, PointLabels& out) {
  const auto k = static_cast<int>(sizes.size());
  superpixel_labels.assign(static_cast<std::size_t>(k), kEmptySuperpixel);
  superpixel_arms.assign(static_cast<std::size_t>(k), 0);
  std::vector<float> min_distance(static_cast<std::size_t>(k), std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < points.size(); ++i)
    min_distance[cluster[i]] = std::min(min_distance[cluster[i]], points.distance[i]);

  for (int j = 0; j < k; ++j) {
    if (sizes[j] == 0) continue;
    // Eq. 9: a superpixel with any point nearer than d_TH to the skeleton is robot.
    if (min_distance[j] < robot_threshold_m) {
      superpixel_labels[j] = kRobot;
      continue;
    }
    const Eigen::Vector3d mean(means[3 * j], means[3 * j + 1], means[3 * j + 2]);
    // Eq. 11: a mean nearer than d_pd to an end-effector is the object to operate.
    if ((mean - end_effectors.col(0)).norm() < object_radius_m ||
        (mean - end_effectors.col(1)).norm() < object_radius_m) {
      superpixel_labels[j] = kObject;
      continue;
    }
    // Eq. 12: a mean nearer than d_obs to an arm's movable links is an obstacle of that arm.
    for (int arm = 0; arm < 2; ++arm)
      if (distanceToSegments(segments, links.segments[arm], means[3 * j], means[3 * j + 1], means[3 * j + 2]) <
          obstacle_radius_m)
        superpixel_arms[j] |= static_cast<std::uint8_t>(1u << arm);
    superpixel_labels[j] = superpixel_arms[j] ? kObstacle : kOther;
  }

  const std::size_t n = points.size();
  out.label.resize(n);
  out.arms.resize(n);
  out.robot.resize(n);
  out.model.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.label[i] = static_cast<std::uint8_t>(superpixel_labels[cluster[i]]);
    out.arms[i] = superpixel_arms[cluster[i]];
    out.robot[i] = out.label[i] == kRobot;
    out.model[i] = out.robot[i];
  }
}

void classifyPrevious(const RoiPoints& points, const std::vector<SegmentF>& segments, const ArmLinks& links,
                      double previous_radius_m, double roi_radius_m, PointLabels& out) {
  const std::size_t n = points.size();
  out.label.resize(n);
  out.arms.resize(n);
  out.robot.resize(n);
  out.model.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    out.arms[i] = 0;
    out.robot[i] = points.distance[i] < previous_radius_m;
    if (out.robot[i]) {
      out.label[i] = kRobot;
      continue;
    }
    for (int arm = 0; arm < 2; ++arm)
      if (distanceToSegments(segments, links.segments[arm], points.x[i], points.y[i], points.z[i]) < roi_radius_m)
        out.arms[i] |= static_cast<std::uint8_t>(1u << arm);
    out.label[i] = out.arms[i] ? kObstacle : kOther;
  }
}

}  // namespace baxter_guard
