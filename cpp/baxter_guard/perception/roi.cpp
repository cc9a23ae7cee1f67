#include "baxter_guard/perception/roi.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace baxter_guard {

void RoiPoints::clear() {
  for (auto* v : {&x, &y, &z, &distance, &nearest_point_distance}) v->clear();
  for (auto* v : {&pixel, &segment, &nearest_point}) v->clear();
}

void skeletonSegments(const Skeleton& skeleton, std::vector<SegmentF>& segments) {
  const Eigen::Index n = skeleton.segment_start_camera.cols();
  segments.resize(static_cast<std::size_t>(n));
  for (Eigen::Index s = 0; s < n; ++s) {
    const Eigen::Vector3d a = skeleton.segment_start_camera.col(s), d = skeleton.segment_end_camera.col(s) - a;
    const double length2 = d.squaredNorm();
    segments[s] = {static_cast<float>(a.x()),
                   static_cast<float>(a.y()),
                   static_cast<float>(a.z()),
                   static_cast<float>(d.x()),
                   static_cast<float>(d.y()),
                   static_cast<float>(d.z()),
                   length2 > 0 ? static_cast<float>(1.0 / length2) : 0.0f};
  }
}

void RoiFilter::setSkeleton(const Skeleton& skeleton, double roi_radius_m) {
  const Eigen::Index n = skeleton.segment_start_camera.cols();
  skeletonSegments(skeleton, segments_);
  first_point_ = skeleton.segment_first_point;
  divisions_ = skeleton.segment_divisions;
  last_division_.resize(static_cast<std::size_t>(n));
  radius_ = static_cast<float>(roi_radius_m);
  points_.resize(3 * static_cast<std::size_t>(skeleton.points_camera.cols()));
  for (Eigen::Index k = 0; k < skeleton.points_camera.cols(); ++k)
    for (int axis = 0; axis < 3; ++axis) points_[3 * k + axis] = static_cast<float>(skeleton.points_camera(axis, k));

  // A cell lists every segment within radius + (largest x_k step) / 2 of any of its points: the
  // nearest segment of an ROI point, and the segment of its nearest x_k, are then always listed.
  double max_step = 0.0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (Eigen::Index s = 0; s < n; ++s) {
    const Eigen::Vector3d a = skeleton.segment_start_camera.col(s), b = skeleton.segment_end_camera.col(s);
    last_division_[s] = skeleton.segment_closes_chain[s] ? divisions_[s] : divisions_[s] - 1;
    max_step = std::max(max_step, (b - a).norm() / divisions_[s]);
    lo = lo.cwiseMin(a.cwiseMin(b));
    hi = hi.cwiseMax(a.cwiseMax(b));
  }
  const double reach = roi_radius_m + 0.5 * max_step;
  cell_ = static_cast<float>(std::clamp(roi_radius_m / 3.0, 0.03, 0.2));
  const double half_diagonal = 0.5 * std::sqrt(3.0) * cell_;
  for (int axis = 0; axis < 3; ++axis) {
    origin_[axis] = static_cast<float>(lo[axis] - reach);
    dims_[axis] = std::max(1, static_cast<int>(std::ceil((hi[axis] - lo[axis] + 2 * reach) / cell_)));
  }

  scratch_.clear();
  const double list_radius = reach + half_diagonal;
  for (Eigen::Index s = 0; s < n; ++s) {
    const SegmentF& seg = segments_[s];
    const Eigen::Vector3d a = skeleton.segment_start_camera.col(s), b = skeleton.segment_end_camera.col(s);
    int from[3], to[3];
    for (int axis = 0; axis < 3; ++axis) {
      from[axis] =
          std::max(0, static_cast<int>(std::floor((std::min(a[axis], b[axis]) - list_radius - origin_[axis]) / cell_)));
      to[axis] =
          std::min(dims_[axis] - 1,
                   static_cast<int>(std::floor((std::max(a[axis], b[axis]) + list_radius - origin_[axis]) / cell_)));
    }
    for (int i = from[0]; i <= to[0]; ++i)
      for (int j = from[1]; j <= to[1]; ++j)
        for (int k = from[2]; k <= to[2]; ++k) {
          const float cx = origin_[0] + (i + 0.5f) * cell_, cy = origin_[1] + (j + 0.5f) * cell_,
                      cz = origin_[2] + (k + 0.5f) * cell_;
          const double centre_distance = std::sqrt(segmentDistance2(seg, cx, cy, cz));
          if (centre_distance > list_radius) continue;
          const std::int32_t cell = (i * dims_[1] + j) * dims_[2] + k;
          scratch_.push_back(
              {cell,
               {static_cast<float>(std::max(0.0, centre_distance - half_diagonal)), static_cast<std::int32_t>(s)}});
        }
  }
  // Counting sort by cell, then each cell's list nearest-first so that queries can stop early.
  const std::size_t cells = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
  cell_start_.assign(cells + 1, 0);
  for (const auto& [cell, entry] : scratch_) ++cell_start_[cell + 1];
  for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  entries_.resize(scratch_.size());
  std::vector<std::int32_t>& fill = last_fill_;
  fill.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (const auto& [cell, entry] : scratch_) entries_[fill[cell]++] = entry;
  for (std::size_t c = 0; c < cells; ++c)
    std::sort(entries_.begin() + cell_start_[c], entries_.begin() + cell_start_[c + 1],
              [](const Entry& l, const Entry& r) {
                return l.lower_bound < r.lower_bound || (l.lower_bound == r.lower_bound && l.segment < r.segment);
              });
}

