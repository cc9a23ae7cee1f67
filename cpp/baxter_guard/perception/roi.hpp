#pragma once
// Region of interest (eq. 5-7): points nearer than r_ROI to the skeleton, with their exact
// distance d(p) to the segments and their nearest interpolation point x_k.

#include "baxter_guard/kinematics/skeleton.hpp"
#include "baxter_guard/perception/cloud.hpp"
#include "baxter_guard/perception/segment_distance.hpp"

#include <cstdint>
#include <vector>

namespace baxter_guard {

/// ROI points in structure-of-arrays layout (raster order), for the vectorisable loops after.
struct RoiPoints {
  std::vector<float> x, y, z;
  std::vector<float> distance;                // d(p), eq. 6 with exact point-to-segment distances
  std::vector<std::int32_t> pixel;            // v * width + u
  std::vector<std::int32_t> segment;          // the nearest segment
  std::vector<std::int32_t> nearest_point;    // k*(p) = argmin_k |p - x_k|
  std::vector<float> nearest_point_distance;  // |p - x_k*|
  std::size_t size() const { return x.size(); }
  void clear();
};

/// Exact nearest-segment and nearest-x_k queries for points within a radius of the skeleton,
/// accelerated by a uniform grid whose cells list the segments that can matter, nearest first.
class RoiFilter {
 public:
  /// Rebuilds the grid for this frame's skeleton (camera frame) and ROI radius r_ROI.
  void setSkeleton(const Skeleton& skeleton, double roi_radius_m);
  /// Eq. 7: appends to `out` (after clearing it) the points of `cloud` with d(p) < r_ROI.
  void filter(const Cloud& cloud, RoiPoints& out) const;
  /// The segments of the last setSkeleton() in single precision.
  const std::vector<SegmentF>& segments() const { return segments_; }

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
