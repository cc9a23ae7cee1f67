#pragma once
// The simplified robot model (§3.3): a sphere at every interpolation point x_k whose radius
// grows to contain the robot points assigned to it, filtered by eq. 10.
//
// The paper's raw radius r_k is the largest |p − x_k| over the sphere's points X_k. A maximum of
// n noisy depths is biased outward by about σ·sqrt(2 ln n) (the Kinect's σ_z is ~1 cm at 2.5 m),
// so r_k is taken as a quantile q of those distances: the ⌈q·n⌉-th smallest; q = 1 is the max.

#include "baxter_guard/perception/grouped_values.hpp"
#include "baxter_guard/perception/learned.hpp"
#include "baxter_guard/perception/roi.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace baxter_guard {

class SphereModel {
 public:
  /// radius_quantile q in (0, 1]: r_k is the ⌈q·n_k⌉-th smallest |p − x_k| of its n_k points;
  /// envelope_quantile the same for the envelope R_k that bounds the robot's points.
  /// `seed_first_update`: a sphere's first update sets r*_k = r_k (and R*_k) instead of filtering
  /// from initial_radius_m, so the model is whole after one frame rather than after ~1/(1 - k_fr).
  /// `envelope_motion_m` > 0: once a sphere has `learned_updates` updates, its envelope is updated only on
  /// frames where its centre has moved at least that far from where the envelope was last updated.
  SphereModel(double filter_factor, int min_points, double initial_radius_m, double radius_quantile = 1.0,
              double envelope_quantile = 1.0, bool seed_first_update = false, double envelope_motion_m = 0.0,
              int learned_updates = 0);

  /// One update (§3.3.3): robot points (is_robot[i] != 0) join their nearest x_k; spheres with at
  /// least T_k points take r_k (the q-quantile distance) through the filter of eq. 10, and R_k likewise
  /// (see the constructor for when a learned sphere's envelope is not updated). `centres` are this
  /// frame's x_k (camera frame, metres); their number is the number of spheres, and a change resets them.
  void update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot, const Eigen::Matrix3Xd& centres);
  /// Forgets the model: until the next update no sphere has a radius, an envelope or an update.
  void reset() {
    radii_.clear(), envelopes_.clear(), radii_out_.clear(), envelopes_out_.clear(), envelope_centres_.resize(3, 0);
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
  double envelope_motion_m_;
  int learned_updates_;
  std::vector<double> radii_, envelopes_, radii_out_, envelopes_out_;
  Eigen::Matrix3Xd envelope_centres_;  // where each sphere's envelope was last updated
  std::vector<std::int32_t> updates_;
  std::vector<double> segment_radius_, segment_envelope_;
  std::vector<float> raw_radii_, raw_envelopes_;
  GroupedValues distances_;  // |p - x_k| of the last update's robot points, by sphere
};

}  // namespace baxter_guard
