// Edge cases of the stages that the other gtests and the Python tests did not pin (tools/mutation_check.py
// found each by a mutant that survived them): the ROI's strict radius and its nearest x_k on another
// segment than the nearest segment, k-means with fewer points than clusters, eq. 11 at d_pd and at the
// right end-effector, the movable spheres of ArmLinks. Every expected value is computed by hand from docs/pipeline.md.
#include "baxter_guard/perception/classify.hpp"
#include "baxter_guard/perception/frame_result.hpp"
#include "baxter_guard/perception/kmeans.hpp"
#include "baxter_guard/perception/roi.hpp"
#include "hand_skeleton.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace baxter_guard;
using baxter_guard::test::handSkeleton;

namespace {

// handSkeleton(0.3): segment 0 from (0, 0, 2) to (0.5, 0, 2) with x_0 = (0, 0, 2), x_1 = (0.25, 0, 2)
// (its end is segment 1's start); segment 1 to (0.5, 0.4, 2) with x_2 = (0.5, 0, 2), x_3, x_4; segment 2
// (the body) with x_5, x_6, x_7 at x = -0.3, z = 2.2. The largest x_k step is 0.3 m (segment 2).
constexpr double kCoarseSpacingM = 0.3;
// r_ROI = 0.09 m: the grid's cells are 0.03 m (clamp(r / 3, 0.03, 0.2)), the tightest lower bounds.
constexpr double kSmallRoiRadiusM = 0.09;

RoiPoints roiOf(const std::vector<Eigen::Vector3f>& points, double radius_m) {
  RoiFilter filter;
  filter.setSkeleton(handSkeleton(kCoarseSpacingM), radius_m);
  Cloud cloud;
  for (std::size_t i = 0; i < points.size(); ++i) {
    cloud.points.push_back(pcl::PointXYZ(points[i].x(), points[i].y(), points[i].z()));
    cloud.pixels.push_back(static_cast<std::int32_t>(i));
  }
  RoiPoints roi;
  filter.filter(cloud, roi);
  return roi;
}

}  // namespace

TEST(RoiEdges, APointExactlyAtTheRoiRadiusIsOutside) {
  // Eq. 7: p is in the ROI iff d(p) < r_ROI. (0.25, 0.09, 2) is exactly 0.09 m (in float) above segment 0.
  const auto r = static_cast<float>(kSmallRoiRadiusM);
  const RoiPoints roi = roiOf({{0.25f, r, 2.0f}, {0.25f, 0.0899f, 2.0f}}, kSmallRoiRadiusM);
  ASSERT_EQ(roi.size(), 1u);
  EXPECT_EQ(roi.pixel[0], 1);
  EXPECT_NEAR(roi.distance[0], 0.0899, 1e-6);
  EXPECT_EQ(roi.segment[0], 0);
}

TEST(RoiEdges, TheNearestInterpolationPointMayLieOnASegmentOtherThanTheNearest) {
  // p on segment 0 at x = 0.40: d(p) = 0, but its nearest x_k is x_2 = (0.5, 0, 2) of segment 1 (0.10 m),
  // not x_1 = (0.25, 0, 2) of segment 0 (0.15 m). Segment 1's lower bound in p's cell exceeds d(p): the
  // query must go on while a segment can still hold a nearer x_k.
  const RoiPoints on_axis = roiOf({{0.40f, 0.0f, 2.0f}}, kSmallRoiRadiusM);
  ASSERT_EQ(on_axis.size(), 1u);
  EXPECT_EQ(on_axis.segment[0], 0);
  EXPECT_NEAR(on_axis.distance[0], 0.0, 1e-6);
  EXPECT_EQ(on_axis.nearest_point[0], 2);
  EXPECT_NEAR(on_axis.nearest_point_distance[0], 0.10, 1e-6);
  // p = (0.38, -0.08, 2): d(p) = 0.08 < r_ROI to segment 0; x_2 at sqrt(0.12^2 + 0.08^2) = 0.1442 m is
  // nearer than x_1 at sqrt(0.13^2 + 0.08^2) = 0.1526 m, and segment 1 is 0.1442 m away: beyond
  // r_ROI + the cell's half diagonal, within r_ROI + half the largest x_k step, which the grid must list.
  const RoiPoints aside = roiOf({{0.38f, -0.08f, 2.0f}}, kSmallRoiRadiusM);
  ASSERT_EQ(aside.size(), 1u);
  EXPECT_EQ(aside.segment[0], 0);
  EXPECT_NEAR(aside.distance[0], 0.08, 1e-6);
  EXPECT_EQ(aside.nearest_point[0], 2);
  EXPECT_NEAR(aside.nearest_point_distance[0], std::hypot(0.12, 0.08), 1e-6);
}

