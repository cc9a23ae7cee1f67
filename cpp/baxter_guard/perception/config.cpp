#include "baxter_guard/perception/config.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace baxter_guard {
namespace {

void require(bool ok, const std::string& name, double value, const char* rule) {
  if (!ok || std::isnan(value)) throw std::invalid_argument(name + " = " + std::to_string(value) + ": must be " + rule);
}

}  // namespace

void validate(const PipelineConfig& c) {
  require(c.roi_radius_m > 0, "roi_radius_m", c.roi_radius_m, "> 0");
  require(c.superpixels >= 1, "superpixels", c.superpixels, ">= 1");
  require(c.kmeans_max_iterations >= 1, "kmeans_max_iterations", c.kmeans_max_iterations, ">= 1");
  require(c.kmeans_seed_iterations >= 1, "kmeans_seed_iterations", c.kmeans_seed_iterations, ">= 1");
  require(c.kmeans_tolerance_m >= 0, "kmeans_tolerance_m", c.kmeans_tolerance_m, ">= 0");
  require(c.robot_threshold_m > 0, "robot_threshold_m", c.robot_threshold_m, "> 0");
  require(c.sphere_filter >= 0 && c.sphere_filter < 1, "sphere_filter", c.sphere_filter, "in [0, 1)");
  require(c.sphere_min_points >= 1, "sphere_min_points", c.sphere_min_points, ">= 1");
  require(c.sphere_initial_radius_m >= 0, "sphere_initial_radius_m", c.sphere_initial_radius_m, ">= 0");
  require(c.sphere_radius_quantile > 0 && c.sphere_radius_quantile <= 1, "sphere_radius_quantile",
          c.sphere_radius_quantile, "in (0, 1]");
  require(c.object_radius_m > 0, "object_radius_m", c.object_radius_m, "> 0");
  require(c.obstacle_radius_m > 0, "obstacle_radius_m", c.obstacle_radius_m, "> 0");
  require(c.collision_filter >= 0 && c.collision_filter < 1, "collision_filter", c.collision_filter, "in [0, 1)");
  require(c.previous_radius_m > 0, "previous_radius_m", c.previous_radius_m, "> 0");
  require(c.envelope_quantile > 0 && c.envelope_quantile <= 1, "envelope_quantile", c.envelope_quantile, "in (0, 1]");
  require(c.jump_reset_m > 0, "jump_reset_m", c.jump_reset_m, "> 0");
  require(c.sphere_learned_updates >= 0, "sphere_learned_updates", c.sphere_learned_updates, ">= 0");
  require(c.obstacle_min_points >= 1, "obstacle_min_points", c.obstacle_min_points, ">= 1");
  require(c.object_contact_m > 0, "object_contact_m", c.object_contact_m, "> 0");
  require(c.noise_sigma_a_m >= 0, "noise_sigma_a_m", c.noise_sigma_a_m, ">= 0");
  require(c.noise_sigma_b_per_m >= 0, "noise_sigma_b_per_m", c.noise_sigma_b_per_m, ">= 0");
  require(c.margin_sigmas >= 0, "margin_sigmas", c.margin_sigmas, ">= 0");
  require(c.margin_min_m >= 0, "margin_min_m", c.margin_min_m, ">= 0");
}

void validate(const Intrinsics& i) {
  require(i.width > 0, "width", i.width, "> 0");
  require(i.height > 0, "height", i.height, "> 0");
  require(i.fx > 0, "fx", i.fx, "> 0");
  require(i.fy > 0, "fy", i.fy, "> 0");
  require(std::isfinite(i.cx), "cx", i.cx, "finite");
  require(std::isfinite(i.cy), "cy", i.cy, "finite");
  require(i.depth_unit_m > 0, "depth_unit_m", i.depth_unit_m, "> 0");
  require(i.min_depth_m >= 0, "min_depth_m", i.min_depth_m, ">= 0");
  require(i.max_depth_m > i.min_depth_m, "max_depth_m", i.max_depth_m, "> min_depth_m");
}

}  // namespace baxter_guard
