#include "baxter_guard/baselines/pcl_kmeans.hpp"

#include <pcl/ml/kmeans.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace baxter_guard {
namespace {

/// pcl::Kmeans keeps its point-to-cluster assignment protected; this exposes it read-only.
class KmeansWithAssignment : public pcl::Kmeans {
 public:
  using pcl::Kmeans::Kmeans;
  const PointsToClusters& assignment() const { return points_to_clusters_; }
};

}  // namespace

PclKMeansSuperpixels::PclKMeansSuperpixels(int clusters) : k_(clusters) {
  if (clusters < 1) throw std::invalid_argument("superpixels: must be >= 1, got " + std::to_string(clusters));
  means_.assign(3 * static_cast<std::size_t>(k_), 0.0f);
  sizes_.assign(static_cast<std::size_t>(k_), 0);
}

void PclKMeansSuperpixels::cluster(const RoiPoints& points, std::vector<std::int32_t>& labels) {
  const std::size_t n = points.size();
  labels.resize(n);
  sizes_.assign(static_cast<std::size_t>(k_), 0);
  if (n == 0) return;
  data_.resize(n);
  for (std::size_t i = 0; i < n; ++i) data_[i] = {points.x[i], points.y[i], points.z[i]};
  KmeansWithAssignment kmeans(static_cast<unsigned>(n), 3);
  kmeans.setClusterSize(static_cast<unsigned>(k_));
  kmeans.setInputData(data_);
  kmeans.kMeans();
  const auto& assignment = kmeans.assignment();
  for (std::size_t i = 0; i < n; ++i) {
    labels[i] = static_cast<std::int32_t>(assignment[i]);
    ++sizes_[assignment[i]];
  }
  // The means of the final assignment (pcl::Kmeans' own centroids carry the previous iteration's
  // value into the next sum, and are NaN for empty clusters).
  std::vector<double> sums(3 * static_cast<std::size_t>(k_), 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    sums[3 * labels[i]] += points.x[i];
    sums[3 * labels[i] + 1] += points.y[i];
    sums[3 * labels[i] + 2] += points.z[i];
  }
  for (int j = 0; j < k_; ++j)
    for (int axis = 0; axis < 3; ++axis)
      means_[3 * j + axis] = sizes_[j] ? static_cast<float>(sums[3 * j + axis] / static_cast<double>(sizes_[j])) : 0.0f;
}

}  // namespace baxter_guard
