#include "baxter_guard/perception/sphere_centres.hpp"

#include "baxter_guard/perception/quantile.hpp"

#include <algorithm>
#include <cmath>

namespace baxter_guard {
namespace {

/// Whether `edge` is an edge of the link's outline: walking outwards along `out` (unit) from `beyond`
/// past it, every `kEdgeStepM`, for at most `kEdgeSearchM`, the first sample with a reading is seen
/// as free (the camera sees past the link there). A nearer reading (occupied) is an occluder, beyond
/// which the link may go on; samples without a reading are crossed (the link's own projector shadow
/// on what lies behind it is a few centimetres wide), and only such samples leave the edge unconfirmed
/// (something nearer than the sensor's range, or a wide shadow, hides what lies beyond).
bool outlineEdge(const FreeSpace& free_space, const Eigen::Vector3d& edge, const Eigen::Vector3d& out, double beyond) {
  for (double t = beyond; t <= beyond + kEdgeSearchM; t += kEdgeStepM) {
    const FreeSpace::Seen seen = free_space.seen(edge + t * out);
    if (seen != FreeSpace::Seen::Unknown) return seen == FreeSpace::Seen::Free;
  }
  return false;
}

}  // namespace

SphereCentres::SphereCentres(double filter_factor, int min_points, double max_offset_m)
    : k_fr_(filter_factor), min_points_(min_points), max_offset_m_(max_offset_m) {}

void SphereCentres::apply(Skeleton& skeleton) const {
  if (static_cast<std::size_t>(offsets_.cols()) != skeleton.segment_movable.size()) return;
  for (std::size_t k = 0; k < skeleton.point_segment.size(); ++k)
    skeleton.points_camera.col(static_cast<Eigen::Index>(k)) += offsets_.col(skeleton.point_segment[k]);
}

void SphereCentres::update(const RoiPoints& points, const std::vector<std::uint8_t>& is_robot, const Skeleton& skeleton,
                           const FreeSpace& free_space) {
  const std::size_t spheres = skeleton.point_segment.size(), segments = skeleton.segment_movable.size();
  if (static_cast<std::size_t>(offsets_.cols()) != segments || widths_.size() != spheres) {
    offsets_.setZero(3, static_cast<Eigen::Index>(segments));
    widths_.assign(spheres, 0.0);
    updates_.assign(spheres, 0);
  }
  // n of each movable segment (zero where its offset is not learned this frame).
  across_.setZero(3, static_cast<Eigen::Index>(segments));
  for (std::size_t g = 0; g < segments; ++g) {
    if (!skeleton.segment_movable[g]) continue;
    const Eigen::Vector3d start = skeleton.segment_start_camera.col(g) + offsets_.col(g);
    const Eigen::Vector3d link = skeleton.segment_end_camera.col(g) - skeleton.segment_start_camera.col(g);
    const Eigen::Vector3d middle = start + 0.5 * link;
    if (link.norm() <= 0.0 || middle.norm() <= 0.0) continue;
    const Eigen::Vector3d across = link.normalized().cross(middle.normalized());
    if (across.norm() < 0.5) continue;  // the link runs within 30° of the viewing ray
    across_.col(g) = across.normalized();
  }
  // Each robot point's position across its sphere's link, n · (p - c_k), grouped by sphere.
  across_positions_.start(spheres);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (is_robot[i]) across_positions_.count(static_cast<std::size_t>(points.nearest_point[i]));
  across_positions_.layout();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!is_robot[i]) continue;
    const auto s = static_cast<std::size_t>(points.nearest_point[i]);
    const Eigen::Vector3d p(points.x[i], points.y[i], points.z[i]);
    across_positions_.add(
        s,
        static_cast<float>(
            across_.col(skeleton.point_segment[s]).dot(p - skeleton.points_camera.col(static_cast<Eigen::Index>(s)))));
  }
  // The middle of each sphere's silhouette, from the spheres whose silhouette is wholly the link's own.
  middles_.resize(segments);
  for (std::vector<double>& middles : middles_) middles.clear();
  for (std::size_t s = 0; s < spheres; ++s) {
    const auto g = static_cast<std::size_t>(skeleton.point_segment[s]);
    const std::int64_t n = across_positions_.size(s);
    if (n < min_points_ || across_.col(static_cast<Eigen::Index>(g)).isZero()) continue;
    const Eigen::Vector3d across = across_.col(static_cast<Eigen::Index>(g));
    const auto first = across_positions_.group(s);
    const double lower = quantile(first, n, kExtentQuantile), upper = quantile(first, n, 1.0 - kExtentQuantile);
    // Both edges are the link's outline only where, just beyond them, the camera sees past the link.
    const Eigen::Vector3d centre = skeleton.points_camera.col(static_cast<Eigen::Index>(s));
    const double width = upper - lower, beyond = kBeyondEdge * width + kBeyondEdgeMinM;
    if (!outlineEdge(free_space, centre + lower * across, -across, beyond) ||
        !outlineEdge(free_space, centre + upper * across, across, beyond))
      continue;
    // An outline wider than the sphere's own by more than the noise margin holds something that joined
    // the link (a hand absorbed into its robot points): the centre does not follow it.
    if (updates_[s] > 0 && width > widths_[s] + free_space.noise->margin(static_cast<float>(centre.z()))) continue;
    widths_[s] = updates_[s] == 0 ? width : k_fr_ * widths_[s] + (1.0 - k_fr_) * width;
    ++updates_[s];
    middles_[g].push_back(0.5 * (lower + upper));
  }
  // Eq. 10's filter on each segment's offset, by the median of its spheres' silhouette middles.
  for (std::size_t g = 0; g < segments; ++g) {
    std::vector<double>& middles = middles_[g];
    if (middles.empty()) continue;
    const auto median = middles.begin() + static_cast<std::ptrdiff_t>(middles.size() / 2);
    std::nth_element(middles.begin(), median, middles.end());
    Eigen::Vector3d offset = offsets_.col(static_cast<Eigen::Index>(g)) +
                             (1.0 - k_fr_) * *median * across_.col(static_cast<Eigen::Index>(g));
    const double length = offset.norm();
    if (length > max_offset_m_) offset *= max_offset_m_ / length;
    offsets_.col(static_cast<Eigen::Index>(g)) = offset;
  }
}

}  // namespace baxter_guard
