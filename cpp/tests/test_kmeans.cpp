#include "baxter_guard/perception/kmeans.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace baxter_guard;

namespace {

RoiPoints blobs(const std::vector<Eigen::Vector3f>& centres, int per_blob, float sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, sigma);
  RoiPoints p;
  for (const auto& c : centres)
    for (int i = 0; i < per_blob; ++i) {
      p.x.push_back(c.x() + n(rng));
      p.y.push_back(c.y() + n(rng));
      p.z.push_back(c.z() + n(rng));
    }
  return p;
}

}  // namespace

TEST(KMeans, SeparatesBlobsAndInheritsMeans) {
  const std::vector<Eigen::Vector3f> centres = {{0, 0, 2}, {0.5, 0, 2}, {0, 0.5, 2.5}};
  const RoiPoints points = blobs(centres, 500, 0.02f, 1);
  ContinuousKMeans kmeans(3, 20, 1e-6);
  std::vector<std::int32_t> labels;
  kmeans.cluster(points, labels);
  for (int b = 0; b < 3; ++b) {
    const int label = labels[b * 500];
    for (int i = 0; i < 500; ++i) ASSERT_EQ(labels[b * 500 + i], label);
    const Eigen::Vector3f mean(kmeans.means()[3 * label], kmeans.means()[3 * label + 1], kmeans.means()[3 * label + 2]);
    EXPECT_LT((mean - centres[b]).norm(), 0.005f);
  }
  // Remark 4: the next frame starts from these means and converges at once.
  kmeans.cluster(points, labels);
  EXPECT_EQ(kmeans.lastIterations(), 1);
  kmeans.reset();
  EXPECT_FALSE(kmeans.seeded());
}

TEST(KMeans, EmptyClustersAreReseededAndFewPointsAreHandled) {
  RoiPoints two = blobs({{0, 0, 2}, {1, 0, 2}}, 1, 0.0f, 2);
  ContinuousKMeans kmeans(5, 5, 1e-6);
  std::vector<std::int32_t> labels;
  kmeans.cluster(two, labels);
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_NE(labels[0], labels[1]);
  std::int64_t total = 0;
  for (auto s : kmeans.sizes()) total += s;
  EXPECT_EQ(total, 2);
  // All points move far away: the inherited means are all empty but one, and get re-seeded.
  const RoiPoints moved = blobs({{5, 5, 2}, {5.5, 5, 2}, {5, 5.5, 2}, {5.5, 5.5, 2}, {6, 6, 2}}, 50, 0.01f, 3);
  kmeans.cluster(moved, labels);
  for (auto s : kmeans.sizes()) EXPECT_GT(s, 0);
  RoiPoints none;
  kmeans.cluster(none, labels);
  EXPECT_TRUE(labels.empty());
}

TEST(KMeans, TheSeedingFrameRunsUpToItsOwnCapAndLaterFramesToTheirs) {
  // Many overlapping blobs: farthest-point seeds need many iterations to converge.
  std::vector<Eigen::Vector3f> centres;
  for (int i = 0; i < 12; ++i)
    centres.emplace_back(0.05f * static_cast<float>(i), 0.03f * static_cast<float>(i % 3), 2.0f);
  const RoiPoints points = blobs(centres, 200, 0.03f, 4);
  std::vector<std::int32_t> labels;
  ContinuousKMeans capped(12, 2, 1e-7);
  capped.cluster(points, labels);
  EXPECT_EQ(capped.lastIterations(), 2);
  ContinuousKMeans converged(12, 2, 1e-7, /*seed_iterations=*/500);
  converged.cluster(points, labels);
  EXPECT_GT(converged.lastIterations(), 2);
  EXPECT_LT(converged.lastIterations(), 500);  // stopped by the tolerance, not the cap
  const RoiPoints shifted = blobs(centres, 200, 0.03f, 5);
  converged.cluster(shifted, labels);
  EXPECT_LE(converged.lastIterations(), 2);  // inherited means: the per-frame cap again
  converged.reset();
  converged.cluster(points, labels);
  EXPECT_GT(converged.lastIterations(), 2);  // a reset seeds again, with the seeding cap
}
