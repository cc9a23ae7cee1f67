#include "baxter_guard/perception/directional_radii.hpp"

#include "baxter_guard/perception/quantile.hpp"

#include <algorithm>
#include <cmath>

namespace baxter_guard {

int directionBin(const Eigen::Vector3f& u) {
  const float ax = std::abs(u.x()), ay = std::abs(u.y()), az = std::abs(u.z());
  int axis = 0;
  float a = u.y(), b = u.z(), c = u.x();
  if (ay > ax && ay >= az)
    axis = 1, a = u.z(), b = u.x(), c = u.y();
  else if (az > ax && az > ay)
    axis = 2, a = u.x(), b = u.y(), c = u.z();
  const int face = 2 * axis + (c < 0.0f ? 1 : 0);
  return 4 * face + (a > 0.0f ? 2 : 0) + (b > 0.0f ? 1 : 0);
}

DirectionalRadii::DirectionalRadii(double filter_factor, int min_points, double radius_quantile, bool seed_first_update,
                                   int learned_updates)
    : k_fr_(filter_factor),
      min_points_(min_points),
      radius_quantile_(radius_quantile),
      seed_first_update_(seed_first_update),
      learned_updates_(learned_updates) {}

void DirectionalRadii::setSkeleton(const Skeleton& skeleton) {
  link_from_camera_.resize(skeleton.segment_rotation_camera.size());
  for (std::size_t s = 0; s < link_from_camera_.size(); ++s)
    link_from_camera_[s] = skeleton.segment_rotation_camera[s].transpose().cast<float>();
  centres_ = skeleton.points_camera.cast<float>();
  point_segment_ = skeleton.point_segment;
}

int DirectionalRadii::bin(std::int32_t k, const Eigen::Vector3f& p_camera) const {
  const std::int32_t segment = point_segment_[static_cast<std::size_t>(k)];
  return directionBin(link_from_camera_[static_cast<std::size_t>(segment)] * (p_camera - centres_.col(k)));
}

double DirectionalRadii::radius(std::int32_t k, const Eigen::Vector3f& p_camera, double fallback) const {
  if (maxRadius(k) <= 0.0) return fallback;
  const std::size_t g = static_cast<std::size_t>(k) * kDirectionBins + static_cast<std::size_t>(bin(k, p_camera));
  return learned(g) ? radii_[g] : fallback;
}

void DirectionalRadii::update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot) {
  const auto spheres = static_cast<std::size_t>(centres_.cols());
  const std::size_t groups = spheres * kDirectionBins;
  if (radii_.size() != groups) {
    radii_.assign(groups, 0.0);
    updates_.assign(groups, 0);
  }
  // The distances |p - x_k| grouped by (sphere, bin).
  const std::size_t n = points.size();
  group_.resize(n);
  distances_.start(groups);
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_robot[i]) continue;
    const std::int32_t k = points.nearest_point[i];
    group_[i] = k * kDirectionBins + bin(k, Eigen::Vector3f(points.x[i], points.y[i], points.z[i]));
    distances_.count(static_cast<std::size_t>(group_[i]));
  }
  distances_.layout();
  for (std::size_t i = 0; i < n; ++i)
    if (is_robot[i]) distances_.add(static_cast<std::size_t>(group_[i]), points.nearest_point_distance[i]);
  for (std::size_t g = 0; g < groups; ++g) {
    const std::int64_t count = distances_.size(g);
    if (count < min_points_) continue;  // T_k, as for a whole sphere
    const auto first = distances_.group(g);
    const double raw_radius = quantile(first, count, radius_quantile_);
    const double k_fr = seed_first_update_ && updates_[g] == 0 ? 0.0 : k_fr_;
    radii_[g] = k_fr * radii_[g] + (1.0 - k_fr) * raw_radius;  // eq. 10, per bin
    ++updates_[g];
  }
  max_radius_.assign(spheres, 0.0);
  for (std::size_t g = 0; g < groups; ++g)
    if (learned(g)) max_radius_[g / kDirectionBins] = std::max(max_radius_[g / kDirectionBins], radii_[g]);
}

}  // namespace baxter_guard
