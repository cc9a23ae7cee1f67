#pragma once
// Values grouped by an integer key in O(n + groups): a counting sort whose buffers live as long as
// their owner, so a per-frame grouping allocates nothing once the sizes have settled. The sphere
// model's radii (eq. 10), the directional radii and the sphere centres group their points' values
// by sphere (or by sphere and direction) this way before taking quantiles of each group.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace baxter_guard {

/// Two passes over the same items: start(groups), count(g) for each item, layout(), then add(g, v)
/// for each item again; each group's values then lie at group(g) .. group(g) + size(g).
class GroupedValues {
 public:
  /// Begins a grouping into `groups` empty groups.
  void start(std::size_t groups) { sizes_.assign(groups, 0); }
  void count(std::size_t group) { ++sizes_[group]; }
  /// Places the groups one after another, by the counts; after this, add() each counted value.
  void layout() {
    const std::size_t groups = sizes_.size();
    first_.assign(groups + 1, 0);
    for (std::size_t g = 0; g < groups; ++g) first_[g + 1] = first_[g] + sizes_[g];
    fill_.assign(first_.begin(), first_.end() - 1);
    values_.resize(static_cast<std::size_t>(first_[groups]));
  }
  void add(std::size_t group, float value) { values_[static_cast<std::size_t>(fill_[group]++)] = value; }
  /// Forgets the grouping: no groups until the next start().
  void clear() { sizes_.clear(), first_.clear(), fill_.clear(), values_.clear(); }

  /// The number of values counted into each group.
  const std::vector<std::int64_t>& sizes() const { return sizes_; }
  std::int64_t size(std::size_t group) const { return sizes_[group]; }
  /// The first of group g's values (reorderable in place, e.g. by quantile()).
  std::vector<float>::iterator group(std::size_t g) { return values_.begin() + first_[g]; }

 private:
  std::vector<std::int64_t> sizes_, first_, fill_;
  std::vector<float> values_;
};

}  // namespace baxter_guard
