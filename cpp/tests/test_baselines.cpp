// The PCL-primitive baseline stages against brute force: the k-d tree ROI against every x_k, and
// pcl::Kmeans' result against the fixed point of Lloyd's iteration.

#include "baxter_guard/baselines/pcl_kmeans.hpp"
#include "baxter_guard/baselines/pcl_roi.hpp"
#include "hand_skeleton.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace baxter_guard;
using baxter_guard::test::handSkeleton;
using baxter_guard::test::uniformCloud;

TEST(PclRoiSearch, MatchesBruteForceNearestInterpolationPoint) {
  const Skeleton skeleton = handSkeleton(0.05);
  PclRoiSearch search;
  search.setSkeleton(skeleton, 0.3);
  const Cloud cloud = uniformCloud(20000, 5);
  RoiPoints roi;
  search.filter(cloud, roi);
  std::size_t inside = 0, r = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p = cloud.points[i].getVector3fMap().cast<double>();
    Eigen::Index k = 0;
    const double d = std::sqrt((skeleton.points_camera.colwise() - p).colwise().squaredNorm().minCoeff(&k));
    if (std::abs(d - 0.3) < 1e-5 || d >= 0.3) continue;  // eq. 6 with x_k; float vs double at the boundary
    ++inside;
    while (r < roi.size() && roi.pixel[r] < i) ++r;
    ASSERT_LT(r, roi.size());
    ASSERT_EQ(roi.pixel[r], i) << "point " << i << " at d = " << d << " missing from the ROI";
    EXPECT_NEAR(roi.distance[r], d, 1e-5);
    EXPECT_EQ(roi.nearest_point[r], k);
    EXPECT_EQ(roi.segment[r], skeleton.point_segment[k]);
  }
  EXPECT_GT(inside, 1000u);
  EXPECT_NEAR(static_cast<double>(roi.size()), static_cast<double>(inside), 3.0);
}

TEST(PclKMeansSuperpixels, ReturnsAFixedPointOfLloydsIteration) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  RoiPoints points;
  for (int i = 0; i < 3000; ++i) {
    points.x.push_back(u(rng));
    points.y.push_back(u(rng));
    points.z.push_back(2.0f + u(rng));
  }
  PclKMeansSuperpixels kmeans(8);
  std::vector<std::int32_t> labels;
  kmeans.cluster(points, labels);
  ASSERT_EQ(labels.size(), points.size());
  std::vector<double> sums(24, 0.0);
  std::vector<std::int64_t> sizes(8, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    ++sizes[labels[i]];
    sums[3 * labels[i]] += points.x[i];
    sums[3 * labels[i] + 1] += points.y[i];
    sums[3 * labels[i] + 2] += points.z[i];
  }
  const std::vector<float>& means = kmeans.means();
  for (int j = 0; j < 8; ++j) {
    EXPECT_EQ(sizes[j], kmeans.sizes()[j]);
    if (sizes[j] == 0) continue;
    for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(means[3 * j + axis], sums[3 * j + axis] / sizes[j], 1e-5);
  }
  // Converged: no point is nearer to another mean than to its own by more than float noise
  // (pcl::Kmeans compares against its own slightly shifted centroids, see pcl_kmeans.cpp).
  for (std::size_t i = 0; i < points.size(); ++i) {
    auto distance2 = [&](int j) {
      const float dx = points.x[i] - means[3 * j], dy = points.y[i] - means[3 * j + 1],
                  dz = points.z[i] - means[3 * j + 2];
      return dx * dx + dy * dy + dz * dz;
    };
    const float own = distance2(labels[i]);
    for (int j = 0; j < 8; ++j) {
      if (sizes[j] == 0) continue;
      EXPECT_GE(distance2(j), own - 1e-3f) << "point " << i << " cluster " << j;
    }
  }
}

TEST(PclKMeansSuperpixels, EmptyInputLeavesEverySuperpixelEmpty) {
  PclKMeansSuperpixels kmeans(5);
  std::vector<std::int32_t> labels = {1, 2};
  kmeans.cluster(RoiPoints{}, labels);
  EXPECT_TRUE(labels.empty());
  for (const auto size : kmeans.sizes()) EXPECT_EQ(size, 0);
}
