// LatestFrame: latest wins, drops counted, timeouts, bounded memory under a fast producer.

#include "baxter_guard/io/latest_frame.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <thread>

using baxter_guard::io::DepthFrame;
using baxter_guard::io::LatestFrame;
using namespace std::chrono_literals;

namespace {

constexpr int kWidth = 64;
constexpr int kHeight = 48;

/// Pushes a frame whose every pixel equals `value`.
void pushConstant(LatestFrame& buffer, std::uint16_t value, double t_s) {
  buffer.pushWith(kWidth, kHeight, t_s, [&](std::uint16_t* d) { std::fill(d, d + kWidth * kHeight, value); });
}

}  // namespace

TEST(LatestFrame, DeliversAPushedFrame) {
  LatestFrame buffer;
  const std::vector<std::uint16_t> depth(kWidth * kHeight, 1234);
  buffer.push(depth.data(), kWidth, kHeight, 5.5);
  DepthFrame frame;
  ASSERT_TRUE(buffer.wait(frame, 0s));
  EXPECT_EQ(frame.width, kWidth);
  EXPECT_EQ(frame.height, kHeight);
  EXPECT_EQ(frame.depth_mm, depth);
  EXPECT_EQ(frame.t_s, 5.5);
  EXPECT_EQ(frame.seq, 1u);
  EXPECT_EQ(buffer.received(), 1u);
  EXPECT_EQ(buffer.dropped(), 0u);
}

TEST(LatestFrame, LatestWinsAndReplacedFramesAreDropped) {
  LatestFrame buffer;
  for (std::uint16_t i = 1; i <= 5; ++i) pushConstant(buffer, i, i);
  DepthFrame frame;
  ASSERT_TRUE(buffer.wait(frame, 0s));
  EXPECT_EQ(frame.seq, 5u);
  EXPECT_EQ(frame.depth_mm.front(), 5);
  EXPECT_EQ(buffer.received(), 5u);
  EXPECT_EQ(buffer.dropped(), 4u);
  EXPECT_FALSE(buffer.wait(frame, 0s)) << "a frame is delivered once";
  EXPECT_EQ(frame.seq, 5u) << "a failed wait leaves the caller's frame alone";
}

TEST(LatestFrame, WaitTimesOut) {
  LatestFrame buffer;
  DepthFrame frame;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(buffer.wait(frame, 50ms));
  EXPECT_GE(std::chrono::steady_clock::now() - start, 45ms);
}

TEST(LatestFrame, WaitWakesOnPush) {
  LatestFrame buffer;
  std::thread producer([&] {
    std::this_thread::sleep_for(20ms);
    pushConstant(buffer, 7, 1.0);
  });
  DepthFrame frame;
  EXPECT_TRUE(buffer.wait(frame, 5s));
  EXPECT_EQ(frame.seq, 1u);
  producer.join();
}

TEST(LatestFrame, FastProducerSlowConsumerStaysBoundedAndGetsTheNewest) {
  LatestFrame buffer;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint16_t i = 1; !done; ++i) pushConstant(buffer, i, 0.0);
  });
  DepthFrame frame;
  std::set<const std::uint16_t*> buffers_seen;
  std::uint64_t last_seq = 0;
  for (int n = 0; n < 200; ++n) {
    const std::uint64_t pushed_before = buffer.received();
    ASSERT_TRUE(buffer.wait(frame, 5s));
    EXPECT_GE(frame.seq, pushed_before) << "an older frame than the newest one at the call was delivered";
    EXPECT_GT(frame.seq, last_seq);
    last_seq = frame.seq;
    const std::uint16_t expected = static_cast<std::uint16_t>(frame.seq);
    EXPECT_EQ(std::count(frame.depth_mm.begin(), frame.depth_mm.end(), expected), kWidth * kHeight) << "torn frame";
    buffers_seen.insert(frame.depth_mm.data());
    std::this_thread::sleep_for(200us);
  }
  done = true;
  producer.join();
  EXPECT_LE(buffers_seen.size(), 3u) << "buffers are swapped, never reallocated";
  EXPECT_GT(buffer.dropped(), 0u);
  EXPECT_EQ(buffer.received() - buffer.dropped(), 200u + (buffer.wait(frame, 0s) ? 1u : 0u));
}
