#include "baxter_guard/perception/roi.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace baxter_guard;

namespace {

// A skeleton of two chains built by hand: an L-shaped arm and a short body segment.
Skeleton handSkeleton(double spacing) {
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> segs = {
      {{0, 0, 2}, {0.5, 0, 2}}, {{0.5, 0, 2}, {0.5, 0.4, 2}}, {{-0.3, -0.3, 2.2}, {-0.3, 0.3, 2.2}}};
  const std::vector<bool> closes = {false, true, true};
  Skeleton s;
  s.segment_start_camera.resize(3, 3);
  s.segment_end_camera.resize(3, 3);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 3; ++i) {
    s.segment_start_camera.col(i) = segs[i].first;
    s.segment_end_camera.col(i) = segs[i].second;
    s.segment_arm.push_back(i < 2 ? 1 : 0);
    s.segment_movable.push_back(i < 2);
    const int m = static_cast<int>(std::ceil((segs[i].second - segs[i].first).norm() / spacing - 1e-9));
    s.segment_first_point.push_back(static_cast<int>(points.size()));
    s.segment_divisions.push_back(m);
    s.segment_closes_chain.push_back(closes[i]);
    for (int j = 0; j <= (closes[i] ? m : m - 1); ++j) {
      points.push_back(segs[i].first + (double(j) / m) * (segs[i].second - segs[i].first));
      s.point_segment.push_back(i);
    }
  }
  s.points_camera.resize(3, static_cast<Eigen::Index>(points.size()));
  for (std::size_t k = 0; k < points.size(); ++k) s.points_camera.col(k) = points[k];
  return s;
}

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
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> ux(-1.0f, 1.2f), uy(-1.0f, 1.0f), uz(1.3f, 2.9f);
  Cloud cloud;
  for (int i = 0; i < 20000; ++i) {
    cloud.points.push_back(pcl::PointXYZ(ux(rng), uy(rng), uz(rng)));
    cloud.pixels.push_back(i);
  }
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
