#include "baxter_guard/io/kinect_raw.hpp"

#include <cmath>

namespace baxter_guard::io {

double KinectRawModel::depthM(std::uint16_t raw) {
  if (raw >= kNoReading) return 0.0;
  const double inverse_depth = kInverseDepthAtZero - kInverseDepthPerRaw * raw;
  if (inverse_depth <= 0.0) return 0.0;
  const double z = 1.0 / inverse_depth;
  return z * 1000.0 > kMaxDepthMm ? 0.0 : z;
}

const std::array<std::uint16_t, 2048>& KinectRawModel::depthMmTable() {
  static const std::array<std::uint16_t, 2048> table = [] {
    std::array<std::uint16_t, 2048> t{};
    for (std::size_t raw = 0; raw < t.size(); ++raw)
      t[raw] = static_cast<std::uint16_t>(std::lround(depthM(static_cast<std::uint16_t>(raw)) * 1000.0));
    return t;
  }();
  return table;
}

std::uint16_t KinectRawModel::rawFromDepthM(double z_m) {
  if (!(z_m > 0.0) || !std::isfinite(z_m) || z_m * 1000.0 > kMaxDepthMm) return kNoReading;
  // Round in raw (the sensor's lattice), then keep the value only if it is a valid reading.
  const double raw = std::round((kInverseDepthAtZero - 1.0 / z_m) / kInverseDepthPerRaw);
  if (raw < 0.0 || raw >= kNoReading) return kNoReading;
  const auto r = static_cast<std::uint16_t>(raw);
  return depthM(r) > 0.0 ? r : kNoReading;
}

}  // namespace baxter_guard::io
