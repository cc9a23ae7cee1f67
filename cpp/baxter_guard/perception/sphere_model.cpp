#include "baxter_guard/perception/sphere_model.hpp"

#include "baxter_guard/perception/quantile.hpp"

#include <algorithm>
#include <cmath>

namespace baxter_guard {

SphereModel::SphereModel(double filter_factor, int min_points, double initial_radius_m, double radius_quantile,
                         double envelope_quantile, bool seed_first_update, double envelope_motion_m,
                         int learned_updates)
    : k_fr_(filter_factor),
      min_points_(min_points),
      initial_radius_m_(initial_radius_m),
      radius_quantile_(radius_quantile),
      envelope_quantile_(envelope_quantile),
      seed_first_update_(seed_first_update),
      envelope_motion_m_(envelope_motion_m),
      learned_updates_(learned_updates) {}

void SphereModel::update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot,
                         const Eigen::Matrix3Xd& centres) {
  const auto k = static_cast<std::size_t>(centres.cols());
  if (radii_.size() != k) {  // r*_k(0): the paper starts from 0
    radii_.assign(k, initial_radius_m_);
    envelopes_.assign(k, initial_radius_m_);
    updates_.assign(k, 0);
    envelope_centres_ = centres;
  }
  raw_radii_.assign(k, 0.0f);
  raw_envelopes_.assign(k, 0.0f);
  // The distances |p - x_k| grouped by sphere (X_k: each robot point joins its nearest x_k).
  distances_.start(k);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (is_robot[i]) distances_.count(static_cast<std::size_t>(points.nearest_point[i]));
  distances_.layout();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (is_robot[i])
      distances_.add(static_cast<std::size_t>(points.nearest_point[i]), points.nearest_point_distance[i]);
  for (std::size_t s = 0; s < k; ++s) {
    const std::int64_t n = distances_.size(s);
    if (n == 0) continue;
    // r_k: the ceil(q n)-th smallest distance (q = 1: the paper's max |p - x_k|); R_k likewise.
    const auto first = distances_.group(s);
    raw_radii_[s] = quantile(first, n, radius_quantile_);
    raw_envelopes_[s] = quantile(first, n, envelope_quantile_);
  }
  for (std::size_t s = 0; s < k; ++s) {
    if (distances_.size(s) < min_points_) continue;  // T_k: too few visible points would shrink the sphere wrongly
    const double k_fr = seed_first_update_ && updates_[s] == 0 ? 0.0 : k_fr_;
    radii_[s] = k_fr * radii_[s] + (1.0 - k_fr) * raw_radii_[s];  // eq. 10
    // What a sphere's envelope bounds changes only as the sphere moves against the camera. Standing still,
    // it would grow from a hand resting within the noise margin beyond it, whose points stay robot: by
    // (1 - k_fr) of the margin a frame, until the hand is absorbed.
    const bool still = envelope_motion_m_ > 0.0 && isLearned(updates_[s], learned_updates_) &&
                       (centres.col(s) - envelope_centres_.col(s)).norm() < envelope_motion_m_;
    if (!still) {
      envelopes_[s] = k_fr * envelopes_[s] + (1.0 - k_fr) * raw_envelopes_[s];
      envelope_centres_.col(s) = centres.col(s);
    }
    ++updates_[s];
  }
  radii_out_ = radii_;
  envelopes_out_ = envelopes_;
}

void SphereModel::applyOcclusionPrior(const std::vector<std::int32_t>& point_segment) {
  const std::size_t k = radii_.size();
  std::int32_t segments = 0;
  for (std::size_t s = 0; s < k; ++s) segments = std::max(segments, point_segment[s] + 1);
  segment_radius_.assign(static_cast<std::size_t>(segments), 0.0);
  segment_envelope_.assign(static_cast<std::size_t>(segments), 0.0);
  for (std::size_t s = 0; s < k; ++s) {
    if (updates_[s] == 0) continue;
    const auto g = static_cast<std::size_t>(point_segment[s]);
    segment_radius_[g] = std::max(segment_radius_[g], radii_[s]);
    segment_envelope_[g] = std::max(segment_envelope_[g], envelopes_[s]);
  }
  for (std::size_t s = 0; s < k; ++s) {
    if (updates_[s] > 0) continue;
    const auto g = static_cast<std::size_t>(point_segment[s]);
    radii_out_[s] = std::max(radii_[s], segment_radius_[g]);
    envelopes_out_[s] = std::max(envelopes_[s], segment_envelope_[g]);
  }
}

}  // namespace baxter_guard
