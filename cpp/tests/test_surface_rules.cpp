// The guard method's rules on hand-made inputs: the envelope and its seeding, the occlusion prior,
// the refinement of robot points, obstacles by their surface distance, free-space carving.
#include "baxter_guard/perception/collision.hpp"
#include "baxter_guard/perception/frame_result.hpp"
#include "baxter_guard/perception/sphere_model.hpp"
#include "baxter_guard/perception/surface_rules.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace baxter_guard;

namespace {

void addPoint(RoiPoints& p, float x, float y, float z, std::int32_t sphere, float sphere_distance,
              float axis_distance) {
  p.x.push_back(x), p.y.push_back(y), p.z.push_back(z);
  p.nearest_point.push_back(sphere);
  p.nearest_point_distance.push_back(sphere_distance);
  p.distance.push_back(axis_distance);
  p.pixel.push_back(static_cast<std::int32_t>(p.x.size()) - 1);
  p.segment.push_back(0);
}

}  // namespace

TEST(SphereModel, SeededEnvelopeIsTheMaxAndTheFirstUpdateSetsTheRadius) {
  RoiPoints p;
  for (int i = 0; i < 20; ++i) addPoint(p, 0, 0, 0, 0, 0.01f * static_cast<float>(i + 1), 0.0f);
  const std::vector<std::uint8_t> robot(20, 1);
  SphereModel model(0.9, 20, 0.0, 0.75, 1.0, /*seed_first_update=*/true);
  model.update(p, robot, Eigen::Matrix3Xd::Zero(3, 1));
  EXPECT_NEAR(model.radii()[0], 0.15, 1e-6);      // the 15th of 20: no filtering from 0
  EXPECT_NEAR(model.envelopes()[0], 0.20, 1e-6);  // the max
  EXPECT_EQ(model.updates()[0], 1);
  model.update(p, robot, Eigen::Matrix3Xd::Zero(3, 1));
  EXPECT_NEAR(model.radii()[0], 0.15, 1e-6);  // eq. 10 from there on: a fixed point
  EXPECT_EQ(model.updates()[0], 2);
}

TEST(SphereModel, SpheresNeverSeenTakeTheLargestRadiusOfTheirSegment) {
  RoiPoints p;
  for (int i = 0; i < 20; ++i) addPoint(p, 0, 0, 0, 0, 0.04f, 0.0f);
  for (int i = 0; i < 20; ++i) addPoint(p, 0, 0, 0, 1, 0.06f, 0.0f);
  const std::vector<std::uint8_t> robot(40, 1);
  SphereModel model(0.9, 20, 0.0, 1.0, 1.0, true);
  model.update(p, robot, Eigen::Matrix3Xd::Zero(3, 4));  // spheres 2 and 3 are never seen
  model.applyOcclusionPrior({0, 0, 0, 1});               // 0, 1, 2 on segment 0; 3 alone on segment 1
  EXPECT_NEAR(model.radii()[2], 0.06, 1e-6);
  EXPECT_NEAR(model.envelopes()[2], 0.06, 1e-6);
  EXPECT_EQ(model.radii()[3], 0.0);           // nothing seen on its segment
  EXPECT_NEAR(model.radii()[0], 0.04, 1e-6);  // seen spheres keep their own
}

