#include "baxter_guard/perception/collision.hpp"
#include "baxter_guard/perception/sphere_model.hpp"

#include <gtest/gtest.h>

using namespace baxter_guard;

namespace {

// `n` sphere centres x_k, all at the camera's origin (the distances |p - x_k| are given directly).
Eigen::Matrix3Xd centresAtOrigin(int n) { return Eigen::Matrix3Xd::Zero(3, n); }

// `n` robot points of sphere 0, each `distance_m` from its centre.
RoiPoints pointsOfSphere0(int n, float distance_m) {
  RoiPoints p;
  for (int i = 0; i < n; ++i) {
    p.x.push_back(0), p.y.push_back(0), p.z.push_back(0);
    p.nearest_point.push_back(0);
    p.nearest_point_distance.push_back(distance_m);
  }
  return p;
}

}  // namespace

TEST(SphereModel, Equation10AndMinimumPoints) {
  RoiPoints p;
  // 25 points at 0.1 m from sphere 0, 5 points at 0.2 m from sphere 1 (below T_k = 20).
  for (int i = 0; i < 30; ++i) {
    p.x.push_back(0), p.y.push_back(0), p.z.push_back(0);
    p.nearest_point.push_back(i < 25 ? 0 : 1);
    p.nearest_point_distance.push_back(i < 25 ? (i == 3 ? 0.1f : 0.05f) : 0.2f);
  }
  const std::vector<std::uint8_t> robot(30, 1);
  SphereModel model(0.9, 20, 0.0);
  model.update(p, robot, centresAtOrigin(2));
  EXPECT_NEAR(model.radii()[0], 0.1 * 0.1, 1e-7);  // (1 - k_fr) r_k
  EXPECT_EQ(model.radii()[1], 0.0);                // 5 < T_k points: no update
  model.update(p, robot, centresAtOrigin(2));
  EXPECT_NEAR(model.radii()[0], 0.9 * 0.01 + 0.1 * 0.1, 1e-7);
  EXPECT_EQ(model.counts()[0], 25);
  EXPECT_EQ(model.counts()[1], 5);
  model.update(p, robot, centresAtOrigin(3));  // the number of spheres changed: radii restart
  EXPECT_NEAR(model.radii()[0], 0.01, 1e-7);
}

TEST(SphereModel, RawRadiusIsTheQuantileDistance) {
  RoiPoints p;
  // Sphere 0: 20 points at 0.01, 0.02, ..., 0.20 m, in a shuffled order; sphere 1: one point.
  for (int i = 0; i < 20; ++i) {
    p.x.push_back(0), p.y.push_back(0), p.z.push_back(0);
    p.nearest_point.push_back(0);
    p.nearest_point_distance.push_back(0.01f * static_cast<float>((i * 7) % 20 + 1));
  }
  p.x.push_back(0), p.y.push_back(0), p.z.push_back(0);
  p.nearest_point.push_back(1);
  p.nearest_point_distance.push_back(0.3f);
  const std::vector<std::uint8_t> robot(21, 1);
  for (const auto& [q, expected] : {std::pair{1.0, 0.20}, {0.75, 0.15}, {0.5, 0.10}, {0.01, 0.01}}) {
    SphereModel model(0.0, 1, 0.0, q);  // k_fr = 0: the filtered radius is the raw one
    model.update(p, robot, centresAtOrigin(2));
    EXPECT_NEAR(model.radii()[0], expected, 1e-6) << "q = " << q;  // the ceil(20 q)-th smallest
    EXPECT_NEAR(model.radii()[1], 0.3, 1e-6) << "q = " << q;       // one point: itself, whatever q
  }
}

