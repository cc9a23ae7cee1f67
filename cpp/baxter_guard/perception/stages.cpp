#include "baxter_guard/perception/stages.hpp"

#include "baxter_guard/baselines/pcl_kmeans.hpp"
#include "baxter_guard/baselines/pcl_roi.hpp"
#include "baxter_guard/perception/kmeans.hpp"
#include "baxter_guard/perception/roi.hpp"

namespace baxter_guard {

PipelineStages makeStages(const PipelineConfig& config) {
  if (config.stages == Stages::PclPrimitives)
    return {std::make_unique<PclRoiSearch>(), std::make_unique<PclKMeansSuperpixels>(config.superpixels)};
  // The guard method caps the seeding frame's k-means apart (superpixels.seed_iterations).
  const int seed_iterations =
      config.method == Method::Guard ? config.kmeans_seed_iterations : config.kmeans_max_iterations;
  return {std::make_unique<RoiFilter>(),
          std::make_unique<ContinuousKMeans>(config.superpixels, config.kmeans_max_iterations,
                                             config.kmeans_tolerance_m, seed_iterations)};
}

}  // namespace baxter_guard
