#pragma once
// The kinematic skeleton (paper §2.2, §3.1): segments between consecutive joint origins and the
// interpolation points x_k on them (eq. 5), placed in the camera frame with T_camera_base (eq. 3).

#include "baxter_guard/kinematics/robot_model.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace baxter_guard {

/// Which part of the robot a segment belongs to. The values are the ones the bindings expose.
enum class Arm : std::int8_t { Body = 0, Left = 1, Right = 2 };

/// A point fixed in a link frame: the frame origin plus an offset in that frame (metres).
struct SkeletonPoint {
  std::string frame;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

/// A polyline of the skeleton; each pair of consecutive points is one segment.
struct SkeletonChain {
  std::string name;
  Arm arm = Arm::Body;
  std::vector<SkeletonPoint> points;
  /// Segments with index >= this one are movable links of `arm` (eq. 12); -1 when none move.
  int first_movable_segment = -1;
};

/// The whole skeleton: fixed body chains, one or more chains per arm, and the end-effector of each arm.
struct SkeletonDefinition {
  std::vector<SkeletonChain> chains;
  std::array<SkeletonPoint, 2> end_effectors;  // [0] left, [1] right (eq. 11)
  /// The tool's approach axis in each end-effector frame (beyond the end-effector along it lies
  /// only what the gripper holds); zero where the definition does not declare one.
  std::array<Eigen::Vector3d, 2> end_effector_approach = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
};

/// The skeleton at one configuration, in the camera frame. Buffers are reused across compute() calls.
struct Skeleton {
  Eigen::Matrix3Xd segment_start_camera;  // X_i of each segment
  Eigen::Matrix3Xd segment_end_camera;    // X_{i+1} of each segment
  /// R_camera_link of the link frame that carries each segment (the frame of its start point).
  std::vector<Eigen::Matrix3d> segment_rotation_camera;
  std::vector<std::int8_t> segment_arm;  // Arm of each segment
  std::vector<std::uint8_t> segment_movable;
  std::vector<std::int32_t> segment_first_point;         // index of the segment's j = 0 point in points_camera
  std::vector<std::int32_t> segment_divisions;           // m of eq. 5 for the segment
  std::vector<std::uint8_t> segment_closes_chain;        // 1 if the segment also holds its j = m point
  Eigen::Matrix3Xd points_camera;                        // interpolation points x_k (eq. 5)
  std::vector<std::int32_t> point_segment;               // segment of each x_k
  Eigen::Matrix<double, 3, 2> end_effectors_camera;      // columns: left, right
  Eigen::Matrix<double, 3, 2> end_effector_axes_camera;  // declared approach axes, unit (zero: none declared)
};

/// Resolves a SkeletonDefinition against a RobotModel once, then computes skeletons per frame.
class SkeletonModel {
 public:
  /// Validates every frame name and index; throws std::invalid_argument naming the bad entry.
  SkeletonModel(const RobotModel& robot, SkeletonDefinition definition, double spacing_m);

  /// Upper bound on the distance between consecutive interpolation points on a segment (metres).
  double spacing() const { return spacing_m_; }
  /// Number of segments: the same for every configuration.
  int segmentCount() const { return static_cast<int>(segment_names_.size()); }
  /// "chain: from -> to" for each segment.
  const std::vector<std::string>& segmentNames() const { return segment_names_; }
  const SkeletonDefinition& definition() const { return definition_; }

  /// Eq. 3 and 5 for link poses T_base_frame (from RobotModel::forwardKinematics).
  void compute(const std::vector<Eigen::Isometry3d>& T_base_frame, const Eigen::Isometry3d& T_camera_base,
               Skeleton& out) const;

 private:
  struct ResolvedPoint {
    int frame;
    Eigen::Vector3d offset;
  };
  struct ResolvedSegment {
    ResolvedPoint start, end;
    Arm arm;
    bool movable;
    bool closes_chain;  // the last segment of its chain also emits its end point
  };

  static Eigen::Vector3d place(const ResolvedPoint& p, const std::vector<Eigen::Isometry3d>& T_base_frame,
                               const Eigen::Isometry3d& T_camera_base);

  SkeletonDefinition definition_;
  double spacing_m_;
  std::size_t frame_count_;
  std::vector<ResolvedSegment> segments_;
  std::vector<std::string> segment_names_;
  std::array<ResolvedPoint, 2> end_effectors_;
  std::array<Eigen::Vector3d, 2> approach_;  // unit, or zero
};

}  // namespace baxter_guard
