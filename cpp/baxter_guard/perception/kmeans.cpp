#include "baxter_guard/perception/kmeans.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace baxter_guard {

namespace {

// Eq. 8's assignment: blocks of points against every mean in turn, the inner loop over the
// block's points in SIMD lanes on local copies that nothing else can alias. The first mean of
// equals wins, as in a scalar argmin. Compiled twice, for SSE2 and (inlined by `flatten`) for
// AVX2 where the CPU has it; the arithmetic is the same (no FMA), so both give the same labels.
inline void nearestMeansBlocks(const RoiPoints& p, const float* m, int k, std::int32_t* labels, float* distance2) {
  constexpr std::size_t kBlock = 256;
  alignas(64) float bx[kBlock], by[kBlock], bz[kBlock], best[kBlock];
  alignas(64) std::int32_t nearest[kBlock];
  const std::size_t n = p.size();
  for (std::size_t start = 0; start < n; start += kBlock) {
    const std::size_t count = std::min(kBlock, n - start);
    std::copy_n(p.x.data() + start, count, bx);
    std::copy_n(p.y.data() + start, count, by);
    std::copy_n(p.z.data() + start, count, bz);
    std::fill_n(best, count, std::numeric_limits<float>::infinity());
    std::fill_n(nearest, count, 0);
    for (int j = 0; j < k; ++j) {
      const float mx = m[3 * j], my = m[3 * j + 1], mz = m[3 * j + 2];
      for (std::size_t i = 0; i < count; ++i) {
        const float dx = bx[i] - mx, dy = by[i] - my, dz = bz[i] - mz;
        const float d2 = dx * dx + dy * dy + dz * dz;
        const float b = best[i];
        const std::int32_t nearer = -static_cast<std::int32_t>(d2 < b);  // all ones where mean j is nearer
        best[i] = d2 < b ? d2 : b;
        nearest[i] = (j & nearer) | (nearest[i] & ~nearer);  // a mask, not a branch: GCC vectorises it
      }
    }
    std::copy_n(best, count, distance2 + start);
    std::copy_n(nearest, count, labels + start);
  }
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
__attribute__((target("avx2"), flatten)) void nearestMeansAvx2(const RoiPoints& p, const float* m, int k,
                                                               std::int32_t* labels, float* distance2) {
  nearestMeansBlocks(p, m, k, labels, distance2);
}
#endif

void nearestMeans(const RoiPoints& p, const float* m, int k, std::int32_t* labels, float* distance2) {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return nearestMeansAvx2(p, m, k, labels, distance2);
#endif
  nearestMeansBlocks(p, m, k, labels, distance2);
}

}  // namespace

ContinuousKMeans::ContinuousKMeans(int clusters, int max_iterations, double tolerance_m, int seed_iterations)
    : k_(clusters),
      max_iterations_(max_iterations),
      seed_iterations_(seed_iterations > 0 ? seed_iterations : max_iterations),
      tolerance_m_(tolerance_m) {
  if (clusters < 1) throw std::invalid_argument("k-means needs at least one cluster, got " + std::to_string(clusters));
  if (max_iterations < 1) throw std::invalid_argument("k-means needs at least one iteration");
  means_.assign(3 * static_cast<std::size_t>(k_), 0.0f);
  sizes_.assign(static_cast<std::size_t>(k_), 0);
  sums_.assign(3 * static_cast<std::size_t>(k_), 0.0);
}

void ContinuousKMeans::seed(const RoiPoints& p) {
  // Deterministic farthest-point sampling (the paper seeds randomly on the first frame only).
  const std::size_t n = p.size();
  double c[3] = {0, 0, 0};
  for (std::size_t i = 0; i < n; ++i) c[0] += p.x[i], c[1] += p.y[i], c[2] += p.z[i];
  for (double& v : c) v /= static_cast<double>(n);
  std::size_t first = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = p.x[i] - c[0], dy = p.y[i] - c[1], dz = p.z[i] - c[2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 < best) best = d2, first = i;
  }
  std::vector<float>& nearest2 = distance2_;
  nearest2.assign(n, std::numeric_limits<float>::infinity());
  std::size_t chosen = first;
  for (int j = 0; j < k_; ++j) {
    if (static_cast<std::size_t>(j) >= n) chosen = first;  // fewer points than clusters
    means_[3 * j] = p.x[chosen], means_[3 * j + 1] = p.y[chosen], means_[3 * j + 2] = p.z[chosen];
    std::size_t farthest = 0;
    float farthest2 = -1.0f;
    for (std::size_t i = 0; i < n; ++i) {
      const float dx = p.x[i] - means_[3 * j], dy = p.y[i] - means_[3 * j + 1], dz = p.z[i] - means_[3 * j + 2];
      nearest2[i] = std::min(nearest2[i], dx * dx + dy * dy + dz * dz);
      if (nearest2[i] > farthest2) farthest2 = nearest2[i], farthest = i;
    }
    chosen = farthest;
  }
  seeded_ = true;
}

