#include "baxter_guard/perception/directional_radii.hpp"

#include <gtest/gtest.h>

#include <set>

using namespace baxter_guard;

namespace {

/// One sphere x_0 at the origin on a segment whose link frame is R_camera_link.
Skeleton oneSphere(const Eigen::Matrix3d& R_camera_link) {
  Skeleton s;
  s.points_camera = Eigen::Matrix3Xd::Zero(3, 1);
  s.point_segment = {0};
  s.segment_rotation_camera = {R_camera_link};
  return s;
}

/// n points of sphere 0 at `distance_m` from it along direction `u` (camera frame).
void addPoints(RoiPoints& p, const Eigen::Vector3f& u, float distance_m, int n) {
  const Eigen::Vector3f q = distance_m * u.normalized();
  for (int i = 0; i < n; ++i) {
    p.x.push_back(q.x()), p.y.push_back(q.y()), p.z.push_back(q.z());
    p.nearest_point.push_back(0);
    p.nearest_point_distance.push_back(distance_m);
  }
}

}  // namespace

TEST(DirectionalRadii, TwentyFourBinsOfTheCubeMap) {
  std::set<int> bins;
  for (int axis = 0; axis < 3; ++axis)
    for (const float sign : {1.0f, -1.0f})
      for (const float a : {0.3f, -0.3f})
        for (const float b : {0.3f, -0.3f}) {
          Eigen::Vector3f u;
          u[axis] = sign, u[(axis + 1) % 3] = a, u[(axis + 2) % 3] = b;
          const int bin = directionBin(u);
          EXPECT_GE(bin, 0);
          EXPECT_LT(bin, kDirectionBins);
          EXPECT_EQ(directionBin(2.5f * u), bin) << "the bin depends on the direction only";
          bins.insert(bin);
        }
  EXPECT_EQ(bins.size(), static_cast<std::size_t>(kDirectionBins));
}

TEST(DirectionalRadii, EachDirectionKeepsItsOwnRadius) {
  // A link 5 cm thick towards +x and 10 cm towards +y of its skeleton: one radius cannot hold both.
  RoiPoints p;
  addPoints(p, {1, 0.1f, 0.1f}, 0.05f, 30);
  addPoints(p, {0.1f, 1, 0.1f}, 0.10f, 30);
  const std::vector<std::uint8_t> robot(p.size(), 1);
  DirectionalRadii model(0.0, 20, 1.0, true, 1);
  model.setSkeleton(oneSphere(Eigen::Matrix3d::Identity()));
  model.update(p, robot);
  EXPECT_NEAR(model.radius(0, {1, 0.2f, 0.2f}, 0.5), 0.05, 1e-6);
  EXPECT_NEAR(model.radius(0, {0.2f, 1, 0.2f}, 0.5), 0.10, 1e-6);
  EXPECT_EQ(model.radius(0, {-1, 0.2f, 0.2f}, 0.5), 0.5) << "a bin never seen falls back to the sphere's radius";
  EXPECT_NEAR(model.maxRadius(0), 0.10, 1e-6);
}

TEST(DirectionalRadii, BinsTurnWithTheLink) {
  RoiPoints p;
  addPoints(p, {1, 0.1f, 0.1f}, 0.05f, 30);  // the thin side, seen while the link frame is the camera's
  const std::vector<std::uint8_t> robot(p.size(), 1);
  DirectionalRadii model(0.0, 20, 1.0, true, 1);
  model.setSkeleton(oneSphere(Eigen::Matrix3d::Identity()));
  model.update(p, robot);
  // The link turns 90 degrees about z: its thin side now faces the camera's +y.
  model.setSkeleton(oneSphere(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix()));
  EXPECT_NEAR(model.radius(0, {-0.1f, 1, 0.1f}, 0.5), 0.05, 1e-6);
  EXPECT_EQ(model.radius(0, {1, 0.1f, 0.1f}, 0.5), 0.5);
}

TEST(DirectionalRadii, FilteredLearnedAndReset) {
  RoiPoints p;
  addPoints(p, {1, 0.1f, 0.1f}, 0.05f, 30);
  addPoints(p, {-1, 0.1f, 0.1f}, 0.20f, 10);  // below T_k = 20: never updates its bin
  const std::vector<std::uint8_t> robot(p.size(), 1);
  DirectionalRadii model(0.9, 20, 1.0, true, 3);
  const Skeleton skeleton = oneSphere(Eigen::Matrix3d::Identity());
  model.setSkeleton(skeleton);
  model.update(p, robot);
  model.update(p, robot);
  EXPECT_EQ(model.radius(0, {1, 0.1f, 0.1f}, 0.5), 0.5) << "2 updates: not learned yet";
  p.nearest_point_distance.assign(30, 0.06f), p.nearest_point_distance.resize(40, 0.20f);
  model.update(p, robot);
  // Seeded by the first update (0.05), then eq. 10 with k_fr = 0.9: 0.05, then 0.9 * 0.05 + 0.1 * 0.06.
  EXPECT_NEAR(model.radius(0, {1, 0.1f, 0.1f}, 0.5), 0.9 * 0.05 + 0.1 * 0.06, 1e-6);
  EXPECT_EQ(model.radius(0, {-1, 0.1f, 0.1f}, 0.5), 0.5);
  model.reset();
  model.setSkeleton(skeleton);
  EXPECT_EQ(model.radius(0, {1, 0.1f, 0.1f}, 0.5), 0.5) << "reset forgets every bin";
}