TEST(SurfaceRules, RobotPointsBeyondTheEnvelopeAndTheNoiseMarginAreReleased) {
  // Sphere 0 learned with envelope 0.05 m. Points at z = 2 m: margin = 3 sigma_z(2) = 3 (0.0012 + 0.0019 1.6^2).
  const DepthNoise noise;
  const float margin = noise.margin(2.0f);
  EXPECT_NEAR(margin, 3.0 * (0.0012 + 0.0019 * 1.6 * 1.6), 1e-6);
  RoiPoints p;
  addPoint(p, 0, 0, 2, 0, 0.05f + margin - 0.001f, 0.10f);  // within the margin: robot
  addPoint(p, 0, 0, 2, 0, 0.05f + margin + 0.001f, 0.10f);  // beyond it: released
  addPoint(p, 0, 0, 2, 0, 0.05f + margin + 0.001f, 0.07f);  // beyond it, however near the skeleton: released
  addPoint(p, 0, 0, 2, 0, 0.049f, 0.10f);                   // other superpixel, inside the envelope: robot
  addPoint(p, 0, 0, 2, 0, 0.051f, 0.10f);                   // other superpixel, outside: unchanged
  const std::vector<std::int32_t> cluster = {0, 0, 0, 1, 1};
  const std::vector<std::int8_t> superpixels = {kRobot, kOther};
  PointLabels labels;
  labels.label = {kRobot, kRobot, kRobot, kOther, kOther};
  labels.arms.assign(5, 0);
  labels.robot = {1, 1, 1, 0, 0};
  const Eigen::Matrix3Xd centres = Eigen::Matrix3Xd::Zero(3, 1);
  const std::vector<double> radii = {0.045}, envelopes = {0.05};
  const std::vector<std::int32_t> updates = {10};
  const SphereView view{&centres, &radii, &envelopes, &updates, 10};
  refineRobot(p, cluster, superpixels, view, noise, {true, false, false}, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{1, 0, 0, 1, 0}));
  EXPECT_EQ(labels.label[1], kOther);
  EXPECT_EQ(labels.model, (std::vector<std::uint8_t>{1, 0, 0, 0, 0}));  // absorbed points do not grow the model
  // Not yet learned (9 < 10 updates): the paper's labels stand.
  const std::vector<std::int32_t> young = {9};
  const SphereView unlearned{&centres, &radii, &envelopes, &young, 10};
  labels.robot = {1, 1, 1, 0, 0};
  labels.label = {kRobot, kRobot, kRobot, kOther, kOther};
  refineRobot(p, cluster, superpixels, unlearned, noise, {true, false, false}, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{1, 1, 1, 0, 0}));
}

TEST(SurfaceRules, APointInsideAnotherLearnedSphereIsNotReleased) {
  // Sphere 0 at the origin (envelope 0.05 m) is nearest to both points; sphere 1 at x = 0.12 m has
  // envelope 0.10 m. At z = 2 m the margin is 3 sigma_z(2).
  const DepthNoise noise;
  RoiPoints p;
  addPoint(p, 0.05f, 0, 0.05f, 0, 0.0707f, 0.0f);  // 0.087 m from x_1: inside sphere 1's envelope
  addPoint(p, -0.09f, 0, 0, 0, 0.09f, 0.0f);       // 0.21 m from x_1: outside both
  for (std::size_t i = 0; i < p.size(); ++i) p.z[i] += 2.0f;
  const std::vector<std::int32_t> cluster = {0, 0};
  const std::vector<std::int8_t> superpixels = {kRobot};
  Eigen::Matrix3Xd centres = Eigen::Matrix3Xd::Zero(3, 2);
  centres.row(2).setConstant(2.0);
  centres(0, 1) = 0.12;
  const std::vector<double> radii = {0.05, 0.10}, envelopes = {0.05, 0.10};
  const std::vector<std::int32_t> updates = {10, 10};
  const SphereView view{&centres, &radii, &envelopes, &updates, 10};
  PointLabels labels;
  auto reset = [&] {
    labels.label = {kRobot, kRobot};
    labels.arms.assign(2, 0);
    labels.robot = {1, 1};
  };
  reset();
  refineRobot(p, cluster, superpixels, view, noise, {true, true, false}, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{1, 0}));
  reset();
  refineRobot(p, cluster, superpixels, view, noise, {true, false, false}, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{0, 0}));  // its nearest sphere alone releases it
}

