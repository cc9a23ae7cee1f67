#pragma once
// What one call of Pipeline::process produces (docs/formats.md).

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace baxter_guard {

/// Label codes per pixel and per superpixel (docs/formats.md).
enum Label : std::uint8_t { kNone = 0, kRobot = 1, kObstacle = 2, kObject = 3, kOther = 4 };
constexpr std::int8_t kEmptySuperpixel = -1;

/// The collision pair of one arm (§3.5), camera frame.
struct ArmCollision {
  bool valid = false;     // an obstacle of this arm was found this frame
  double distance = 0.0;  // filtered (eq. 13)
  double distance_raw = 0.0;
  Eigen::Vector3d p_robot = Eigen::Vector3d::Zero();     // on the robot model's surface
  Eigen::Vector3d p_obstacle = Eigen::Vector3d::Zero();  // p*_co (eq. 13)
  Eigen::Vector3d p_robot_raw = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_obstacle_raw = Eigen::Vector3d::Zero();
  std::int32_t sphere = -1;   // x_k of the filtered pair (proposed method), -1 otherwise
  std::int32_t segment = -1;  // the arm's movable skeleton segment nearest p_robot: the link the pair acts on
  std::int64_t obstacle_points = 0;
  double closing_speed_mps = 0.0;  // how fast `distance` shrinks (filtered; > 0 approaching)
};

struct FrameResult {
  int width = 0, height = 0;
  std::vector<std::uint8_t> labels;            // height x width, Label codes
  std::vector<float> superpixel_means;         // 3 per superpixel
  std::vector<std::int8_t> superpixel_labels;  // Label or kEmptySuperpixel
  std::vector<std::int64_t> superpixel_sizes;
  std::vector<std::uint8_t> superpixel_obstacle_arms;  // bit 0 left, bit 1 right
  Eigen::Matrix3Xd sphere_centres;                     // x_k
  std::vector<double> sphere_radii;                    // r*_k
  std::vector<std::int64_t> sphere_counts;
  std::array<ArmCollision, 2> arms;  // left, right
  std::int64_t valid_points = 0, roi_points = 0, robot_points = 0;
  std::vector<std::pair<std::string, double>> timings_ms;  // stage -> milliseconds, in pipeline order
};

}  // namespace baxter_guard
