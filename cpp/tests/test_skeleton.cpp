#include "baxter_guard/kinematics/skeleton.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace baxter_guard;

namespace {

const std::string kUrdf = std::string(BAXTER_GUARD_URDF_DIR) + "/test_dual_arm.urdf";

SkeletonDefinition testDefinition() {
  SkeletonDefinition def;
  def.chains.push_back({"body", Arm::Body, {{"base", {0, 0, 0}}, {"torso", {0, 0, 0}}}, -1});
  def.chains.push_back({"left",
                        Arm::Left,
                        {{"torso", {0, 0, 0}},
                         {"left_mount", {0, 0, 0}},
                         {"left_link2", {0, 0, 0}},
                         {"left_link3", {0, 0, 0}},
                         {"left_tool", {0, 0, 0}}},
                        1});
  def.chains.push_back(
      {"right",
       Arm::Right,
       {{"right_mount", {0, 0, 0}}, {"right_link2", {0, 0, 0}}, {"right_link3", {0, 0, 0}}, {"right_tool", {0, 0, 0}}},
       0});
  def.end_effectors = {SkeletonPoint{"left_tool", {0, 0, 0}}, SkeletonPoint{"right_tool", {0, 0, 0}}};
  return def;
}

struct Fixture {
  RobotModel robot = RobotModel::fromUrdfFile(kUrdf);
  std::vector<Eigen::Isometry3d> poses;
  Skeleton skeleton;
  void compute(const SkeletonModel& model, const Eigen::Isometry3d& T_camera_base) {
    robot.forwardKinematics(Eigen::VectorXd::Zero(6), poses);
    model.compute(poses, T_camera_base, skeleton);
  }
};

}  // namespace

TEST(Skeleton, InterpolationPointsAreEvenlySpacedWithinSpacing) {
  Fixture f;
  const SkeletonModel model(f.robot, testDefinition(), 0.05);
  f.compute(model, Eigen::Isometry3d::Identity());
  ASSERT_EQ(model.segmentCount(), 1 + 4 + 3);
  // Segment lengths: body 0.5 (10 divisions), torso->mount 0.2 (4), mount->link2 0.3 (6),
  // link2->link3 0.3 (6), link3->tool 0.2 (4); right: 0.3, 0.3, 0.2. Each chain adds its end point.
  EXPECT_EQ(f.skeleton.points_camera.cols(), (10 + 1) + (4 + 6 + 6 + 4 + 1) + (6 + 6 + 4 + 1));
  for (Eigen::Index k = 1; k < f.skeleton.points_camera.cols(); ++k) {
    if (f.skeleton.point_segment[k] != f.skeleton.point_segment[k - 1]) continue;
    const double step = (f.skeleton.points_camera.col(k) - f.skeleton.points_camera.col(k - 1)).norm();
    EXPECT_LE(step, 0.05 + 1e-12);
    EXPECT_NEAR(step, 0.05, 1e-12);  // every length here is a multiple of 5 cm
  }
  // Every x_k lies on its segment.
  for (Eigen::Index k = 0; k < f.skeleton.points_camera.cols(); ++k) {
    const int s = f.skeleton.point_segment[k];
    const Eigen::Vector3d a = f.skeleton.segment_start_camera.col(s), b = f.skeleton.segment_end_camera.col(s);
    const Eigen::Vector3d x = f.skeleton.points_camera.col(k);
    EXPECT_NEAR((x - a).norm() + (b - x).norm(), (b - a).norm(), 1e-12);
  }
}

TEST(Skeleton, TagsArmsAndMovableLinks) {
  Fixture f;
  const SkeletonModel model(f.robot, testDefinition(), 0.05);
  f.compute(model, Eigen::Isometry3d::Identity());
  const std::vector<std::int8_t> arms{0, 1, 1, 1, 1, 2, 2, 2};
  const std::vector<std::uint8_t> movable{0, 0, 1, 1, 1, 1, 1, 1};
  for (int s = 0; s < model.segmentCount(); ++s) {
    EXPECT_EQ(f.skeleton.segment_arm[s], arms[s]) << model.segmentNames()[s];
    EXPECT_EQ(f.skeleton.segment_movable[s], movable[s]) << model.segmentNames()[s];
  }
  EXPECT_EQ(model.segmentNames()[1], "left: torso -> left_mount");
}

TEST(Skeleton, TransformsIntoTheCameraFrame) {
  Fixture f;
  const SkeletonModel model(f.robot, testDefinition(), 0.05);
  Eigen::Isometry3d T_camera_base = Eigen::Isometry3d::Identity();
  T_camera_base.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T_camera_base.translation() = Eigen::Vector3d(0.1, -0.4, 2.0);
  f.compute(model, T_camera_base);
  // Eq. 3: the left end-effector at (0.5, 0.2, 0.8) in the base frame.
  EXPECT_TRUE(f.skeleton.end_effectors_camera.col(0).isApprox(T_camera_base * Eigen::Vector3d(0.5, 0.2, 0.8), 1e-12));
  EXPECT_TRUE(f.skeleton.end_effectors_camera.col(1).isApprox(T_camera_base * Eigen::Vector3d(0.5, -0.2, 0.8), 1e-12));
  EXPECT_TRUE(f.skeleton.segment_start_camera.col(0).isApprox(T_camera_base.translation(), 1e-12));
}

TEST(Skeleton, OffsetsAreInTheLinkFrame) {
  Fixture f;
  SkeletonDefinition def = testDefinition();
  def.chains[0].points[1].offset = Eigen::Vector3d(0.1, 0, 0.2);
  const SkeletonModel model(f.robot, def, 0.05);
  f.compute(model, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(f.skeleton.segment_end_camera.col(0).isApprox(Eigen::Vector3d(0.1, 0, 0.7), 1e-12));
}

TEST(Skeleton, RejectsBadDefinitions) {
  const RobotModel robot = RobotModel::fromUrdfFile(kUrdf);
  SkeletonDefinition unknown = testDefinition();
  unknown.chains[1].points[2].frame = "left_elbow";
  EXPECT_THROW(SkeletonModel(robot, unknown, 0.05), std::invalid_argument);
  SkeletonDefinition short_chain = testDefinition();
  short_chain.chains[0].points.pop_back();
  EXPECT_THROW(SkeletonModel(robot, short_chain, 0.05), std::invalid_argument);
  SkeletonDefinition movable_out_of_range = testDefinition();
  movable_out_of_range.chains[2].first_movable_segment = 3;
  EXPECT_THROW(SkeletonModel(robot, movable_out_of_range, 0.05), std::invalid_argument);
  EXPECT_THROW(SkeletonModel(robot, testDefinition(), 0.0), std::invalid_argument);
  EXPECT_THROW(SkeletonModel(robot, testDefinition(), std::nan("")), std::invalid_argument);
}