TEST(SurfaceRules, ASphereNotLearnedYetReleasesBeyondTheModelsLargestLearnedEnvelope) {
  // Sphere 0 learned with envelope 0.05 m, sphere 1 with 0.08 m; sphere 2 not learned yet.
  const DepthNoise noise;
  const float margin = noise.margin(2.0f);
  RoiPoints p;
  addPoint(p, 0, 0, 2, 2, 0.08f + margin + 0.001f, 0.10f);  // beyond the largest learned envelope: released
  addPoint(p, 0, 0, 2, 2, 0.08f + margin - 0.001f, 0.10f);  // within it (though beyond sphere 0's): robot
  addPoint(p, 0, 0, 2, 2, 0.30f, 0.10f);                    // not in a robot superpixel: unchanged
  const std::vector<std::int32_t> cluster = {0, 0, 1};
  const std::vector<std::int8_t> superpixels = {kRobot, kOther};
  const Eigen::Matrix3Xd centres = Eigen::Matrix3Xd::Zero(3, 3);
  const std::vector<double> radii = {0.045, 0.07, 0.0}, envelopes = {0.05, 0.08, 0.0};
  const std::vector<std::int32_t> updates = {10, 10, 0};
  const SphereView view{&centres, &radii, &envelopes, &updates, 10};
  PointLabels labels;
  auto reset = [&] {
    labels.label = {kRobot, kRobot, kOther};
    labels.arms.assign(3, 0);
    labels.robot = {1, 1, 0};
  };
  reset();
  refineRobot(p, cluster, superpixels, view, noise, {true, true, true}, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{0, 1, 0}));
  EXPECT_EQ(labels.label[0], kOther);
  EXPECT_EQ(labels.model, (std::vector<std::uint8_t>{0, 1, 0}));
  reset();
  refineRobot(p, cluster, superpixels, view, noise, {true, true, false}, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{1, 1, 0}));  // without the rule: the paper's labels
  // Nothing learned at all: nothing to compare with, the paper's labels stand.
  const std::vector<std::int32_t> none = {0, 0, 0};
  const SphereView young{&centres, &radii, &envelopes, &none, 10};
  reset();
  refineRobot(p, cluster, superpixels, young, noise, {true, true, true}, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{1, 1, 0}));
}

TEST(SurfaceRules, ALinksSphereNotLearnedYetIsBoundedByTheLinksEnvelopesNotTheBodys) {
  // Sphere 0 (the torso, fixed) learned with envelope 0.25 m, sphere 1 (a forearm) with 0.08 m; sphere 2, on a
  // movable link, and sphere 3, on the body, are not learned yet.
  const DepthNoise noise;
  const float margin = noise.margin(2.0f);
  RoiPoints p;
  addPoint(p, 0, 0, 2, 2, 0.08f + margin + 0.001f, 0.10f);  // a link's sphere: beyond the links' envelopes
  addPoint(p, 0, 0, 2, 2, 0.08f + margin - 0.001f, 0.10f);  // ... within them
  addPoint(p, 0, 0, 2, 3, 0.08f + margin + 0.001f, 0.10f);  // the body's sphere: within the model's largest
  const std::vector<std::int32_t> cluster = {0, 0, 0};
  const std::vector<std::int8_t> superpixels = {kRobot};
  const Eigen::Matrix3Xd centres = Eigen::Matrix3Xd::Zero(3, 4);
  const std::vector<double> radii = {0.2, 0.07, 0.0, 0.0}, envelopes = {0.25, 0.08, 0.0, 0.0};
  const std::vector<std::int32_t> updates = {10, 10, 0, 0};
  const SphereView view{&centres, &radii, &envelopes, &updates, 10};
  const std::vector<std::uint8_t> movable = {0, 1, 1, 0};
  PointLabels labels;
  labels.label.assign(3, kRobot), labels.arms.assign(3, 0), labels.robot.assign(3, 1);
  refineRobot(p, cluster, superpixels, view, noise, {true, true, true, &movable}, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{0, 1, 1}));
  labels.label.assign(3, kRobot), labels.arms.assign(3, 0), labels.robot.assign(3, 1);
  refineRobot(p, cluster, superpixels, view, noise, {true, true, true}, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{1, 1, 1})) << "by the whole model's envelope (the torso's)";
}

