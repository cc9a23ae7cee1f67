#pragma once
// Sphere centres that move to fit what the camera sees (guard method, docs/pipeline.md stage 6). The
// paper centres sphere k on its skeleton point x_k. A calibration error of T_camera_base (2 cm and 1.5°
// put the forearm 5-7 cm beside its skeleton at 2.5 m) puts the robot's points off centre; the radius
// of eq. 10 then grows to reach them and the sphere stands out of the link on the other side, where an
// obstacle is reported too near.
//
// Only one direction of the error is observable. Along the viewing ray the camera sees the near half
// of a link, whose depth depends on the unknown radius; along the link the points are split between
// neighbouring spheres. Across both, n_g = unit(a_g × v_g) (a_g the link's direction, v_g the viewing
// ray to its middle), the camera sees both edges of the link's outline. So each movable segment g keeps
// an offset o_g (camera frame) that moves all of its centres, c_k = x_k + o_g. Per update, each sphere
// of g with at least T_k points gives the middle of its outline across the link (the mean of the 5 %
// and 95 % quantiles of n_g · (p − c_k)) when both edges are the link's own (just beyond each, the
// camera does not see something nearer) and the outline has not widened beyond its filtered width by
// more than the noise margin (a hand absorbed into the robot points); o_g moves by the filter of eq. 10
// towards the median of those middles, |o_g| at most max_offset_m.

#include "baxter_guard/kinematics/skeleton.hpp"
#include "baxter_guard/perception/collision.hpp"
#include "baxter_guard/perception/grouped_values.hpp"
#include "baxter_guard/perception/roi_points.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace baxter_guard {

/// The quantile of the points' positions across the link taken for each edge of the silhouette.
inline constexpr double kExtentQuantile = 0.05;
/// Where each edge is tested: this fraction of the width between the two quantiles beyond it, plus
/// kBeyondEdgeMinM (the quantile lies inside the outline by about a tenth of the width).
inline constexpr double kBeyondEdge = 0.2;
inline constexpr double kBeyondEdgeMinM = 0.01;
/// How far beyond that, and in what steps, the edge test looks for a reading (see outlineEdge).
inline constexpr double kEdgeSearchM = 0.06;
inline constexpr double kEdgeStepM = 0.005;

class SphereCentres {
 public:
  /// The sphere model's k_fr and T_k; each offset is at most `max_offset_m` long.
  SphereCentres(double filter_factor, int min_points, double max_offset_m);

  /// Moves each x_k by its segment's offset, c_k = x_k + o_g (nothing before the first update).
  void apply(Skeleton& skeleton) const;
  /// One update with the points that update the sphere model (is_robot[i] != 0), each of its nearest
  /// centre, for `skeleton` as apply() left it this frame. A change of segment or sphere count resets.
  void update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot, const Skeleton& skeleton,
              const FreeSpace& free_space);
  /// Forgets every offset.
  void reset() { offsets_.resize(3, 0), widths_.clear(), updates_.clear(); }

  /// The offset of each segment (camera frame, metres): zero for fixed segments and before an update.
  const Eigen::Matrix3Xd& offsets() const { return offsets_; }

 private:
  double k_fr_;
  int min_points_;
  double max_offset_m_;
  Eigen::Matrix3Xd offsets_;    // o of each segment
  std::vector<double> widths_;  // W_k: the filtered width of each sphere's outline across its link
  std::vector<std::int32_t> updates_;
  // Update scratch: n of each segment, the points' positions across their link grouped by sphere,
  // and the outline middles of each segment's spheres.
  Eigen::Matrix3Xd across_;
  GroupedValues across_positions_;
  std::vector<std::vector<double>> middles_;
};

}  // namespace baxter_guard
