#pragma once
// Baseline superpixels (eq. 8) from pcl::Kmeans (pcl/ml). It cannot start from given means, so
// every frame is clustered from scratch, and it iterates until no point moves (no bound).

#include "baxter_guard/perception/roi.hpp"
#include "baxter_guard/perception/stages.hpp"

#include <cstdint>
#include <vector>

namespace baxter_guard {

class PclKMeansSuperpixels : public SuperpixelStage {
 public:
  explicit PclKMeansSuperpixels(int clusters);

  /// Clusters `points` with a fresh pcl::Kmeans; `labels` gets one cluster index per point.
  void cluster(const RoiPoints& points, std::vector<std::int32_t>& labels) override;
  /// Nothing is carried from frame to frame.
  void reset() override {}

  int clusters() const { return k_; }
  /// Means, 3 floats per cluster; clusters left empty by pcl::Kmeans have size 0.
  const std::vector<float>& means() const override { return means_; }
  const std::vector<std::int64_t>& sizes() const override { return sizes_; }

 private:
  int k_;
  std::vector<float> means_;
  std::vector<std::int64_t> sizes_;
  std::vector<std::vector<float>> data_;
};

}  // namespace baxter_guard
