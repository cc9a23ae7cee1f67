#include "baxter_guard/perception/config.hpp"

#include "baxter_guard/perception/limits.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

namespace baxter_guard {
namespace {

/// The shortest text that reads back as `value` (1e-07, 2.0000000000000004, nan, inf); whole numbers in
/// full (100000, not 1e+05).
std::string text(double value) {
  char buffer[64];
  const bool whole = std::isfinite(value) && std::abs(value) < 1e15 && value == std::trunc(value);
  const std::to_chars_result r = whole ? std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed)
                                       : std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, r.ptr);
}

void require(bool ok, const std::string& name, double value, const std::string& rule) {
  if (!ok || std::isnan(value)) throw std::invalid_argument(name + " = " + text(value) + ": must be " + rule);
}

/// `value` in the interval `lower_bracket lower, upper upper_bracket`: '(' and ')' exclude the bound,
/// '[' and ']' include it. NaN and infinities are outside every interval of finite bounds.
void requireIn(const char* name, double value, char lower_bracket, double lower, double upper, char upper_bracket) {
  const bool above = lower_bracket == '(' ? value > lower : value >= lower;
  const bool below = upper_bracket == ')' ? value < upper : value <= upper;
  require(above && below, name, value,
          std::string("in ") + lower_bracket + text(lower) + ", " + text(upper) + upper_bracket);
}

}  // namespace

void validate(const PipelineConfig& c) {
  using namespace limits;
  const int method = static_cast<int>(c.method), stages = static_cast<int>(c.stages);
  require(method >= 0 && method <= 2, "method", method, "0 (proposed), 1 (previous) or 2 (guard)");
  require(stages == 0 || stages == 1, "stages", stages, "0 (core) or 1 (pcl primitives)");
  requireIn("roi_radius_m", c.roi_radius_m, '(', 0, kMaxRadiusM, ']');
  requireIn("superpixels", c.superpixels, '[', 1, kMaxSuperpixels, ']');
  requireIn("kmeans_max_iterations", c.kmeans_max_iterations, '[', 1, kMaxKmeansIterations, ']');
  requireIn("kmeans_seed_iterations", c.kmeans_seed_iterations, '[', 1, kMaxKmeansIterations, ']');
  // Each iteration measures every ROI point against every superpixel (docs/configuration.md).
  const double work = static_cast<double>(c.superpixels) * c.kmeans_max_iterations;
  require(work <= kMaxKmeansWork, "superpixels x kmeans_max_iterations", work,
          "at most " + text(kMaxKmeansWork) + " (" + std::to_string(c.superpixels) + " x " +
              std::to_string(c.kmeans_max_iterations) + ")");
  requireIn("kmeans_tolerance_m", c.kmeans_tolerance_m, '[', 0, kMaxKmeansToleranceM, ']');
  requireIn("robot_threshold_m", c.robot_threshold_m, '(', 0, kMaxRobotDistanceM, ']');
  requireIn("sphere_filter", c.sphere_filter, '[', 0, 1, ')');
  requireIn("sphere_min_points", c.sphere_min_points, '[', 1, kMaxPoints, ']');
  requireIn("sphere_initial_radius_m", c.sphere_initial_radius_m, '[', 0, kMaxRobotDistanceM, ']');
  requireIn("sphere_radius_quantile", c.sphere_radius_quantile, '(', 0, 1, ']');
  requireIn("object_radius_m", c.object_radius_m, '(', 0, kMaxRadiusM, ']');
  requireIn("obstacle_radius_m", c.obstacle_radius_m, '(', 0, kMaxRadiusM, ']');
  requireIn("collision_filter", c.collision_filter, '[', 0, 1, ')');
  requireIn("previous_radius_m", c.previous_radius_m, '(', 0, kMaxRobotDistanceM, ']');
  requireIn("sphere_max_offset_m", c.sphere_max_offset_m, '[', 0, kMaxRobotDistanceM, ']');
  requireIn("envelope_motion_m", c.envelope_motion_m, '[', 0, kMaxRobotDistanceM, ']');
  requireIn("envelope_quantile", c.envelope_quantile, '(', 0, 1, ']');
  requireIn("jump_reset_m", c.jump_reset_m, '(', 0, kMaxRadiusM, ']');
  requireIn("sphere_learned_updates", c.sphere_learned_updates, '[', 0, kMaxLearnedUpdates, ']');
  requireIn("obstacle_min_points", c.obstacle_min_points, '[', 1, kMaxPoints, ']');
  requireIn("object_contact_m", c.object_contact_m, '(', 0, kMaxRobotDistanceM, ']');
  requireIn("noise_sigma_a_m", c.noise_sigma_a_m, '[', 0, kMaxNoiseSigmaAM, ']');
  requireIn("noise_sigma_b_per_m", c.noise_sigma_b_per_m, '[', 0, kMaxNoiseSigmaBPerM, ']');
  requireIn("margin_sigmas", c.margin_sigmas, '[', 0, kMaxMarginSigmas, ']');
  requireIn("margin_min_m", c.margin_min_m, '[', 0, kMaxMarginMinM, ']');
}

void validate(const Intrinsics& i) {
  using namespace limits;
  requireIn("width", i.width, '(', 0, kMaxImagePx, ']');
  requireIn("height", i.height, '(', 0, kMaxImagePx, ']');
  requireIn("fx", i.fx, '(', 0, kMaxFocalPx, ']');
  requireIn("fy", i.fy, '(', 0, kMaxFocalPx, ']');
  requireIn("cx", i.cx, '[', 0, kMaxImagePx, ']');
  requireIn("cy", i.cy, '[', 0, kMaxImagePx, ']');
  requireIn("depth_unit_m", i.depth_unit_m, '(', 0, kMaxDepthUnitM, ']');
  requireIn("min_depth_m", i.min_depth_m, '[', 0, kMaxDepthM, ']');
  requireIn("max_depth_m", i.max_depth_m, '(', 0, kMaxDepthM, ']');
  require(i.max_depth_m > i.min_depth_m, "max_depth_m", i.max_depth_m, "> min_depth_m (" + text(i.min_depth_m) + ")");
}

}  // namespace baxter_guard