void ContinuousKMeans::assign(const RoiPoints& p, std::vector<std::int32_t>& labels) {
  const std::size_t n = p.size();
  labels.resize(n);
  distance2_.resize(n);
  nearestMeans(p, means_.data(), k_, labels.data(), distance2_.data());
  std::fill(sizes_.begin(), sizes_.end(), 0);
  for (std::size_t i = 0; i < n; ++i) ++sizes_[labels[i]];
}

void ContinuousKMeans::reseedEmpty(const RoiPoints& p, std::vector<std::int32_t>& labels) {
  for (int j = 0; j < k_; ++j) {
    if (sizes_[j] > 0) continue;
    // The point farthest from its own mean, among clusters that can spare one, starts cluster j.
    std::size_t farthest = 0;
    float farthest2 = -1.0f;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (sizes_[labels[i]] >= 2 && distance2_[i] > farthest2) farthest2 = distance2_[i], farthest = i;
    if (farthest2 < 0) return;  // fewer points than clusters: the rest stay empty
    --sizes_[labels[farthest]];
    labels[farthest] = j;
    sizes_[j] = 1;
    distance2_[farthest] = 0.0f;
    means_[3 * j] = p.x[farthest], means_[3 * j + 1] = p.y[farthest], means_[3 * j + 2] = p.z[farthest];
  }
}

double ContinuousKMeans::updateMeans(const RoiPoints& p, const std::vector<std::int32_t>& labels) {
  std::fill(sums_.begin(), sums_.end(), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    double* s = &sums_[3 * static_cast<std::size_t>(labels[i])];
    s[0] += p.x[i], s[1] += p.y[i], s[2] += p.z[i];
  }
  double max_shift2 = 0.0;
  for (int j = 0; j < k_; ++j) {
    if (sizes_[j] == 0) continue;
    double shift2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double mean = sums_[3 * j + a] / static_cast<double>(sizes_[j]);
      shift2 += (mean - means_[3 * j + a]) * (mean - means_[3 * j + a]);
      means_[3 * j + a] = static_cast<float>(mean);
    }
    max_shift2 = std::max(max_shift2, shift2);
  }
  return std::sqrt(max_shift2);
}

void ContinuousKMeans::cluster(const RoiPoints& points, std::vector<std::int32_t>& labels) {
  labels.clear();
  last_iterations_ = 0;
  if (points.size() == 0) {
    std::fill(sizes_.begin(), sizes_.end(), 0);
    return;
  }
  const bool seeding = !seeded_;
  if (seeding) seed(points);  // Remark 4: seeded once, inherited afterwards
  const int iterations = seeding ? seed_iterations_ : max_iterations_;
  for (int it = 0; it < iterations; ++it) {
    ++last_iterations_;
    assign(points, labels);  // eq. 8: nearest mean
    reseedEmpty(points, labels);
    if (updateMeans(points, labels) <= tolerance_m_) break;  // means = centroids of the sets S_i
  }
}

}  // namespace baxter_guard
