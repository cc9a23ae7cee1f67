#pragma once
// Region of interest (eq. 5-7): points nearer than r_ROI to the skeleton, with their exact
// distance d(p) to the segments and their nearest interpolation point x_k.

#include "baxter_guard/kinematics/skeleton.hpp"
#include "baxter_guard/perception/cloud.hpp"
#include "baxter_guard/perception/roi_points.hpp"
#include "baxter_guard/perception/segment_distance.hpp"
#include "baxter_guard/perception/stages.hpp"

#include <cstdint>
#include <vector>

namespace baxter_guard {

/// The skeleton's segments in single precision (X_i, X_{i+1} - X_i), for the hot loops after.
void skeletonSegments(const Skeleton& skeleton, std::vector<SegmentF>& segments);

/// Exact nearest-segment and nearest-x_k queries for points within a radius of the skeleton,
/// accelerated by a uniform grid whose cells list the segments that can matter, nearest first.
class RoiFilter : public RoiStage {
 public:
  /// Rebuilds the grid for this frame's skeleton (camera frame) and ROI radius r_ROI.
  void setSkeleton(const Skeleton& skeleton, double roi_radius_m) override;
  /// Eq. 7: appends to `out` (after clearing it) the points of `cloud` with d(p) < r_ROI.
  void filter(const Cloud& cloud, RoiPoints& out) override;

 private:
  struct Entry {
    float lower_bound;  // no point of the cell is nearer than this to the segment
    std::int32_t segment;
  };
  bool query(float px, float py, float pz, float& distance, std::int32_t& segment, std::int32_t& nearest,
             float& nearest_distance) const;

  std::vector<SegmentF> segments_;
  std::vector<std::int32_t> first_point_, divisions_, last_division_;
  std::vector<float> points_;  // x_k, 3 floats each
  float radius_ = 0.0f, cell_ = 0.1f;
  float origin_[3] = {0, 0, 0};
  int dims_[3] = {0, 0, 0};
  std::vector<std::int32_t> cell_start_;  // CSR offsets into entries_, size cells + 1
  std::vector<Entry> entries_;
  std::vector<std::pair<std::int32_t, Entry>> scratch_;
  std::vector<std::int32_t> last_fill_;
};

}  // namespace baxter_guard
