#pragma once
// The pipeline's exchangeable stages: the region of interest (stages 2-3, eq. 5-7) and the
// superpixels (stage 4, eq. 8), each with the core implementation and the PCL-primitive baseline.

#include "baxter_guard/kinematics/skeleton.hpp"
#include "baxter_guard/perception/cloud.hpp"
#include "baxter_guard/perception/config.hpp"
#include "baxter_guard/perception/roi_points.hpp"

#include <cstdint>
#include <memory>
#include <vector>

namespace baxter_guard {

/// Stages 2-3: the points of a frame's cloud within r_ROI of the skeleton (eq. 7).
class RoiStage {
 public:
  virtual ~RoiStage() = default;
  /// This frame's skeleton (camera frame) and r_ROI.
  virtual void setSkeleton(const Skeleton& skeleton, double roi_radius_m) = 0;
  /// Fills `out` (after clearing it, raster order) with the ROI points of `cloud`.
  virtual void filter(const Cloud& cloud, RoiPoints& out) = 0;
};

/// Stage 4: superpixels of the ROI points.
class SuperpixelStage {
 public:
  virtual ~SuperpixelStage() = default;
  /// `labels` gets one cluster index per point.
  virtual void cluster(const RoiPoints& points, std::vector<std::int32_t>& labels) = 0;
  /// Means, 3 floats per cluster, and the points in each, after the last cluster() call.
  virtual const std::vector<float>& means() const = 0;
  virtual const std::vector<std::int64_t>& sizes() const = 0;
  /// Forget what is carried from frame to frame.
  virtual void reset() = 0;
};

struct PipelineStages {
  std::unique_ptr<RoiStage> roi;
  std::unique_ptr<SuperpixelStage> superpixels;
};

/// The implementations `config.stages` names: the core's (RoiFilter, ContinuousKMeans) or the
/// PCL-primitive baselines (PclRoiSearch, PclKMeansSuperpixels).
PipelineStages makeStages(const PipelineConfig& config);

}  // namespace baxter_guard