bool RoiFilter::query(float px, float py, float pz, float& distance, std::int32_t& segment, std::int32_t& nearest,
                      float& nearest_distance) const {
  // The cell's coordinates; outside the grid (or NaN) is outside the ROI. Inside, the offsets are
  // non-negative, so truncation is the floor.
  const float fi = (px - origin_[0]) / cell_, fj = (py - origin_[1]) / cell_, fk = (pz - origin_[2]) / cell_;
  if (!(fi >= 0.0f && fj >= 0.0f && fk >= 0.0f && fi < static_cast<float>(dims_[0]) &&
        fj < static_cast<float>(dims_[1]) && fk < static_cast<float>(dims_[2])))
    return false;
  const int i = static_cast<int>(fi), j = static_cast<int>(fj), k = static_cast<int>(fk);
  const std::int32_t cell = (i * dims_[1] + j) * dims_[2] + k;
  const float radius2 = radius_ * radius_;
  float best2 = std::numeric_limits<float>::infinity(), best_point2 = best2;
  std::int32_t best_segment = -1, best_point = -1;
  for (std::int32_t e = cell_start_[cell]; e < cell_start_[cell + 1]; ++e) {
    const Entry& entry = entries_[e];
    const float lb2 = entry.lower_bound * entry.lower_bound;
    if (lb2 >= best2 && lb2 >= best_point2) break;         // nothing later can be nearer
    if (lb2 >= radius2 && best2 >= radius2) return false;  // not in the ROI (eq. 7)
    const SegmentF& s = segments_[entry.segment];
    const float t = segmentParameter(s, px, py, pz);
    const float d2 = segmentDistance2(s, px, py, pz, t);
    if (d2 < best2 || (d2 == best2 && entry.segment < best_segment)) best2 = d2, best_segment = entry.segment;
    // The x_k of this segment nearest p is the one nearest the projection of p (eq. 5 spacing).
    const int m = divisions_[entry.segment];
    const int jj = std::clamp(static_cast<int>(std::lround(t * m)), 0, last_division_[entry.segment]);
    const std::int32_t kk = first_point_[entry.segment] + jj;
    // Distances to the stored x_k, so that coincident x_k (chains meeting at a joint) tie exactly.
    const float* x = &points_[3 * static_cast<std::size_t>(kk)];
    const float ex = px - x[0], ey = py - x[1], ez = pz - x[2];
    const float dk2 = ex * ex + ey * ey + ez * ez;
    if (dk2 < best_point2 || (dk2 == best_point2 && kk < best_point)) best_point2 = dk2, best_point = kk;
  }
  if (!(best2 < radius2)) return false;
  distance = std::sqrt(best2);
  segment = best_segment;
  nearest = best_point;
  nearest_distance = std::sqrt(best_point2);
  return true;
}

void RoiFilter::filter(const Cloud& cloud, RoiPoints& out) {
  out.clear();
  const std::size_t n = cloud.points.size();
  for (std::size_t i = 0; i < n; ++i) {
    const pcl::PointXYZ& p = cloud.points[i];
    float d, dk;
    std::int32_t s, k;
    if (!query(p.x, p.y, p.z, d, s, k, dk)) continue;
    out.x.push_back(p.x);
    out.y.push_back(p.y);
    out.z.push_back(p.z);
    out.distance.push_back(d);
    out.pixel.push_back(cloud.pixels[i]);
    out.segment.push_back(s);
    out.nearest_point.push_back(k);
    out.nearest_point_distance.push_back(dk);
  }
}

}  // namespace baxter_guard
