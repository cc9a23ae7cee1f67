#include "baxter_guard/perception/surface_rules.hpp"

#include "baxter_guard/perception/frame_result.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace baxter_guard {

float DepthNoise::margin(float z_m) const {
  const double sigma_z = a_m + b_per_m * (z_m - 0.4) * (z_m - 0.4);
  return static_cast<float>(std::max(min_m, sigmas * sigma_z));
}

namespace {

/// Whether ROI point p lies within `margin` of some learned sphere's envelope, |p - x_s| <= R*_s + margin.
bool insideAnyEnvelope(const Eigen::Vector3f& p, const SphereView& spheres, float margin) {
  const Eigen::Matrix3Xd& centres = *spheres.centres;
  for (Eigen::Index s = 0; s < centres.cols(); ++s) {
    const auto k = static_cast<std::int32_t>(s);
    if (!spheres.learned(k)) continue;
    const double reach = (*spheres.envelopes)[s] + margin;
    const double dx = p.x() - centres(0, s), dy = p.y() - centres(1, s), dz = p.z() - centres(2, s);
    if (dx * dx + dy * dy + dz * dz <= reach * reach) return true;
  }
  return false;
}

}  // namespace

void refineRobot(const RoiPoints& points, const std::vector<std::int32_t>& cluster,
                 const std::vector<std::int8_t>& superpixel_labels, const SphereView& spheres, const DepthNoise& noise,
                 const RefineRules& rules, PointLabels& out) {
  const std::size_t n = points.size();
  out.model.assign(out.robot.begin(), out.robot.end());
  if (!rules.refine || spheres.updates->empty()) return;
  double model_envelope = 0.0;  // the largest learned envelope of the whole model
  double links_envelope = 0.0;  // ... of the movable links' spheres
  const std::vector<std::uint8_t>* movable = rules.movable_spheres;
  if (rules.release_unlearned)
    for (std::size_t s = 0; s < spheres.envelopes->size(); ++s)
      if (spheres.learned(static_cast<std::int32_t>(s))) {
        model_envelope = std::max(model_envelope, (*spheres.envelopes)[s]);
        if (movable && (*movable)[s]) links_envelope = std::max(links_envelope, (*spheres.envelopes)[s]);
      }
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t k = points.nearest_point[i];
    if (!spheres.learned(k)) {
      if (!rules.release_unlearned || superpixel_labels[cluster[i]] != kRobot) continue;
      const bool link = movable && (*movable)[static_cast<std::size_t>(k)] && links_envelope > 0.0;
      const double prior = link ? links_envelope : model_envelope;
      if (prior <= 0.0 || points.nearest_point_distance[i] - prior <= noise.margin(points.z[i])) continue;
      out.robot[i] = out.model[i] = 0;
      out.label[i] = kOther;
      out.arms[i] = 0;
      continue;
    }
    const Eigen::Vector3f p(points.x[i], points.y[i], points.z[i]);
    const auto envelope = static_cast<float>((*spheres.envelopes)[k]);
    const float outside = points.nearest_point_distance[i] - envelope;
    if (superpixel_labels[cluster[i]] == kRobot) {
      // A robot superpixel's point beyond its envelope by more than the sensor's noise is not robot.
      const float margin = noise.margin(points.z[i]);
      if (outside > margin && !(rules.union_of_spheres && insideAnyEnvelope(p, spheres, margin))) {
        out.robot[i] = out.model[i] = 0;
        out.label[i] = kOther;
        out.arms[i] = 0;
      }
    } else if (outside <= 0.0f) {
      // Inside the learned envelope: robot, though its superpixel has no point within d_TH.
      out.robot[i] = 1;
      out.label[i] = kRobot;
      out.arms[i] = 0;
    }
  }
}

void holdBeyondTool(const RoiPoints& points, const std::vector<std::int32_t>& cluster,
                    const std::vector<std::int8_t>& superpixel_labels, const Skeleton& skeleton, const ArmLinks& links,
                    const DepthNoise& noise, double contact_m, SurfaceBuffers& buffers, PointLabels& out) {
  const std::size_t n = points.size(), k = superpixel_labels.size();
  std::vector<std::int8_t>& beyond = buffers.beyond;
  std::vector<float>& nearest2 = buffers.beyond_nearest2;
  beyond.assign(n, 0);
  nearest2.assign(2 * k, std::numeric_limits<float>::infinity());
  const Eigen::Matrix<float, 3, 2> ee = skeleton.end_effectors_camera.cast<float>();
  const Eigen::Matrix<float, 3, 2> axis = skeleton.end_effector_axes_camera.cast<float>();
  for (std::size_t i = 0; i < n; ++i) {
    if (!out.robot[i] && superpixel_labels[cluster[i]] != kRobot) continue;
    const std::int32_t segment = skeleton.point_segment[static_cast<std::size_t>(points.nearest_point[i])];
    const int arm = segment == links.end_segment[0] ? 0 : segment == links.end_segment[1] ? 1 : -1;
    if (arm < 0 || axis.col(arm).isZero()) continue;  // no approach axis declared for that arm
    const Eigen::Vector3f d(points.x[i] - ee(0, arm), points.y[i] - ee(1, arm), points.z[i] - ee(2, arm));
    if (d.dot(axis.col(arm)) <= noise.margin(points.z[i])) continue;
    beyond[i] = static_cast<std::int8_t>(arm + 1);
    out.robot[i] = out.model[i] = 0;
    out.label[i] = kOther;
    out.arms[i] = 0;
    float& nearest = nearest2[2 * static_cast<std::size_t>(cluster[i]) + static_cast<std::size_t>(arm)];
    nearest = std::min(nearest, d.squaredNorm());
  }
  const auto contact2 = static_cast<float>(contact_m * contact_m);
  for (std::size_t i = 0; i < n; ++i)
    if (beyond[i] &&
        nearest2[2 * static_cast<std::size_t>(cluster[i]) + static_cast<std::size_t>(beyond[i] - 1)] < contact2)
      out.label[i] = kObject;
}

