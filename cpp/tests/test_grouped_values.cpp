#include "baxter_guard/perception/grouped_values.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

using namespace baxter_guard;

namespace {

// The values of group g, sorted (the order within a group is the order they were added).
std::vector<float> groupValues(GroupedValues& grouped, std::size_t g) {
  std::vector<float> values(grouped.group(g), grouped.group(g) + grouped.size(g));
  std::sort(values.begin(), values.end());
  return values;
}

void group(GroupedValues& grouped, std::size_t groups, const std::vector<std::size_t>& keys,
           const std::vector<float>& values) {
  grouped.start(groups);
  for (std::size_t key : keys) grouped.count(key);
  grouped.layout();
  for (std::size_t i = 0; i < keys.size(); ++i) grouped.add(keys[i], values[i]);
}

}  // namespace

TEST(GroupedValues, EachGroupHoldsExactlyItsValuesInTheirOrder) {
  GroupedValues grouped;
  group(grouped, 4, {2, 0, 2, 3, 2, 0}, {1.f, 2.f, 3.f, 4.f, 5.f, 6.f});
  EXPECT_EQ(grouped.sizes(), (std::vector<std::int64_t>{2, 0, 3, 1}));
  EXPECT_EQ(std::vector<float>(grouped.group(0), grouped.group(0) + 2), (std::vector<float>{2.f, 6.f}));
  EXPECT_EQ(std::vector<float>(grouped.group(2), grouped.group(2) + 3), (std::vector<float>{1.f, 3.f, 5.f}));
  EXPECT_EQ(groupValues(grouped, 3), (std::vector<float>{4.f}));
  EXPECT_EQ(grouped.size(1), 0);
}

TEST(GroupedValues, ANewGroupingForgetsTheLastOne) {
  GroupedValues grouped;
  group(grouped, 3, {0, 1, 2, 2}, {1.f, 2.f, 3.f, 4.f});
  group(grouped, 2, {1, 1}, {7.f, 8.f});  // fewer groups and values: nothing of the first is left
  EXPECT_EQ(grouped.sizes(), (std::vector<std::int64_t>{0, 2}));
  EXPECT_EQ(groupValues(grouped, 1), (std::vector<float>{7.f, 8.f}));
  grouped.clear();
  EXPECT_TRUE(grouped.sizes().empty());
}
