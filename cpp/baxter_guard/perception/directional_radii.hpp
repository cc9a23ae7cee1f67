#pragma once
// The sphere radius per direction (guard method): a link is not round about its skeleton. An elbow
// housing reaches 3 cm farther above the joint than in front of it, so one radius per sphere is too
// thin on one side (an obstacle there is reported farther than it is) and too thick on another
// (reported nearer). Each sphere therefore also keeps, per direction bin in its link's frame (the
// bins turn with the link), a radius r*_kb by the rule and filter of eq. 10 over the robot points of
// that bin; a bin is learned after as many updates as a sphere, and until then the sphere's own r*_k
// stands for it. The distances of stages 8 and 9 use r*_kb towards the point measured.

#include "baxter_guard/kinematics/skeleton.hpp"
#include "baxter_guard/perception/grouped_values.hpp"
#include "baxter_guard/perception/learned.hpp"
#include "baxter_guard/perception/roi.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace baxter_guard {

/// Direction bins of a cube map: the face of the largest |component| (6), split by the signs of
/// the two other components (4 quadrants); each bin spans about 45 degrees by 45 degrees.
inline constexpr int kDirectionBins = 24;

/// The bin of direction `u` (any length; the zero vector falls in bin 0).
int directionBin(const Eigen::Vector3f& u);

class DirectionalRadii {
 public:
  /// The same filter factor k_fr, minimum count T_k, quantile and first-update rule as the
  /// SphereModel; `learned_updates` updates make a bin learned.
  DirectionalRadii(double filter_factor, int min_points, double radius_quantile, bool seed_first_update,
                   int learned_updates);

  /// One update with the points that update the sphere model (is_robot[i] != 0), each in the bin of
  /// its nearest x_k, in the frame of that x_k's segment, for the skeleton of the last setSkeleton().
  /// A change of sphere count resets.
  void update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot);
  /// Forgets every bin: until the next update every query falls back to the sphere's own radius.
  void reset() { radii_.clear(), updates_.clear(), max_radius_.clear(); }

  /// Sets the skeleton that later queries place their points against (this frame's).
  void setSkeleton(const Skeleton& skeleton);
  /// The bin of point p (camera frame) seen from sphere k of the current skeleton.
  int bin(std::int32_t k, const Eigen::Vector3f& p_camera) const;
  /// r*_kb of sphere k towards p when that bin is learned, otherwise `fallback`.
  double radius(std::int32_t k, const Eigen::Vector3f& p_camera, double fallback) const;
  /// The largest learned r*_kb of sphere k (0 when none is learned): a bound for pruning.
  double maxRadius(std::int32_t k) const {
    return k < static_cast<std::int32_t>(max_radius_.size()) ? max_radius_[k] : 0.0;
  }
  /// Updates of each (sphere, bin), index k * kDirectionBins + b.
  const std::vector<std::int32_t>& updates() const { return updates_; }
  const std::vector<double>& radii() const { return radii_; }

 private:
  bool learned(std::size_t g) const { return g < updates_.size() && isLearned(updates_[g], learned_updates_); }

  double k_fr_;
  int min_points_;
  double radius_quantile_;
  bool seed_first_update_;
  int learned_updates_;
  std::vector<double> radii_, max_radius_;
  std::vector<std::int32_t> updates_;
  // This frame's rotation from the camera frame to each segment's link frame (R_camera_link^T),
  // and the centres x_k.
  std::vector<Eigen::Matrix3f> link_from_camera_;
  Eigen::Matrix3Xf centres_;
  std::vector<std::int32_t> point_segment_;
  // Update scratch: the distances of the points of group g = k * kDirectionBins + b.
  std::vector<std::int32_t> group_;
  GroupedValues distances_;
};

}  // namespace baxter_guard