TEST(RoiEdges, NearestInterpolationPointsOnALatticeMatchBruteForce) {
  // Every lattice point within r_ROI of the coarse skeleton: d(p) and min_k |p - x_k| by brute force.
  const Skeleton skeleton = handSkeleton(kCoarseSpacingM);
  std::vector<Eigen::Vector3f> lattice;
  for (int i = 0; i <= 110; ++i)
    for (int j = 0; j <= 70; ++j)
      for (int k = 0; k <= 4; ++k)
        lattice.emplace_back(-0.45f + 0.01f * static_cast<float>(i), -0.35f + 0.01f * static_cast<float>(j),
                             1.96f + 0.02f * static_cast<float>(k));
  const RoiPoints roi = roiOf(lattice, kSmallRoiRadiusM);
  ASSERT_GT(roi.size(), 500u);
  for (std::size_t r = 0; r < roi.size(); ++r) {
    const Eigen::Vector3d p = lattice[static_cast<std::size_t>(roi.pixel[r])].cast<double>();
    const double nearest = (skeleton.points_camera.colwise() - p).colwise().norm().minCoeff();
    ASSERT_NEAR(roi.nearest_point_distance[r], nearest, 1e-5) << "at (" << p.transpose() << ")";
    EXPECT_NEAR((skeleton.points_camera.col(roi.nearest_point[r]) - p).norm(), nearest, 1e-5);
  }
}

TEST(KMeansEdges, FewerPointsThanClustersLeaveTheSurplusClustersEmpty) {
  // Two points, three clusters: seed 0 is (0, 0, 2) (both are nearest the centroid: the lower index),
  // seed 1 the other point, seed 2 a copy of seed 0. The empty cluster takes a point only from a
  // cluster of at least two, so each point keeps its own cluster and cluster 2 stays empty.
  RoiPoints points;
  for (const float x : {0.0f, 1.0f}) points.x.push_back(x), points.y.push_back(0.0f), points.z.push_back(2.0f);
  ContinuousKMeans kmeans(3, 10, 1e-6);
  std::vector<std::int32_t> labels;
  kmeans.cluster(points, labels);
  EXPECT_EQ(labels, (std::vector<std::int32_t>{0, 1}));
  EXPECT_EQ(kmeans.sizes(), (std::vector<std::int64_t>{1, 1, 0}));
  EXPECT_EQ(kmeans.means(), (std::vector<float>{0, 0, 2, 1, 0, 2, 0, 0, 2}));
}

TEST(ClassifyEdges, Equation11IsStrictlyNearerThanDpdAndHoldsAtBothEndEffectors) {
  // Left end-effector at (0, 0, 2), right at (1, 0, 2), d_pd = 0.25 m. One point per superpixel, each
  // 0.2 m from the skeleton (beyond d_TH = 0.1 m: none is robot); no movable links (no obstacles).
  const std::vector<float> means = {
      0.25f, 0.0f, 2.0f,  // exactly d_pd from the left end-effector: not the object
      1.10f, 0.0f, 2.0f,  // 0.10 m from the right one: the object
      0.10f, 0.0f, 2.0f,  // 0.10 m from the left one: the object
  };
  RoiPoints points;
  for (int j = 0; j < 3; ++j) {
    points.x.push_back(means[3 * j]), points.y.push_back(means[3 * j + 1]), points.z.push_back(means[3 * j + 2]);
    points.distance.push_back(0.2f);
  }
  const std::vector<std::int32_t> cluster = {0, 1, 2};
  const std::vector<std::int64_t> sizes = {1, 1, 1};
  Eigen::Matrix<double, 3, 2> end_effectors;
  end_effectors.col(0) = Eigen::Vector3d(0, 0, 2);
  end_effectors.col(1) = Eigen::Vector3d(1, 0, 2);
  std::vector<std::int8_t> superpixel_labels;
  std::vector<std::uint8_t> superpixel_arms;
  PointLabels labels;
  classifySuperpixels(points, cluster, means, sizes, {}, ArmLinks{}, end_effectors, 0.1, 0.25, 0.3, superpixel_labels,
                      superpixel_arms, labels);
  EXPECT_EQ(superpixel_labels, (std::vector<std::int8_t>{kOther, kObject, kObject}));
  EXPECT_EQ(labels.label, (std::vector<std::uint8_t>{kOther, kObject, kObject}));
  EXPECT_EQ(labels.robot, (std::vector<std::uint8_t>{0, 0, 0}));
}

TEST(ArmLinksEdges, TheMovableSpheresAreThoseOfMovableSegmentsWhateverTheirArm) {
  // handSkeleton(0.3): segments 0 and 1 are the left arm's and movable (x_0 .. x_4), segment 2 the fixed
  // body (x_5 .. x_7). A movable segment of the body (a head) is movable but of neither arm's spheres.
  Skeleton skeleton = handSkeleton(kCoarseSpacingM);
  skeleton.end_effectors_camera.col(0) = Eigen::Vector3d(0.5, 0.4, 2);
  skeleton.end_effectors_camera.col(1) = Eigen::Vector3d(5, 5, 5);
  ArmLinks links;
  links.build(skeleton);
  EXPECT_EQ(links.movable_spheres, (std::vector<std::uint8_t>{1, 1, 1, 1, 1, 0, 0, 0}));
  EXPECT_EQ(links.spheres[0], (std::vector<std::int32_t>{0, 1, 2, 3, 4}));
  EXPECT_TRUE(links.spheres[1].empty());
  EXPECT_EQ(links.end_segment[0], 1);
  skeleton.segment_movable[2] = 1;  // the body's segment made movable, as a head's is
  links.build(skeleton);
  EXPECT_EQ(links.movable_spheres, (std::vector<std::uint8_t>{1, 1, 1, 1, 1, 1, 1, 1}));
  EXPECT_EQ(links.spheres[0].size(), 5u);
}
