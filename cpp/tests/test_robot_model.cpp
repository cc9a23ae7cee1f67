#include "baxter_guard/kinematics/robot_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using baxter_guard::RobotModel;

namespace {

const std::string kUrdf = std::string(BAXTER_GUARD_URDF_DIR) + "/test_dual_arm.urdf";

Eigen::Vector3d position(const RobotModel& robot, const std::vector<Eigen::Isometry3d>& poses,
                         const std::string& frame) {
  return poses[robot.frameIndex(frame)].translation();
}

}  // namespace

TEST(RobotModel, LoadsJointsFramesAndLimits) {
  const RobotModel robot = RobotModel::fromUrdfFile(kUrdf);
  EXPECT_EQ(robot.name(), "test_dual_arm");
  EXPECT_EQ(robot.baseFrame(), "base");
  ASSERT_EQ(robot.jointNames().size(), 6u);
  EXPECT_EQ(robot.frameNames().size(), 12u);
  const auto left_j2 = robot.jointIndices({"left_j2"})[0];
  EXPECT_DOUBLE_EQ(robot.jointLower()[left_j2], -2.0);
  EXPECT_DOUBLE_EQ(robot.jointUpper()[left_j2], 2.0);
  EXPECT_DOUBLE_EQ(robot.jointVelocityLimit()[left_j2], 1.5);
  const auto right_j1 = robot.jointIndices({"right_j1"})[0];
  EXPECT_TRUE(std::isinf(robot.jointLower()[right_j1]));  // continuous
  EXPECT_TRUE(std::isinf(robot.jointUpper()[right_j1]));
}

TEST(RobotModel, ParentsPrecedeChildren) {
  const RobotModel robot = RobotModel::fromUrdfFile(kUrdf);
  EXPECT_LT(robot.frameIndex("torso"), robot.frameIndex("left_mount"));
  EXPECT_LT(robot.frameIndex("left_link2"), robot.frameIndex("left_link3"));
  EXPECT_LT(robot.frameIndex("left_link3"), robot.frameIndex("left_tool"));
}

TEST(RobotModel, ForwardKinematicsMatchesHandComputedPoses) {
  const RobotModel robot = RobotModel::fromUrdfFile(kUrdf);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  std::vector<Eigen::Isometry3d> poses;
  robot.forwardKinematics(q, poses);
  EXPECT_TRUE(position(robot, poses, "base").isZero());
  EXPECT_TRUE(position(robot, poses, "left_tool").isApprox(Eigen::Vector3d(0.5, 0.2, 0.8), 1e-12));
  EXPECT_TRUE(position(robot, poses, "right_tool").isApprox(Eigen::Vector3d(0.5, -0.2, 0.8), 1e-12));

  // Pitch the left shoulder by +90° about y: the forearm points straight down (x -> -z).
  q[robot.jointIndices({"left_j2"})[0]] = M_PI / 2;
  robot.forwardKinematics(q, poses);
  EXPECT_TRUE(position(robot, poses, "left_link3").isApprox(Eigen::Vector3d(0.0, 0.2, 0.5), 1e-12));
  EXPECT_TRUE(position(robot, poses, "left_tool").isApprox(Eigen::Vector3d(0.0, 0.2, 0.3), 1e-12));

  // Yaw the right arm by +90° about z: the arm points along +y from its mount.
  q.setZero();
  q[robot.jointIndices({"right_j1"})[0]] = M_PI / 2;
  robot.forwardKinematics(q, poses);
  EXPECT_TRUE(position(robot, poses, "right_tool").isApprox(Eigen::Vector3d(0.0, 0.3, 0.8), 1e-12));
  const Eigen::Matrix3d R = poses[robot.frameIndex("right_tool")].linear();
  EXPECT_TRUE((R * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(RobotModel, RejectsBadInput) {
  const RobotModel robot = RobotModel::fromUrdfFile(kUrdf);
  std::vector<Eigen::Isometry3d> poses;
  EXPECT_THROW(robot.forwardKinematics(Eigen::VectorXd::Zero(5), poses), std::invalid_argument);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  q[2] = std::nan("");
  EXPECT_THROW(robot.forwardKinematics(q, poses), std::invalid_argument);
  EXPECT_THROW(robot.frameIndex("no_such_link"), std::invalid_argument);
  EXPECT_THROW(robot.jointIndices({"left_j1", "left_j1"}), std::invalid_argument);
  EXPECT_THROW(robot.jointIndices({"elbow"}), std::invalid_argument);
  EXPECT_THROW(RobotModel::fromUrdfString("<robot name='x'><link name='a'/><oops"), std::invalid_argument);
  EXPECT_THROW(RobotModel::fromUrdfFile("/nonexistent/robot.urdf"), std::invalid_argument);
}