void requireObjectContact(const RoiPoints& points, const std::vector<std::int32_t>& cluster,
                          const Eigen::Matrix<double, 3, 2>& end_effectors, double contact_m,
                          std::vector<std::int8_t>& superpixel_labels, SurfaceBuffers& buffers, PointLabels& out) {
  const std::size_t k = superpixel_labels.size();
  std::vector<float>& nearest2 = buffers.nearest2;
  nearest2.assign(k, std::numeric_limits<float>::infinity());
  const Eigen::Matrix<float, 3, 2> ee = end_effectors.cast<float>();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (superpixel_labels[cluster[i]] != kObject) continue;
    for (int arm = 0; arm < 2; ++arm) {
      const float dx = points.x[i] - ee(0, arm), dy = points.y[i] - ee(1, arm), dz = points.z[i] - ee(2, arm);
      nearest2[cluster[i]] = std::min(nearest2[cluster[i]], dx * dx + dy * dy + dz * dz);
    }
  }
  const auto contact2 = static_cast<float>(contact_m * contact_m);
  for (std::size_t j = 0; j < k; ++j)
    if (superpixel_labels[j] == kObject && nearest2[j] >= contact2) superpixel_labels[j] = kOther;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (out.label[i] == kObject && superpixel_labels[cluster[i]] == kOther) out.label[i] = kOther;
}

void surfaceObstacles(const RoiPoints& points, const std::vector<std::int32_t>& cluster, const SphereView& spheres,
                      const ArmLinks& links, double obstacle_radius_m, int min_points,
                      std::vector<std::int8_t>& superpixel_labels, std::vector<std::uint8_t>& superpixel_arms,
                      SurfaceBuffers& buffers, PointLabels& out) {
  const std::size_t n = points.size(), k = superpixel_labels.size();
  std::array<std::vector<std::int32_t>, 2>& near = buffers.near;
  for (auto& counts : near) counts.assign(k, 0);
  std::fill(superpixel_arms.begin(), superpixel_arms.end(), 0);
  Eigen::Matrix3Xf& centres = buffers.centres;
  centres = spheres.centres->cast<float>();
  const auto d_obs = static_cast<float>(obstacle_radius_m);
  for (std::size_t i = 0; i < n; ++i) {
    out.arms[i] = 0;
    if (out.robot[i] || out.label[i] == kObject) continue;
    for (int arm = 0; arm < 2; ++arm) {
      // delta_a(p) < d_obs for some sphere of the arm's movable links.
      for (const std::int32_t s : links.spheres[arm]) {
        const float dx = points.x[i] - centres(0, s), dy = points.y[i] - centres(1, s),
                    dz = points.z[i] - centres(2, s);
        const float d2 = dx * dx + dy * dy + dz * dz;
        const float bound = d_obs + static_cast<float>(spheres.radiusBound(s));
        if (d2 >= bound * bound) continue;
        const float reach =
            d_obs + static_cast<float>(spheres.radius(s, Eigen::Vector3f(points.x[i], points.y[i], points.z[i])));
        if (d2 < reach * reach) {
          out.arms[i] |= static_cast<std::uint8_t>(1u << arm);
          ++near[arm][cluster[i]];
          break;
        }
      }
    }
  }
  for (std::size_t j = 0; j < k; ++j)
    for (int arm = 0; arm < 2; ++arm)
      if (near[arm][j] >= min_points) superpixel_arms[j] |= static_cast<std::uint8_t>(1u << arm);
  for (std::size_t j = 0; j < k; ++j) {
    if (superpixel_labels[j] == kObstacle || superpixel_labels[j] == kOther)
      superpixel_labels[j] = superpixel_arms[j] ? kObstacle : kOther;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (out.robot[i] || out.label[i] == kObject) continue;
    out.arms[i] = superpixel_arms[cluster[i]];
    out.label[i] = out.arms[i] ? kObstacle : kOther;
  }
}

}  // namespace baxter_guard
