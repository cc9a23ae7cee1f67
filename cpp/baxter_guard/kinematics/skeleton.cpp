#include "baxter_guard/kinematics/skeleton.hpp"

#include <cmath>
#include <stdexcept>

namespace baxter_guard {

SkeletonModel::SkeletonModel(const RobotModel& robot, SkeletonDefinition definition, double spacing_m)
    : definition_(std::move(definition)), spacing_m_(spacing_m), frame_count_(robot.frameNames().size()) {
  if (!(spacing_m > 0.0) || !std::isfinite(spacing_m))
    throw std::invalid_argument("skeleton spacing must be a positive number of metres, got " +
                                std::to_string(spacing_m));
  auto resolve = [&robot](const SkeletonPoint& p, const std::string& where) {
    if (!p.offset.allFinite()) throw std::invalid_argument(where + ": offset is not finite");
    try {
      return ResolvedPoint{robot.frameIndex(p.frame), p.offset};
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + ": " + e.what());
    }
  };
  for (const SkeletonChain& chain : definition_.chains) {
    const std::string where = "skeleton chain '" + chain.name + "'";
    const int n_segments = static_cast<int>(chain.points.size()) - 1;
    if (n_segments < 1) throw std::invalid_argument(where + " needs at least two points");
    if (chain.first_movable_segment < -1 || chain.first_movable_segment >= n_segments)
      throw std::invalid_argument(where + ": first_movable_segment " + std::to_string(chain.first_movable_segment) +
                                  " is outside [-1, " + std::to_string(n_segments - 1) + "]");
    if (chain.first_movable_segment >= 0 && chain.arm == Arm::Body)
      throw std::invalid_argument(where + ": a body chain cannot have movable segments");
    for (int s = 0; s < n_segments; ++s) {
      const SkeletonPoint& a = chain.points[s];
      const SkeletonPoint& b = chain.points[s + 1];
      ResolvedSegment segment{resolve(a, where), resolve(b, where), chain.arm,
                              chain.first_movable_segment >= 0 && s >= chain.first_movable_segment,
                              s == n_segments - 1};
      segments_.push_back(segment);
      segment_names_.push_back(chain.name + ": " + a.frame + " -> " + b.frame);
    }
  }
  if (segments_.empty()) throw std::invalid_argument("skeleton has no chains");
  end_effectors_[0] = resolve(definition_.end_effectors[0], "left end-effector");
  end_effectors_[1] = resolve(definition_.end_effectors[1], "right end-effector");
  for (int arm = 0; arm < 2; ++arm) {
    const Eigen::Vector3d& a = definition_.end_effector_approach[static_cast<std::size_t>(arm)];
    if (!a.allFinite())
      throw std::invalid_argument(std::string(arm == 0 ? "left" : "right") +
                                  " end-effector approach axis is not finite");
    approach_[static_cast<std::size_t>(arm)] = a.norm() > 0 ? Eigen::Vector3d(a.normalized()) : Eigen::Vector3d::Zero();
  }
}

Eigen::Vector3d SkeletonModel::place(const ResolvedPoint& p, const std::vector<Eigen::Isometry3d>& T_base_frame,
                                     const Eigen::Isometry3d& T_camera_base) {
  // Eq. 3: X' = T X, with X the point in the robot base frame.
  return T_camera_base * (T_base_frame[p.frame] * p.offset);
}

void SkeletonModel::compute(const std::vector<Eigen::Isometry3d>& T_base_frame, const Eigen::Isometry3d& T_camera_base,
                            Skeleton& out) const {
  if (T_base_frame.size() != frame_count_)
    throw std::invalid_argument("skeleton: expected " + std::to_string(frame_count_) + " frame poses, got " +
                                std::to_string(T_base_frame.size()));
  const Eigen::Index n_segments = static_cast<Eigen::Index>(segments_.size());
  out.segment_start_camera.resize(3, n_segments);
  out.segment_end_camera.resize(3, n_segments);
  out.segment_rotation_camera.resize(segments_.size());
  out.segment_arm.resize(segments_.size());
  out.segment_movable.resize(segments_.size());
  out.segment_first_point.resize(segments_.size());
  out.segment_divisions.resize(segments_.size());
  out.segment_closes_chain.resize(segments_.size());

  std::vector<int> divisions(segments_.size());
  Eigen::Index n_points = 0;
  for (Eigen::Index s = 0; s < n_segments; ++s) {
    const ResolvedSegment& segment = segments_[s];
    out.segment_start_camera.col(s) = place(segment.start, T_base_frame, T_camera_base);
    out.segment_end_camera.col(s) = place(segment.end, T_base_frame, T_camera_base);
    out.segment_rotation_camera[static_cast<std::size_t>(s)] =
        T_camera_base.linear() * T_base_frame[static_cast<std::size_t>(segment.start.frame)].linear();
    out.segment_arm[s] = static_cast<std::int8_t>(segment.arm);
    out.segment_movable[s] = segment.movable ? 1 : 0;
    const double length = (out.segment_end_camera.col(s) - out.segment_start_camera.col(s)).norm();
    divisions[s] = std::max(1, static_cast<int>(std::ceil(length / spacing_m_ - 1e-9)));
    n_points += divisions[s] + (segment.closes_chain ? 1 : 0);
  }

  out.points_camera.resize(3, n_points);
  out.point_segment.resize(static_cast<std::size_t>(n_points));
  Eigen::Index k = 0;
  for (Eigen::Index s = 0; s < n_segments; ++s) {
    const Eigen::Vector3d a = out.segment_start_camera.col(s);
    const Eigen::Vector3d ab = out.segment_end_camera.col(s) - a;
    const int m = divisions[s];
    const int last = segments_[s].closes_chain ? m : m - 1;
    out.segment_first_point[s] = static_cast<std::int32_t>(k);
    out.segment_divisions[s] = m;
    out.segment_closes_chain[s] = segments_[s].closes_chain ? 1 : 0;
    for (int j = 0; j <= last; ++j, ++k) {
      // Eq. 5: x_k = X_i + (j / m) (X_{i+1} - X_i), k = i m + j.
      out.points_camera.col(k) = a + (static_cast<double>(j) / m) * ab;
      out.point_segment[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(s);
    }
  }

  for (int arm = 0; arm < 2; ++arm) {
    out.end_effectors_camera.col(arm) = place(end_effectors_[arm], T_base_frame, T_camera_base);
    const Eigen::Isometry3d& T_base_ee = T_base_frame[static_cast<std::size_t>(end_effectors_[arm].frame)];
    out.end_effector_axes_camera.col(arm) = T_camera_base.linear() * T_base_ee.linear() * approach_[arm];
  }
}

}  // namespace baxter_guard
