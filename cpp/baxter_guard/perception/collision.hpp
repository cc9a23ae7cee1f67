#pragma once
// The collision pair of each arm and its filter (§3.5, eq. 13).

#include "baxter_guard/perception/classify.hpp"
#include "baxter_guard/perception/config.hpp"
#include "baxter_guard/perception/frame_result.hpp"
#include "baxter_guard/perception/surface_rules.hpp"

#include <Eigen/Core>

#include <vector>

namespace baxter_guard {

/// What the depth image says about the space in front of the robot model: a point the camera sees
/// through (the reading at its pixel lies beyond it by more than the noise margin) is empty.
struct FreeSpace {
  enum class Seen { Free, Occupied, Unknown };
  const std::uint16_t* depth = nullptr;  // intrinsics.height x intrinsics.width, 0 = no reading
  const Intrinsics* intrinsics = nullptr;
  const DepthNoise* noise = nullptr;
  /// What the camera says of `q` (camera frame): Free when the reading at its pixel lies beyond q by
  /// more than the noise margin, Occupied when it does not, Unknown without a reading or off the image.
  Seen seen(const Eigen::Vector3d& q) const;
  /// The sphere (x_k, r_k) carved by free space along the ray from p to x_k, sampled every 5 mm
  /// from the sphere's surface to half its radius deep: the distance from p to the first Occupied
  /// sample, or to the first of the Unknown samples just before it (a run of unknown samples between
  /// free ones, such as a projector shadow, is crossed; one before an occupied sample is not), or to
  /// the deepest sample. `surface` gets that point. Where the sphere's surface point is not seen
  /// through this is the sphere distance |p - x_k| - r_k itself.
  double carvedDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& centre, double radius,
                        Eigen::Vector3d& surface) const;
};

/// The guard method's obstacle points for the collision pair, with the sensor's noise averaged
/// out: a point's depth is the mean of the readings in its (2h+1) x (2h+1) pixel window (h =
/// kHalfWindow) that lie within the noise margin m(z) of its own reading, and the point is
/// re-projected through its own pixel (eq. 1). The nearest of many raw points is biased towards
/// the robot by the axial noise and the disparity steps (at 2 m, σ_z ≈ 6 mm and a step of 13 mm);
/// readings across an outline lie beyond the margin and are not mixed in.
struct DepthSmoothing {
  static constexpr int kHalfWindow = 2;
  const std::uint16_t* depth = nullptr;  // intrinsics.height x intrinsics.width, 0 = no reading
  const Intrinsics* intrinsics = nullptr;
  const DepthNoise* noise = nullptr;
  /// The smoothed point of the ROI point at `pixel` (v * width + u) whose reading is `z_m`.
  Eigen::Vector3d point(std::int32_t pixel, float z_m) const;
};

/// The robot model an obstacle point is measured against, one type per method.
class RobotSurface {
 public:
  virtual ~RobotSurface() = default;
  /// Signed distance from p to the model's surface; `surface` gets the model point towards p and
  /// `sphere` the x_k it lies on (-1 for a model without spheres).
  virtual double distance(const Eigen::Vector3d& p, Eigen::Vector3d& surface, std::int32_t& sphere) const = 0;
};

/// The paper's sphere model (eq. 13): |p - x_k| - r*_k over the arm's spheres, nearest first, ties
/// to the lowest k. With `directions` (guard method) r*_k is the radius towards p from its bin.
class SphereSurface : public RobotSurface {
 public:
  SphereSurface(const Eigen::Matrix3Xd& centres, const std::vector<double>& radii,
                const std::vector<std::int32_t>& spheres, const DirectionalRadii* directions = nullptr)
      : centres_(centres), radii_(radii), spheres_(spheres), directions_(directions) {}
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d& surface, std::int32_t& sphere) const override;
  /// r*_k of sphere k towards p.
  double radius(std::int32_t k, const Eigen::Vector3d& p) const {
    return directions_ ? directions_->radius(k, p.cast<float>(), radii_[k]) : radii_[k];
  }
  /// The distance from p to sphere k's surface, |p - x_k| - r*_k (negative inside); r_k gets r*_k towards p.
  double sphereDistance(std::int32_t k, const Eigen::Vector3d& p, double& r_k) const {
    r_k = radius(k, p);
    return (p - centres_.col(k)).norm() - r_k;
  }

 protected:
  const Eigen::Matrix3Xd& centres_;   // x_k
  const std::vector<double>& radii_;  // r*_k
  const std::vector<std::int32_t>& spheres_;
  const DirectionalRadii* directions_;
};

/// The guard method's sphere model carved by the depth image: the nearest few spheres by
/// |p - x_k| - r*_k, each carved by free space (FreeSpace::carvedDistance); the least carved distance.
class CarvedSphereSurface : public SphereSurface {
 public:
  static constexpr int kCarvedCandidates = 4;  // the nearest spheres of a point that are carved
  CarvedSphereSurface(const SphereSurface& spheres, const FreeSpace& free_space)
      : SphereSurface(spheres), free_space_(free_space) {}
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d& surface, std::int32_t& sphere) const override;

 private:
  const FreeSpace& free_space_;
};

/// The previous method's model: the fixed-radius neighbourhood R of the arm's movable segments.
class NeighbourhoodSurface : public RobotSurface {
 public:
  NeighbourhoodSurface(const std::vector<SegmentF>& segments, const std::vector<std::int32_t>& segment_ids,
                       double radius_m)
      : segments_(segments), segment_ids_(segment_ids), radius_m_(radius_m) {}
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d& surface, std::int32_t& sphere) const override;

 private:
  const std::vector<SegmentF>& segments_;
  const std::vector<std::int32_t>& segment_ids_;
  double radius_m_;
};

/// First-order filter of the obstacle-side collision point of one arm (eq. 13).
class CollisionFilter {
 public:
  /// `jump_reset_m` > 0: a raw point farther than this from the filtered one restarts the filter
  /// (the nearest point moved to another obstacle; averaging the two would invent a point between).
  explicit CollisionFilter(double k_fo, double jump_reset_m = 0.0) : k_fo_(k_fo), jump_reset_m_(jump_reset_m) {}
  /// p*_co(t) = k_fo p*_co(t-1) + (1 - k_fo) p_co(t); the first point after a gap passes as is.
  Eigen::Vector3d filter(const Eigen::Vector3d& p_co);
  /// The speed at which the reported distance shrinks (m/s, > 0 approaching): the change since the
  /// previous frame over the time between them, filtered with the same k_fo; 0 on the first frame
  /// of an obstacle (after a gap or a jump).
  double closingSpeed(double distance_m, double t_s);
  void reset() { has_ = false; }

 private:
  double k_fo_, jump_reset_m_;
  bool has_ = false;
  bool has_speed_ = false;  // a previous distance of the same obstacle exists
  double previous_distance_m_ = 0.0, previous_t_s_ = 0.0, speed_mps_ = 0.0;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
};

/// The raw pair (argmin over the arm's obstacle points of the surface distance), then the filter.
/// `conservative`: the reported pair is the nearer of the filtered and the raw one, so that the
/// filter's lag never reports an approaching obstacle farther than it was measured.
/// With `smoothing`, each obstacle point is its smoothed point (DepthSmoothing).
void collisionPair(const RoiPoints& points, const PointLabels& labels, int arm, const RobotSurface& surface,
                   CollisionFilter& filter, ArmCollision& out, bool conservative = false, double t_s = 0.0,
                   const DepthSmoothing* smoothing = nullptr);

}  // namespace baxter_guard
