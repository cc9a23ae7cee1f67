#pragma once
// Plain configuration of the per-frame pipeline; the Python layer fills it from GuardConfig.

namespace baxter_guard {

/// Depth camera model of eq. 1 and the valid depth range.
struct Intrinsics {
  int width = 640;
  int height = 480;
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
  double depth_unit_m = 0.001;
  double min_depth_m = 0.5, max_depth_m = 4.0;
};

/// Which self-identification runs: the paper's (eq. 9-12), the fixed-radius neighbourhood of its
/// ref. [15], or the guard method (the paper's stages measured point by point against the learned
/// sphere model, docs/pipeline.md).
enum class Method { Proposed = 0, Previous = 1, Guard = 2 };

/// Who implements the ROI and superpixel stages: our core, or the PCL-primitive baseline
/// (pcl::KdTreeFLANN radius search for eq. 6-7, pcl::Kmeans for eq. 8) that the benchmark compares against.
enum class Stages { Core = 0, PclPrimitives = 1 };

/// Parameters of every stage (docs/design.md); the defaults are the paper's.
struct PipelineConfig {
  Method method = Method::Proposed;
  Stages stages = Stages::Core;
  double roi_radius_m = 0.4;  // r_ROI (eq. 7)
  int superpixels = 30;       // k_s (eq. 8)
  int kmeans_max_iterations = 10;
  int kmeans_seed_iterations = 100;  // guard method: the first frame's k-means runs to convergence, at most this
  double kmeans_tolerance_m = 1e-4;
  double robot_threshold_m = 0.12;  // d_TH (eq. 9), by Remark 5's rule on Baxter seen from the front, side and behind
  double sphere_filter = 0.9;       // k_fr (eq. 10)
  int sphere_min_points = 20;       // T_k
  double sphere_initial_radius_m = 0.0;
  double sphere_radius_quantile = 0.75;  // r_k: this quantile of |p - x_k| (1 = the paper's max)
  double object_radius_m = 0.3;          // d_pd (eq. 11)
  double obstacle_radius_m = 0.3;        // d_obs (eq. 12)
  double collision_filter = 0.7;         // k_fo (eq. 13)
  double previous_radius_m = 0.165;      // ref. [15]: ROI points this near the skeleton are robot

  // The guard method: each rule can be switched off on its own (the evaluation's ablation rows).
  bool surface_obstacles = true;      // obstacles by their nearest points to the sphere surfaces (eq. 13's measure)
  bool refine_robot = true;           // robot superpixel points outside the learned envelope are released
  bool release_outside_union = true;  // ... only when outside every learned sphere's envelope, not just the nearest's
  bool release_unlearned = true;      // ... by the model's largest learned envelope while its sphere is not learned
  bool link_envelope_bound = true;    // ... a movable link's sphere by the links' largest envelope (not the body's)
  bool occlusion_prior = true;        // spheres never seen take their segment's radius
  bool directional_radii = true;      // r*_k and R*_k per direction bin in the link frame
  bool conservative_distance = true;  // report the nearer of the raw and the filtered pair (eq. 13)
  bool contact_object = true;         // the object to operate must touch the gripper (eq. 11)
  bool object_beyond_tool = true;     // robot points beyond the end-effector along its approach axis are the object
  bool carve_free_space = true;       // spheres carved where the camera sees through them (eq. 13)
  bool smooth_obstacle_depth = true;  // obstacle points' depth averaged over their neighbours within the noise margin
  bool seed_spheres = true;           // a sphere's first update sets its radius (no filtering from 0)
  bool learn_centres = true;          // a movable link's spheres move across it to the middle of its outline
  double sphere_max_offset_m = 0.1;   // ... by at most this
  double envelope_quantile = 1.0;     // R_k: this quantile of |p - x_k| bounds the robot's points
  double envelope_motion_m = 0.01;    // a learned R*_k is updated only once its centre moved this far (0: always)
  double jump_reset_m = 0.1;          // the collision filter restarts when p_co jumps farther (eq. 13)
  int sphere_learned_updates = 10;    // a sphere's envelope is trusted after this many updates
  int obstacle_min_points = 5;        // an obstacle superpixel has at least this many points within d_obs
  double object_contact_m = 0.06;     // the object's nearest point is this near the end-effector
  // Axial noise of the depth sensor, sigma_z(z) = a + b (z - 0.4)^2 (Kinect v1, Nguyen et al. 2012),
  // and the margin of k sigma_z (at least margin_min_m) a robot point may lie outside its envelope.
  double noise_sigma_a_m = 0.0012;
  double noise_sigma_b_per_m = 0.0019;
  double margin_sigmas = 3.0;
  double margin_min_m = 0.01;
};

/// Throws std::invalid_argument naming the first value that is not finite or outside its bounds
/// (limits.hpp; docs/configuration.md gives the same bounds for the Python configuration).
void validate(const PipelineConfig& config);
/// Throws std::invalid_argument naming the first value that is not finite or outside its bounds (limits.hpp).
void validate(const Intrinsics& intrinsics);

}  // namespace baxter_guard
