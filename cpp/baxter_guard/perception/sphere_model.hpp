#pragma once
// The simplified robot model (§3.3): a sphere at every interpolation point x_k whose radius
// grows to contain the robot points assigned to it, filtered by eq. 10.

#include "baxter_guard/perception/roi.hpp"

#include <cstdint>
#include <vector>

namespace baxter_guard {

class SphereModel {
 public:
  SphereModel(double filter_factor, int min_points, double initial_radius_m);

  /// One update (§3.3.3): robot points (is_robot[i] != 0) join their nearest x_k; spheres with at
  /// least T_k points take r_k = max distance through the filter of eq. 10. `sphere_count` is the
  /// number of x_k this frame; a change resets the radii.
  void update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot, int sphere_count);
  void reset() { radii_.clear(); }

  /// Filtered radii r*_k.
  const std::vector<double>& radii() const { return radii_; }
  /// Robot points assigned to each sphere in the last update.
  const std::vector<std::int64_t>& counts() const { return counts_; }

 private:
  double k_fr_;
  int min_points_;
  double initial_radius_m_;
  std::vector<double> radii_;
  std::vector<std::int64_t> counts_;
  std::vector<float> raw_radii_;
};

}  // namespace baxter_guard
