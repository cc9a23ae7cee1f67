#pragma once
// "Latest frame wins" hand-over of depth frames from a producer thread to one consumer.
//
// Bounded by construction: one slot the producer fills, one slot holding the newest unread frame.
// A push that replaces an unread frame counts it as dropped. Buffers are swapped, never
// reallocated, so once the frame size is fixed no push or wait allocates.

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <utility>
#include <vector>

namespace baxter_guard::io {

/// One depth image: row-major uint16 millimetres (0 = no reading), host time, sequence number.
struct DepthFrame {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> depth_mm;
  double t_s = 0.0;       ///< seconds (the source defines the clock)
  std::uint64_t seq = 0;  ///< 1 for the first frame pushed, +1 per push
};

class LatestFrame {
 public:
  /// Publishes a width×height frame written in place by `fill(std::uint16_t* depth_mm)`.
  template <typename Fill>
  void pushWith(int width, int height, double t_s, Fill&& fill) {
    const std::lock_guard<std::mutex> producer(producer_mutex_);
    filling_.width = width;
    filling_.height = height;
    filling_.depth_mm.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
    filling_.t_s = t_s;
    fill(filling_.depth_mm.data());
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      filling_.seq = ++received_;
      if (unread_) ++dropped_;
      std::swap(filling_, ready_);
      unread_ = true;
    }
    ready_cv_.notify_one();
  }

  /// Publishes a copy of a contiguous width×height frame of millimetres.
  void push(const std::uint16_t* depth_mm, int width, int height, double t_s) {
    pushWith(width, height, t_s, [&](std::uint16_t* out) {
      std::copy(depth_mm, depth_mm + static_cast<std::size_t>(width) * static_cast<std::size_t>(height), out);
    });
  }

  /// Swaps the newest unread frame into `out`; false if none arrives within `timeout`.
  bool wait(DepthFrame& out, std::chrono::duration<double> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!ready_cv_.wait_for(lock, timeout, [this] { return unread_; })) return false;
    std::swap(out, ready_);
    unread_ = false;
    return true;
  }

  /// Frames pushed so far.
  std::uint64_t received() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }

  /// Frames replaced before anyone read them.
  std::uint64_t dropped() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }

 private:
  std::mutex producer_mutex_;  // serialises producers (e.g. an old and a new grabber thread)
  mutable std::mutex mutex_;
  std::condition_variable ready_cv_;
  DepthFrame filling_;
  DepthFrame ready_;
  bool unread_ = false;
  std::uint64_t received_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace baxter_guard::io