TEST(CollisionFilter, Equation13AndReset) {
  CollisionFilter filter(0.7);
  EXPECT_TRUE(filter.filter({1, 0, 0}).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(filter.filter({2, 0, 0}).isApprox(Eigen::Vector3d(1.3, 0, 0)));
  EXPECT_TRUE(filter.filter({2, 0, 0}).isApprox(Eigen::Vector3d(0.7 * 1.3 + 0.6, 0, 0)));
  filter.reset();
  EXPECT_TRUE(filter.filter({5, 0, 0}).isApprox(Eigen::Vector3d(5, 0, 0)));
}

TEST(RobotSurface, SphereSurfaceDistanceAndPoint) {
  Eigen::Matrix3Xd centres(3, 2);
  centres << 0, 1, 0, 0, 2, 2;
  const std::vector<double> radii = {0.1, 0.3};
  const std::vector<std::int32_t> spheres = {0, 1};
  const SphereSurface surface(centres, radii, spheres);
  Eigen::Vector3d on;
  std::int32_t k = -1;
  EXPECT_NEAR(surface.distance({1, 0.5, 2}, on, k), 0.2, 1e-12);  // 0.5 - 0.3 from sphere 1
  EXPECT_EQ(k, 1);
  EXPECT_TRUE(on.isApprox(Eigen::Vector3d(1, 0.3, 2)));
}

TEST(SphereModel, ResetForgetsRadiiEnvelopesAndUpdates) {
  const RoiPoints p = pointsOfSphere0(20, 0.1f);
  const std::vector<std::uint8_t> robot(20, 1);
  SphereModel model(0.0, 1, 0.0);
  model.update(p, robot, centresAtOrigin(1));
  ASSERT_EQ(model.updates(), std::vector<std::int32_t>{1});
  model.reset();
  // The first frame after a reset refines against nothing: no sphere is learned or has a radius.
  EXPECT_TRUE(model.radii().empty());
  EXPECT_TRUE(model.envelopes().empty());
  EXPECT_TRUE(model.updates().empty());
  model.update(p, robot, centresAtOrigin(1));
  EXPECT_EQ(model.updates(), std::vector<std::int32_t>{1});
}

TEST(RobotSurface, NeighbourhoodSurfaceIsTheSegmentsMovedOutByR) {
  Skeleton skeleton;
  skeleton.segment_start_camera = Eigen::Matrix3Xd::Zero(3, 2);
  skeleton.segment_end_camera.resize(3, 2);
  skeleton.segment_end_camera << 1, 0, 0, 1, 0, 0;  // along x and along y from the origin
  std::vector<SegmentF> segments;
  skeletonSegments(skeleton, segments);
  const std::vector<std::int32_t> ids = {0, 1};
  const NeighbourhoodSurface surface(segments, ids, 0.1);
  Eigen::Vector3d on;
  std::int32_t k = 7;
  EXPECT_NEAR(surface.distance({0.5, 0.0, 0.4}, on, k), 0.3, 1e-6);  // 0.4 from segment 0, minus R
  EXPECT_EQ(k, -1);
  EXPECT_TRUE(on.isApprox(Eigen::Vector3d(0.5, 0.0, 0.1), 1e-6));
  EXPECT_EQ(nearestSegment(segments, ids, Eigen::Vector3f(0.1f, 0.6f, 0.0f)), 1);
  EXPECT_EQ(nearestSegment(segments, {}, Eigen::Vector3f(0.1f, 0.6f, 0.0f)), -1);
}

TEST(SphereModel, ALearnedEnvelopeStandingStillDoesNotGrowFromWhatItAbsorbs) {
  // k_fr 0.5, learned after 2 updates, envelope updated only once x_0 moved 1 cm. Two updates at 0.1 m
  // learn R* = 0.1; standing still, points at 0.12 m (a hand within the noise margin) leave R* alone while
  // r* follows them; 1 cm of motion lets the envelope learn again, from where it then stands.
  SphereModel model(0.5, 1, 0.0, 1.0, 1.0, true, 0.01, 2);
  const std::vector<std::uint8_t> robot(20, 1);
  Eigen::Matrix3Xd centres = centresAtOrigin(1);
  model.update(pointsOfSphere0(20, 0.1f), robot, centres);
  model.update(pointsOfSphere0(20, 0.1f), robot, centres);
  ASSERT_NEAR(model.envelopes()[0], 0.1, 1e-7);
  centres(0, 0) = 0.009;  // 9 mm: still
  model.update(pointsOfSphere0(20, 0.12f), robot, centres);
  EXPECT_NEAR(model.envelopes()[0], 0.1, 1e-7);
  EXPECT_NEAR(model.radii()[0], 0.11, 1e-7);
  centres(0, 0) = 0.011;  // 11 mm from where the envelope was last updated: moving
  model.update(pointsOfSphere0(20, 0.12f), robot, centres);
  EXPECT_NEAR(model.envelopes()[0], 0.11, 1e-7);
  centres(0, 0) = 0.02;  // 9 mm from there: still again
  model.update(pointsOfSphere0(20, 0.12f), robot, centres);
  EXPECT_NEAR(model.envelopes()[0], 0.11, 1e-7);
  EXPECT_EQ(model.updates()[0], 5);
}

TEST(SphereModel, WithoutAMotionThresholdTheEnvelopeLearnsEveryFrame) {
  SphereModel model(0.5, 1, 0.0, 1.0, 1.0, true, 0.0, 2);
  const std::vector<std::uint8_t> robot(20, 1);
  for (int frame = 0; frame < 2; ++frame) model.update(pointsOfSphere0(20, 0.1f), robot, centresAtOrigin(1));
  model.update(pointsOfSphere0(20, 0.12f), robot, centresAtOrigin(1));
  EXPECT_NEAR(model.envelopes()[0], 0.11, 1e-7);
}

TEST(SphereModel, ASphereLearnedFromItsFirstUpdateStillTakesThatUpdatesEnvelope) {
  // learned_after_updates = 0: a sphere is learned once updated, not before its first update, which
  // sets its envelope although the sphere has not moved.
  SphereModel model(0.5, 1, 0.0, 1.0, 1.0, true, 0.01, 0);
  const std::vector<std::uint8_t> robot(20, 1);
  model.update(pointsOfSphere0(20, 0.1f), robot, centresAtOrigin(1));
  EXPECT_NEAR(model.envelopes()[0], 0.1, 1e-7);
  model.update(pointsOfSphere0(20, 0.12f), robot, centresAtOrigin(1));  // learned and still
  EXPECT_NEAR(model.envelopes()[0], 0.1, 1e-7);
}
