#pragma once
// Exact point-to-segment distance, the building block of eq. 6 and eq. 12.

#include <algorithm>

namespace baxter_guard {

/// A skeleton segment in single precision with its precomputed direction, for the hot loops.
struct SegmentF {
  float ax, ay, az;   // start X_i
  float dx, dy, dz;   // X_{i+1} - X_i
  float inv_length2;  // 1 / |X_{i+1} - X_i|^2, 0 for a degenerate segment
};

/// Parameter of the point of the segment's line nearest p (unclamped: <0 before a, >1 beyond b).
inline float segmentParameter(const SegmentF& s, float px, float py, float pz) {
  return ((px - s.ax) * s.dx + (py - s.ay) * s.dy + (pz - s.az) * s.dz) * s.inv_length2;
}

/// Squared distance from p to the segment, given its unclamped parameter t.
inline float segmentDistance2(const SegmentF& s, float px, float py, float pz, float t) {
  const float c = std::clamp(t, 0.0f, 1.0f);
  const float ex = px - (s.ax + c * s.dx), ey = py - (s.ay + c * s.dy), ez = pz - (s.az + c * s.dz);
  return ex * ex + ey * ey + ez * ez;
}

/// Squared distance from p to the segment.
inline float segmentDistance2(const SegmentF& s, float px, float py, float pz) {
  return segmentDistance2(s, px, py, pz, segmentParameter(s, px, py, pz));
}

}  // namespace baxter_guard