TEST(SurfaceRules, WhatLiesBeyondTheEndEffectorAlongItsApproachAxisIsTheHeldObject) {
  // The right end-effector at (0, 0, 2) approaching along +x; x_0 on the right arm's last segment
  // (segment 1), x_1 on another segment (0). Margin at z = 2 m: 3 sigma_z(2) ~ 0.018 m.
  Skeleton skeleton;
  skeleton.point_segment = {1, 0};
  skeleton.end_effectors_camera.col(0) = Eigen::Vector3d(5, 5, 5);
  skeleton.end_effectors_camera.col(1) = Eigen::Vector3d(0, 0, 2);
  skeleton.end_effector_axes_camera.col(0) = Eigen::Vector3d::UnitZ();
  skeleton.end_effector_axes_camera.col(1) = Eigen::Vector3d::UnitX();
  ArmLinks links;
  links.end_segment = {-1, 1};
  RoiPoints p;
  addPoint(p, -0.03f, 0.03f, 2, 0, 0.04f, 0.04f);  // behind the tool: stays robot
  addPoint(p, 0.01f, 0.03f, 2, 0, 0.03f, 0.03f);   // beyond it, but within the noise margin: robot
  addPoint(p, 0.04f, 0.0f, 2, 0, 0.04f, 0.04f);    // beyond: the held object (4 cm from the tool)
  addPoint(p, 0.09f, 0.0f, 2, 0, 0.09f, 0.09f);    // beyond, same superpixel: the object too
  addPoint(p, 0.04f, 0.0f, 2, 1, 0.04f, 0.04f);    // beyond, but nearest another segment: untouched
  addPoint(p, 0.12f, 0.0f, 2, 0, 0.12f, 0.12f);    // beyond, in a superpixel 12 cm away: a candidate
  const std::vector<std::int32_t> cluster = {0, 0, 0, 0, 0, 1};
  const std::vector<std::int8_t> superpixels = {kRobot, kRobot};
  PointLabels labels;
  labels.label.assign(6, kRobot);
  labels.arms.assign(6, 0);
  labels.robot.assign(6, 1);
  labels.model.assign(6, 1);
  SurfaceBuffers buffers;
  holdBeyondTool(p, cluster, superpixels, skeleton, links, DepthNoise{}, 0.06, buffers, labels);
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{1, 1, 0, 0, 1, 0}));
  EXPECT_EQ(labels.model, (std::vector<std::uint8_t>{1, 1, 0, 0, 1, 0}));
  EXPECT_EQ(labels.label, (std::vector<std::uint8_t>{kRobot, kRobot, kObject, kObject, kRobot, kOther}));
}

TEST(SurfaceRules, ObstaclesAreSuperpixelsWithEnoughPointsNearTheSphereSurface) {
  // One sphere of the left arm at the origin, radius 0.1: a point at 0.39 m is 0.29 < d_obs = 0.3 from its surface.
  RoiPoints p;
  for (int i = 0; i < 5; ++i) addPoint(p, 0.39f, 0, 0, 0, 0.39f, 0.39f);  // superpixel 0: 5 near points
  for (int i = 0; i < 4; ++i) addPoint(p, 0, 0.39f, 0, 0, 0.39f, 0.39f);  // superpixel 1: 4 near points
  addPoint(p, 0, 0, 0.41f, 0, 0.41f, 0.41f);                              // superpixel 1: one beyond
  const std::vector<std::int32_t> cluster = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1};
  std::vector<std::int8_t> superpixels = {kOther, kOther};
  std::vector<std::uint8_t> arms(2, 0);
  PointLabels labels;
  labels.label.assign(10, kOther);
  labels.arms.assign(10, 0);
  labels.robot.assign(10, 0);
  const Eigen::Matrix3Xd centres = Eigen::Matrix3Xd::Zero(3, 1);
  const std::vector<double> radii = {0.1}, envelopes = {0.1};
  const std::vector<std::int32_t> updates = {1};
  const SphereView view{&centres, &radii, &envelopes, &updates, 1};
  ArmLinks links;
  links.spheres[0] = {0};
  SurfaceBuffers buffers;
  surfaceObstacles(p, cluster, view, links, 0.3, 5, superpixels, arms, buffers, labels);
  EXPECT_EQ(superpixels, (std::vector<std::int8_t>{kObstacle, kOther}));
  EXPECT_EQ(arms, (std::vector<std::uint8_t>{1, 0}));
  for (int i = 0; i < 5; ++i) EXPECT_EQ(labels.label[i], kObstacle);
  for (int i = 5; i < 10; ++i) EXPECT_EQ(labels.label[i], kOther);
}

