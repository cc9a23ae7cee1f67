#pragma once
// Continuous k-means over the ROI (eq. 8, Remark 4): means inherited from the previous frame.

#include "baxter_guard/perception/roi.hpp"

#include <cstdint>
#include <vector>

namespace baxter_guard {

/// Over-segments the ROI into k superpixels; keeps its means across frames (see docs/pipeline.md §4).
class ContinuousKMeans : public SuperpixelStage {
 public:
  /// `seed_iterations`: the cap on the frame that seeds the means (no earlier frame to inherit
  /// from, so its superpixels need to converge; 0 = max_iterations).
  ContinuousKMeans(int clusters, int max_iterations, double tolerance_m, int seed_iterations = 0);

  /// Clusters `points`; `labels` gets one cluster index per point. No points: nothing changes.
  void cluster(const RoiPoints& points, std::vector<std::int32_t>& labels) override;
  /// Forget the means: the next frame is seeded again.
  void reset() override { seeded_ = false; }

  int clusters() const { return k_; }
  bool seeded() const { return seeded_; }
  /// Means, 3 floats per cluster (x, y, z).
  const std::vector<float>& means() const override { return means_; }
  /// Points in each cluster after the last cluster() call.
  const std::vector<std::int64_t>& sizes() const override { return sizes_; }
  /// Iterations the last cluster() call ran.
  int lastIterations() const { return last_iterations_; }

 private:
  void seed(const RoiPoints& points);
  void assign(const RoiPoints& points, std::vector<std::int32_t>& labels);
  void reseedEmpty(const RoiPoints& points, std::vector<std::int32_t>& labels);
  double updateMeans(const RoiPoints& points, const std::vector<std::int32_t>& labels);

  int k_, max_iterations_, seed_iterations_;
  double tolerance_m_;
  bool seeded_ = false;
  int last_iterations_ = 0;
  std::vector<float> means_;
  std::vector<std::int64_t> sizes_;
  std::vector<float> distance2_;  // per point: squared distance to its mean
  std::vector<double> sums_;
};

}  // namespace baxter_guard
