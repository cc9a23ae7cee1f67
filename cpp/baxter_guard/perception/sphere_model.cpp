#include "baxter_guard/perception/sphere_model.hpp"

#include <algorithm>

namespace baxter_guard {

SphereModel::SphereModel(double filter_factor, int min_points, double initial_radius_m)
    : k_fr_(filter_factor), min_points_(min_points), initial_radius_m_(initial_radius_m) {}

void SphereModel::update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot, int sphere_count) {
  const auto k = static_cast<std::size_t>(sphere_count);
  if (radii_.size() != k) radii_.assign(k, initial_radius_m_);  // r*_k(0): the paper starts from 0
  counts_.assign(k, 0);
  raw_radii_.assign(k, 0.0f);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!is_robot[i]) continue;
    const auto sphere = static_cast<std::size_t>(points.nearest_point[i]);
    ++counts_[sphere];
    raw_radii_[sphere] = std::max(raw_radii_[sphere], points.nearest_point_distance[i]);  // r_k = max |p - x_k|
  }
  for (std::size_t s = 0; s < k; ++s)
    if (counts_[s] >= min_points_)  // T_k: too few visible points would shrink the sphere wrongly
      radii_[s] = k_fr_ * radii_[s] + (1.0 - k_fr_) * raw_radii_[s];  // eq. 10
}

}  // namespace baxter_guard
