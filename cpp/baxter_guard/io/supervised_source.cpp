#include "baxter_guard/io/supervised_source.hpp"

#include <algorithm>
#include <sstream>

namespace baxter_guard::io {
namespace {

using SteadyClock = std::chrono::steady_clock;

/// `seconds` as "0.25 s".
std::string seconds(double s) {
  std::ostringstream out;
  out << s << " s";
  return out.str();
}

}  // namespace

const char* toString(SourceState state) {
  switch (state) {
    case SourceState::Stopped:
      return "stopped";
    case SourceState::Connecting:
      return "connecting";
    case SourceState::Streaming:
      return "streaming";
    case SourceState::Lost:
      return "lost";
  }
  return "unknown";
}

SupervisedSource::SupervisedSource(DeviceOpener open, SupervisorOptions options, StateCallback on_state)
    : open_(std::move(open)), options_(options), on_state_(std::move(on_state)) {
  const auto& o = options_;
  if (!(o.lost_after_s > 0 && o.poll_s > 0 && o.backoff_initial_s > 0 && o.backoff_max_s >= o.backoff_initial_s))
    throw std::invalid_argument(
        "SupervisorOptions: need lost_after_s > 0, poll_s > 0 and "
        "0 < backoff_initial_s <= backoff_max_s");
}

SupervisedSource::~SupervisedSource() { stop(); }

void SupervisedSource::start() {
  if (supervisor_.joinable()) return;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = false;
  }
  setState(SourceState::Connecting, "opening");
  try {
    device_ = open_(frames_);
  } catch (const DeviceError& e) {
    setState(SourceState::Stopped, e.what());
    throw;
  }
  supervisor_ = std::thread([this] { supervise(); });
}

void SupervisedSource::stop() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!supervisor_.joinable()) return;
    stopping_ = true;
  }
  stop_cv_.notify_all();
  supervisor_.join();
  device_.reset();
  setState(SourceState::Stopped, "stopped");
}

bool SupervisedSource::wait(DepthFrame& out, double timeout_s) {
  return frames_.wait(out, std::chrono::duration<double>(std::max(0.0, timeout_s)));
}

SourceStats SupervisedSource::stats() const {
  SourceStats s;
  s.received = frames_.received();
  s.dropped = frames_.dropped();
  const std::lock_guard<std::mutex> lock(mutex_);
  s.reconnects = reconnects_;
  return s;
}

SourceState SupervisedSource::state() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

void SupervisedSource::supervise() {
  double delay_s = options_.backoff_initial_s;
  std::uint64_t last_received = frames_.received();
  auto last_frame = SteadyClock::now();  // an opened device gets lost_after_s for its first frame
  while (true) {
    if (device_) {
      if (!sleepUnlessStopped(options_.poll_s)) return;
      const std::uint64_t received = frames_.received();
      if (received != last_received) {
        last_received = received;
        last_frame = SteadyClock::now();
        setState(SourceState::Streaming, "frames arriving");
        continue;
      }
      const double silent_s = std::chrono::duration<double>(SteadyClock::now() - last_frame).count();
      std::string reason;
      if (!device_->running())
        reason = "device stopped";
      else if (silent_s > options_.lost_after_s)
        reason = "no frame for " + seconds(silent_s);
      else
        continue;
      device_.reset();
      delay_s = options_.backoff_initial_s;
      setState(SourceState::Lost, reason + "; reconnecting in " + seconds(delay_s));
    } else {
      if (!sleepUnlessStopped(delay_s)) return;
      setState(SourceState::Connecting, "reopening");
      try {
        device_ = open_(frames_);
        last_frame = SteadyClock::now();
        const std::lock_guard<std::mutex> lock(mutex_);
        ++reconnects_;
      } catch (const std::exception& e) {  // DeviceError, or anything else the opener lets through
        delay_s = std::min(2.0 * delay_s, options_.backoff_max_s);
        setState(SourceState::Lost, std::string(e.what()) + "; retrying in " + seconds(delay_s));
      }
    }
  }
}

void SupervisedSource::setState(SourceState state, const std::string& reason) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (state_ == state) return;
    state_ = state;
  }
  if (on_state_) on_state_(state, reason);
}

bool SupervisedSource::sleepUnlessStopped(double seconds_to_sleep) {
  std::unique_lock<std::mutex> lock(mutex_);
  return !stop_cv_.wait_for(lock, std::chrono::duration<double>(seconds_to_sleep), [this] { return stopping_; });
}

}  // namespace baxter_guard::io
