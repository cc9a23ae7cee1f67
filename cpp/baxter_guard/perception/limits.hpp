#pragma once
// The bounds of the configuration values the core takes (docs/configuration.md): the one definition of
// these numbers. validate() in config.cpp checks PipelineConfig and Intrinsics against them; the bindings
// export each as an attribute of baxter_guard._core under the name in its comment, from which
// python/baxter_guard/config.py takes its named constants. Ranges of fractions ([0, 1), (0, 1]) are
// written where they are checked.

namespace baxter_guard::limits {

/// MAX_IMAGE_PX: image width and height, and the principal point, pixels.
inline constexpr int kMaxImagePx = 8192;
/// MAX_FOCAL_PX: focal lengths, pixels (a 4.7° field of view across 8192 pixels).
inline constexpr double kMaxFocalPx = 100'000.0;
/// MAX_DEPTH_UNIT_M: metres per depth-image unit.
inline constexpr double kMaxDepthUnitM = 1.0;
/// MAX_DEPTH_M: the depth range (the Kinect v1 reads to about 10 m).
inline constexpr double kMaxDepthM = 10.0;
/// MAX_RADIUS_M: radii and distances around the arms (Baxter's arm reaches 1.2 m).
inline constexpr double kMaxRadiusM = 2.0;
/// MAX_ROBOT_DISTANCE_M: d_TH, the previous method's radius, the object's contact distance and a sphere's
/// initial radius.
inline constexpr double kMaxRobotDistanceM = 1.0;
/// MAX_SUPERPIXELS: k_s.
inline constexpr int kMaxSuperpixels = 1000;
/// MAX_KMEANS_ITERATIONS: k-means iterations per frame, and on the frame that seeds the means.
inline constexpr int kMaxKmeansIterations = 100;
/// MAX_KMEANS_WORK: superpixels x k-means iterations per frame (a frame's k-means measures ROI points x this
/// distances).
inline constexpr int kMaxKmeansWork = 1000;
/// MAX_KMEANS_TOLERANCE_M: k-means stops when no mean moves more than its tolerance.
inline constexpr double kMaxKmeansToleranceM = 0.1;
/// MAX_POINTS: point counts a rule asks for (a 640x480 frame has 307,200 pixels).
inline constexpr int kMaxPoints = 100'000;
/// MAX_LEARNED_UPDATES: updates after which a sphere's envelope is trusted.
inline constexpr int kMaxLearnedUpdates = 10'000;
/// MAX_NOISE_SIGMA_A_M, MAX_NOISE_SIGMA_B_PER_M: a (metres) and b (1/metre) of sigma_z(z) = a + b (z - 0.4)^2.
inline constexpr double kMaxNoiseSigmaAM = 0.1;
inline constexpr double kMaxNoiseSigmaBPerM = 0.1;
/// MAX_MARGIN_SIGMAS, MAX_MARGIN_MIN_M: the noise margin in sigma_z, and its minimum in metres.
inline constexpr double kMaxMarginSigmas = 10.0;
inline constexpr double kMaxMarginMinM = 0.2;

}  // namespace baxter_guard::limits
