#include "baxter_guard/perception/roi.hpp"
#include "hand_skeleton.hpp"

#include <gtest/gtest.h>

using namespace baxter_guard;
using baxter_guard::test::handSkeleton;
using baxter_guard::test::uniformCloud;

namespace {

double bruteSegmentDistance(const Skeleton& s, const Eigen::Vector3d& p, int& nearest) {
  double best = 1e9;
  for (Eigen::Index i = 0; i < s.segment_start_camera.cols(); ++i) {
    const Eigen::Vector3d a = s.segment_start_camera.col(i), d = s.segment_end_camera.col(i) - a;
    const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
    const double dist = (p - (a + t * d)).norm();
    if (dist < best) best = dist, nearest = static_cast<int>(i);
  }
  return best;
}

}  // namespace

TEST(Roi, MatchesBruteForceDistancesAndNearestPoints) {
  const Skeleton skeleton = handSkeleton(0.05);
  RoiFilter filter;
  filter.setSkeleton(skeleton, 0.4);
  const Cloud cloud = uniformCloud(20000, 3);
  RoiPoints roi;
  filter.filter(cloud, roi);
  std::size_t expected_inside = 0, r = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p = cloud.points[i].getVector3fMap().cast<double>();
    int segment = -1;
    const double d = bruteSegmentDistance(skeleton, p, segment);
    if (std::abs(d - 0.4) < 1e-5) continue;  // float vs double at the boundary
    if (d >= 0.4) continue;
    ++expected_inside;
    while (r < roi.size() && roi.pixel[r] < i) ++r;
    ASSERT_LT(r, roi.size());
    ASSERT_EQ(roi.pixel[r], i) << "point " << i << " at d = " << d << " missing from the ROI";
    EXPECT_NEAR(roi.distance[r], d, 1e-5);
    // Nearest interpolation point: brute force over every x_k.
    Eigen::Index best_k = 0;
    (skeleton.points_camera.colwise() - p).colwise().squaredNorm().minCoeff(&best_k);
    EXPECT_NEAR(roi.nearest_point_distance[r], (skeleton.points_camera.col(best_k) - p).norm(), 1e-5);
  }
  EXPECT_GT(expected_inside, 1000u);
  EXPECT_NEAR(static_cast<double>(roi.size()), static_cast<double>(expected_inside), 3.0);
}
