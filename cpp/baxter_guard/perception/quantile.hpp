#pragma once
// The quantile rule of the sphere model's radii (eq. 10 with a quantile in place of the max).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace baxter_guard {

/// The ceil(q n)-th smallest of the n values at `first` (reorders them); q = 1 is the maximum.
inline float quantile(std::vector<float>::iterator first, std::int64_t n, double q) {
  const auto rank = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(q * static_cast<double>(n))), 1, n);
  std::nth_element(first, first + (rank - 1), first + n);
  return first[rank - 1];
}

}  // namespace baxter_guard
