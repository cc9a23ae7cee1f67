#include "baxter_guard/perception/sphere_model.hpp"

#include <algorithm>
#include <cmath>

namespace baxter_guard {

SphereModel::SphereModel(double filter_factor, int min_points, double initial_radius_m, double radius_quantile)
    : k_fr_(filter_factor), min_points_(min_points), initial_radius_m_(initial_radius_m), radius_quantile_(radius_quantile) {}

void SphereModel::update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot, int sphere_count) {
  const auto k = static_cast<std::size_t>(sphere_count);
  if (radii_.size() != k) radii_.assign(k, initial_radius_m_);  // r*_k(0): the paper starts from 0
  counts_.assign(k, 0);
  raw_radii_.assign(k, 0.0f);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (is_robot[i]) ++counts_[static_cast<std::size_t>(points.nearest_point[i])];  // X_k: nearest x_k
  // The distances |p - x_k| grouped by sphere (a counting sort; the buffers are reused).
  offsets_.assign(k + 1, 0);
  for (std::size_t s = 0; s < k; ++s) offsets_[s + 1] = offsets_[s] + counts_[s];
  fill_.assign(offsets_.begin(), offsets_.end() - 1);
  distances_.resize(static_cast<std::size_t>(offsets_[k]));
  for (std::size_t i = 0; i < points.size(); ++i)
    if (is_robot[i]) distances_[static_cast<std::size_t>(fill_[points.nearest_point[i]]++)] = points.nearest_point_distance[i];
  for (std::size_t s = 0; s < k; ++s) {
    const std::int64_t n = counts_[s];
    if (n == 0) continue;
    // r_k: the ceil(q n)-th smallest distance (q = 1: the paper's max |p - x_k|).
    const auto rank = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(radius_quantile_ * static_cast<double>(n))), 1, n);
    const auto first = distances_.begin() + offsets_[s];
    std::nth_element(first, first + (rank - 1), first + n);
    raw_radii_[s] = first[rank - 1];
  }
  for (std::size_t s = 0; s < k; ++s)
    if (counts_[s] >= min_points_)  // T_k: too few visible points would shrink the sphere wrongly
      radii_[s] = k_fr_ * radii_[s] + (1.0 - k_fr_) * raw_radii_[s];  // eq. 10
}

}  // namespace baxter_guard