TEST(FreeSpace, CarvingStopsAtTheFirstPointTheCameraDoesNotSeeThrough) {
  // A 1 x 200 image looking along +z: pixel u sees the ray x = (u - cx) z / fx.
  Intrinsics in;
  in.width = 200, in.height = 1, in.fx = in.fy = 100.0, in.cx = 0.0, in.cy = 0.0;
  std::vector<std::uint16_t> depth(200, 3000);  // a wall at 3 m: everything in front is seen through
  const DepthNoise noise;
  const FreeSpace free_space{depth.data(), &in, &noise};
  // The obstacle at x = 0.2, z = 1; the sphere at x = 0.6, z = 1, radius 0.2. Ray along +x at z = 1.
  const Eigen::Vector3d p(0.2, 0.0, 1.0), centre(0.6, 0.0, 1.0);
  Eigen::Vector3d surface;
  // Pixels for x in [0.45, 0.5) (u 45..49) read 1 m: something is there, at the ray's depth.
  for (int u = 45; u < 50; ++u) depth[u] = 1000;
  const double d = free_space.carvedDistance(p, centre, 0.2, surface);
  EXPECT_NEAR(d, 0.245, 0.0051);  // from the surface at 0.2 m, seen through up to x = 0.445
  EXPECT_NEAR(surface.x(), 0.2 + d, 1e-12);
  // No reading just before the occupied pixels: the unknown run is not crossed.
  for (int u = 42; u < 45; ++u) depth[u] = 0;
  EXPECT_NEAR(free_space.carvedDistance(p, centre, 0.2, surface), 0.215, 0.0051);
  // A run of no readings between free ones (a shadow) is crossed.
  for (int u = 42; u < 50; ++u) depth[u] = 3000;
  for (int u = 42; u < 44; ++u) depth[u] = 0;
  EXPECT_NEAR(free_space.carvedDistance(p, centre, 0.2, surface), 0.3, 0.0051);  // down to half the radius
  // The sphere surface itself is occupied: the plain sphere distance.
  depth[40] = 1000;
  EXPECT_NEAR(free_space.carvedDistance(p, centre, 0.2, surface), 0.2, 1e-9);
}

TEST(DepthSmoothing, AveragesTheWindowWithinTheNoiseMarginOnly) {
  Intrinsics in;
  in.width = 8, in.height = 6, in.fx = in.fy = 100.0, in.cx = 3.5, in.cy = 2.5;
  std::vector<std::uint16_t> depth(48, 2000);           // a wall at 2 m
  depth[2 * 8 + 3] = 2012;                              // pixel (3, 2) read 12 mm deep, within m(2 m) = 18 mm
  for (int v = 0; v < 6; ++v) depth[v * 8 + 5] = 1000;  // column 5: another surface, 1 m nearer
  depth[4 * 8 + 2] = 0;                                 // a hole
  const DepthNoise noise;
  ASSERT_NEAR(noise.margin(2.0f), 3 * (0.0012 + 0.0019 * 1.6 * 1.6), 1e-6);
  const DepthSmoothing smoothing{depth.data(), &in, &noise};
  // The 5 x 5 window of (3, 2): columns 1-5, rows 0-4; column 5 and the hole are left out, so 19
  // readings: 18 of 2 m and the point's own 2.012 m.
  const double z = (18 * 2.0 + 2.012) / 19;
  const Eigen::Vector3d p = smoothing.point(2 * 8 + 3, 2.012f);
  EXPECT_NEAR(p.z(), z, 1e-9);
  EXPECT_NEAR(p.x(), (3 - 3.5) * z / 100.0, 1e-9);  // re-projected through its own pixel (eq. 1)
  EXPECT_NEAR(p.y(), (2 - 2.5) * z / 100.0, 1e-9);
  // At the image's corner the window is cut to the 3 x 3 pixels inside it.
  EXPECT_NEAR(smoothing.point(0, 2.0f).z(), 2.0, 1e-9);
  // A point of the near surface averages only its own surface.
  EXPECT_NEAR(smoothing.point(2 * 8 + 5, 1.0f).z(), 1.0, 1e-9);
}
