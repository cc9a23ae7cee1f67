#pragma once
// The simplified robot model (§3.3): a sphere at every interpolation point x_k whose radius
// grows to contain the robot points assigned to it, filtered by eq. 10.
//
// The paper's raw radius r_k is the largest |p − x_k| over the sphere's points X_k. A maximum of
// n noisy depths is biased outward by about σ·sqrt(2 ln n) (the Kinect's σ_z is ~1 cm at 2.5 m),
// so r_k is taken as a quantile q of those distances: the ⌈q·n⌉-th smallest; q = 1 is the max.

#include "baxter_guard/perception/grouped_values.hpp"
#include "baxter_guard/perception/roi.hpp"

#include <cstdint>
#include <vector>

namespace baxter_guard {

class SphereModel {
 public:
  /// radius_quantile q in (0, 1]: r_k is the ⌈q·n_k⌉-th smallest |p − x_k| of its n_k points;
  /// envelope_quantile the same for the envelope R_k that bounds the robot's points.
  /// `seed_first_update`: a sphere's first update sets r*_k = r_k (and R*_k) instead of filtering
  /// from initial_radius_m, so the model is whole after one frame rather than after ~1/(1 - k_fr).
  SphereModel(double filter_factor, int min_points, double initial_radius_m, double radius_quantile = 1.0,
              double envelope_quantile = 1.0, bool seed_first_update = false);

  /// One update (§3.3.3): robot points (is_robot[i] != 0) join their nearest x_k; spheres with at
  /// least T_k points take r_k (the q-quantile distance) through the filter of eq. 10.
  /// `sphere_count` is the number of x_k this frame; a change resets the radii.
  void update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot, int sphere_count);
  /// Forgets the model: until the next update no sphere has a radius, an envelope or an update.
  void reset() {
    radii_.clear(), envelopes_.clear(), radii_out_.clear(), envelopes_out_.clear();
    updates_.clear(), distances_.clear();
  }

  /// Spheres never updated take the largest filtered radius of the updated spheres on their
  /// segment (`point_segment`: the segment of each x_k); their envelope likewise. A sphere the
  /// camera has not seen yet is then no thinner than the visible part of its link.
  void applyOcclusionPrior(const std::vector<std::int32_t>& point_segment);

  /// Filtered radii r*_k (after applyOcclusionPrior, the prior where a sphere was never updated).
  const std::vector<double>& radii() const { return radii_out_; }
  /// Filtered envelopes R*_k: the robot points of sphere k lie within this distance of x_k.
  const std::vector<double>& envelopes() const { return envelopes_out_; }
  /// How many frames updated each sphere since the last reset.
  const std::vector<std::int32_t>& updates() const { return updates_; }
  /// Robot points assigned to each sphere in the last update.
  const std::vector<std::int64_t>& counts() const { return distances_.sizes(); }

 private:
  double k_fr_;
  int min_points_;
  double initial_radius_m_;
  double radius_quantile_;
  double envelope_quantile_;
  bool seed_first_update_;
  std::vector<double> radii_, envelopes_, radii_out_, envelopes_out_;
  std::vector<std::int32_t> updates_;
  std::vector<double> segment_radius_, segment_envelope_;
  std::vector<float> raw_radii_, raw_envelopes_;
  GroupedValues distances_;  // |p - x_k| of the last update's robot points, by sphere
};

}  // namespace baxter_guard
