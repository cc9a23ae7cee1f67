// The learned sphere centres against an analytic scene: a round link rendered by exact ray casting,
// off its skeleton as a calibration error would put it.

#include "baxter_guard/perception/sphere_centres.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace baxter_guard;

namespace {

constexpr double kRadiusM = 0.05;  // the link, a cylinder along the camera's x from x = -0.2 to 0.2
constexpr double kHalfLengthM = 0.2;
constexpr double kBackgroundM = 3.0;

/// A skeleton of one movable segment along the camera's x at depth 2 m, spheres every 5 cm.
Skeleton linkSkeleton() {
  Skeleton s;
  s.segment_start_camera = Eigen::Vector3d(-kHalfLengthM, 0, 2.0);
  s.segment_end_camera = Eigen::Vector3d(kHalfLengthM, 0, 2.0);
  s.segment_arm = {1};
  s.segment_movable = {1};
  s.segment_divisions = {8};
  s.segment_first_point = {0};
  s.segment_closes_chain = {1};
  s.points_camera.resize(3, 9);
  for (int j = 0; j <= 8; ++j) {
    s.points_camera.col(j) = Eigen::Vector3d(-kHalfLengthM + 0.05 * j, 0, 2.0);
    s.point_segment.push_back(0);
  }
  return s;
}

/// The scene's depth image (millimetres): the link with its axis at (y, z) = axis_yz, optionally an
/// occluder at occluder_m over every pixel whose ray passes above y/z = occluder_slope (occluder_m 0:
/// nearer than the sensor reads, no reading), background at 3 m.
struct Scene {
  Intrinsics intrinsics;
  std::vector<std::uint16_t> depth;
  std::vector<Eigen::Vector3d> link_points;  // the camera's readings of the link

  Scene(const Eigen::Vector2d& axis_yz, double occluder_slope = std::numeric_limits<double>::infinity(),
        double occluder_m = 1.5) {
    depth.assign(static_cast<std::size_t>(intrinsics.width * intrinsics.height), 0);
    for (int v = 0; v < intrinsics.height; ++v)
      for (int u = 0; u < intrinsics.width; ++u) {
        const Eigen::Vector3d ray((u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy, 1.0);
        double z = kBackgroundM;
        // |(ray_y t, ray_z t) - axis|^2 = r^2, nearest root.
        const double a = ray.y() * ray.y() + 1.0, b = -2.0 * (ray.y() * axis_yz.x() + axis_yz.y());
        const double c = axis_yz.squaredNorm() - kRadiusM * kRadiusM, disc = b * b - 4 * a * c;
        bool on_link = false;
        if (disc >= 0) {
          const double t = (-b - std::sqrt(disc)) / (2 * a);
          if (std::abs(ray.x() * t) <= kHalfLengthM) z = t, on_link = true;
        }
        if (ray.y() < -occluder_slope) z = occluder_m, on_link = false;
        const auto mm = static_cast<std::uint16_t>(std::lround(z * 1000.0));
        depth[static_cast<std::size_t>(v * intrinsics.width + u)] = mm;
        if (on_link) link_points.push_back(ray * (mm / 1000.0));
      }
  }
};

/// The scene's link points as robot points, each of its nearest centre of `skeleton`.
RoiPoints robotPoints(const std::vector<Eigen::Vector3d>& cloud, const Skeleton& skeleton) {
  RoiPoints points;
  for (const Eigen::Vector3d& p : cloud) {
    Eigen::Index nearest = 0;
    const double d = (skeleton.points_camera.colwise() - p).colwise().norm().minCoeff(&nearest);
    points.x.push_back(static_cast<float>(p.x())), points.y.push_back(static_cast<float>(p.y()));
    points.z.push_back(static_cast<float>(p.z()));
    points.nearest_point.push_back(static_cast<std::int32_t>(nearest));
    points.nearest_point_distance.push_back(static_cast<float>(d));
  }
  return points;
}

/// `frames` updates of `centres` on `scene`, each with the centres the previous frames learned.
void learn(SphereCentres& centres, const Scene& scene, int frames, const std::vector<Eigen::Vector3d>& extra = {}) {
  const DepthNoise noise;
  const FreeSpace free_space{scene.depth.data(), &scene.intrinsics, &noise};
  std::vector<Eigen::Vector3d> cloud = scene.link_points;
  cloud.insert(cloud.end(), extra.begin(), extra.end());
  for (int f = 0; f < frames; ++f) {
    Skeleton skeleton = linkSkeleton();
    centres.apply(skeleton);
    const RoiPoints points = robotPoints(cloud, skeleton);
    centres.update(points, std::vector<std::uint8_t>(points.size(), 1), skeleton, free_space);
  }
}

}  // namespace

TEST(SphereCentres, ACentreMovesAcrossItsLinkToTheOutlineNotAlongTheViewingRay) {
  // The link 4 cm above its skeleton (the camera's -y) and 1 cm deeper: a calibration error.
  const Scene scene({-0.04, 2.01});
  SphereCentres centres(0.9, 20, 0.1);
  learn(centres, scene, 60);
  ASSERT_EQ(centres.offsets().cols(), 1);
  const Eigen::Vector3d offset = centres.offsets().col(0);
  EXPECT_NEAR(offset.y(), -0.04, 0.003) << "across the link and the viewing ray: the outline's middle";
  EXPECT_NEAR(offset.x(), 0.0, 1e-9) << "along the link: not observable from the outline";
  EXPECT_NEAR(offset.z(), 0.0, 1e-3) << "along the viewing ray: the visible half biases the mean, not learned";
  Skeleton skeleton = linkSkeleton();
  centres.apply(skeleton);
  EXPECT_NEAR(skeleton.points_camera(1, 4), -0.04, 0.003) << "apply() moves every sphere of the segment";
}

TEST(SphereCentres, AnOutlineHiddenOnOneSideDoesNotMoveTheCentre) {
  // An occluder in front hides the link's upper edge: the points stop at the occluder, not at the link's
  // outline. Read at 1.5 m, or not read at all (nearer than the sensor's range).
  for (const double occluder_m : {1.5, 0.0}) {
    const Scene scene({0.0, 2.0}, 0.02 / 2.0, occluder_m);
    ASSERT_FALSE(scene.link_points.empty());
    SphereCentres centres(0.9, 20, 0.1);
    learn(centres, scene, 30);
    EXPECT_NEAR(centres.offsets().col(0).norm(), 0.0, 1e-12) << "occluder at " << occluder_m << " m";
  }
}

TEST(SphereCentres, AnOutlineThatWidensDoesNotPullTheCentre) {
  const Scene scene({0.0, 2.0});
  SphereCentres centres(0.9, 20, 0.1);
  learn(centres, scene, 20);
  const double learned = centres.offsets()(1, 0);
  EXPECT_NEAR(learned, 0.0, 0.003);
  // A hand's points absorbed beside the link, 6-10 cm below its axis, at its depth.
  std::vector<Eigen::Vector3d> hand;
  for (double x = -0.2; x <= 0.2; x += 0.005)
    for (double y = 0.06; y <= 0.10; y += 0.005) hand.emplace_back(x, y, 1.97);
  learn(centres, scene, 30, hand);
  EXPECT_NEAR(centres.offsets()(1, 0), learned, 1e-9);
}

TEST(SphereCentres, TheOffsetIsBounded) {
  const Scene scene({-0.04, 2.0});
  SphereCentres centres(0.0, 20, 0.025);
  learn(centres, scene, 5);
  EXPECT_NEAR(centres.offsets().col(0).norm(), 0.025, 1e-9);
}
