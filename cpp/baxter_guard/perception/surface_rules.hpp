#pragma once
// The guard method's point-by-point rules on top of the paper's superpixels (docs/pipeline.md,
// "The guard method"): robot superpixels refined against the learned sphere envelopes, the object
// to operate held to touching the gripper, and obstacles found by their nearest points to the
// sphere-model surface, the measure of eq. 13, instead of their superpixel mean to the axis (eq. 12).

#include "baxter_guard/perception/classify.hpp"
#include "baxter_guard/perception/directional_radii.hpp"
#include "baxter_guard/perception/learned.hpp"
#include "baxter_guard/perception/roi.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace baxter_guard {

/// Axial noise of the depth sensor, sigma_z(z) = a + b (z - 0.4)^2 metres (Kinect v1: Nguyen,
/// Izadi & Lovell 2012), and the margin `sigmas` sigma_z, at least `min_m`, that a measured surface
/// point may lie beyond the true surface.
struct DepthNoise {
  double a_m = 0.0012, b_per_m = 0.0019, sigmas = 3.0, min_m = 0.01;
  float margin(float z_m) const;
};

/// The learned sphere model as the rules see it: x_k, r*_k, the envelopes R*_k and how often each
/// sphere was updated; a sphere is learned after `learned_updates` updates. With `directions`, the
/// radius of sphere k towards a point is that of its learned direction bin.
struct SphereView {
  const Eigen::Matrix3Xd* centres = nullptr;
  const std::vector<double>* radii = nullptr;
  const std::vector<double>* envelopes = nullptr;
  const std::vector<std::int32_t>* updates = nullptr;
  int learned_updates = 0;
  const DirectionalRadii* directions = nullptr;
  bool learned(std::int32_t k) const { return isLearned((*updates)[k], learned_updates); }
  /// r*_k towards p (camera frame), and an upper bound of it over all directions.
  double radius(std::int32_t k, const Eigen::Vector3f& p) const {
    return directions ? directions->radius(k, p, (*radii)[k]) : (*radii)[k];
  }
  double radiusBound(std::int32_t k) const {
    return directions ? std::max((*radii)[k], directions->maxRadius(k)) : (*radii)[k];
  }
};

/// Per-frame scratch of requireObjectContact and surfaceObstacles, reused across frames.
struct SurfaceBuffers {
  std::vector<float> nearest2;                    // per superpixel: squared distance to an end-effector
  std::vector<float> beyond_nearest2;             // per superpixel and arm: of its points beyond the tool
  std::vector<std::int8_t> beyond;                // per point: 1 + the arm whose tool it lies beyond, or 0
  std::array<std::vector<std::int32_t>, 2> near;  // per arm and superpixel: points within d_obs
  Eigen::Matrix3Xf centres;                       // x_k in single precision
};

/// Which of refineRobot's rules apply.
struct RefineRules {
  bool refine = true;             // release and absorb against the learned envelopes at all
  bool union_of_spheres = true;   // release only outside every learned envelope
  bool release_unlearned = true;  // a sphere not learned yet releases by the model's largest envelope
  /// With release_unlearned: which spheres are on movable links (1). When given, an unlearned sphere of a
  /// movable link releases by the largest learned envelope of the movable links' spheres (the body's
  /// are thicker than any link); otherwise, and for the body's spheres, by the whole model's.
  const std::vector<std::uint8_t>* movable_spheres = nullptr;
};

/// Robot points, before the sphere update (uses the previous frame's model). In a robot superpixel
/// (eq. 9) a point stays robot unless its sphere is learned and it lies more than the noise margin
/// outside that sphere's envelope (|p - x_k*| > R*_k + margin) and, with `union_of_spheres`, outside
/// every learned sphere's envelope by the margin too (the model is the union of its spheres: near
/// where links meet, the nearest x_k is not always the sphere that holds p); released points become
/// label kOther. Outside robot superpixels, a point inside a
/// learned envelope (|p - x_k*| <= R*_k) is robot. `out.model` marks the points that update the
/// sphere model: the robot points of robot superpixels only, so an envelope never grows from what
/// it absorbed. With `release_unlearned`, a robot superpixel's point whose sphere is not learned
/// yet is released when it lies beyond the largest learned envelope of the whole model by the noise
/// margin (a sphere first seen while a person touches it would otherwise learn the person; no link
/// is thicker than the thickest part of the robot seen so far). With `refine` false the paper's
/// labels stand and `out.model` = `out.robot`.
void refineRobot(const RoiPoints& points, const std::vector<std::int32_t>& cluster,
                 const std::vector<std::int8_t>& superpixel_labels, const SphereView& spheres, const DepthNoise& noise,
                 const RefineRules& rules, PointLabels& out);

/// The object held in the gripper, which a robot superpixel absorbs (it touches the gripper) and
/// which is within d_TH of the skeleton: nothing of the robot lies beyond its end-effector along
/// the tool's approach axis (declared per end-effector in the skeleton definition; arms without
/// one are left alone), so a robot point whose nearest x_k is on an arm's last
/// segment and which lies beyond that arm's end-effector by more than the noise margin,
/// (p - e_a) . z_a > m(z_p), is not robot (nor does it update the model). The points beyond the tool
/// of one superpixel are the object to operate (kObject) when the nearest of them is within
/// `contact_m` of the end-effector, as the contact rule asks of eq. 11's object; otherwise other.
void holdBeyondTool(const RoiPoints& points, const std::vector<std::int32_t>& cluster,
                    const std::vector<std::int8_t>& superpixel_labels, const Skeleton& skeleton, const ArmLinks& links,
                    const DepthNoise& noise, double contact_m, SurfaceBuffers& buffers, PointLabels& out);

/// Eq. 11 held to contact: an object superpixel whose nearest point is `contact_m` or farther from
/// both end-effectors is not the object (its label becomes kOther, its points candidates).
void requireObjectContact(const RoiPoints& points, const std::vector<std::int32_t>& cluster,
                          const Eigen::Matrix<double, 3, 2>& end_effectors, double contact_m,
                          std::vector<std::int8_t>& superpixel_labels, SurfaceBuffers& buffers, PointLabels& out);

/// Obstacles measured on the sphere surface: a non-robot point of a non-object superpixel is near
/// arm a when delta_a(p) = min_k (|p - x_k| - r*_k) < d_obs over a's movable-link spheres; a
/// superpixel with at least `min_points` such points is an obstacle of a, and its non-robot points
/// are a's obstacle points. Replaces eq. 12's labels and bit masks.
void surfaceObstacles(const RoiPoints& points, const std::vector<std::int32_t>& cluster, const SphereView& spheres,
                      const ArmLinks& links, double obstacle_radius_m, int min_points,
                      std::vector<std::int8_t>& superpixel_labels, std::vector<std::uint8_t>& superpixel_arms,
                      SurfaceBuffers& buffers, PointLabels& out);

}  // namespace baxter_guard
