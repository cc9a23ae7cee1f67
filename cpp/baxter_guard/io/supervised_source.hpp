#pragma once
// A frame source that keeps its device open: a supervisor thread declares the device lost when no
// frame arrives for `lost_after_s` (or the device stops by itself) and reopens it with exponential
// backoff, reporting every state change through a callback. Frames reach the consumer through a
// LatestFrame buffer. The device itself is behind DeviceOpener (OpenNI2, or a fake in tests).

#include "baxter_guard/io/latest_frame.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace baxter_guard::io {

/// A device could not be opened; the message names it.
class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class SourceState { Stopped, Connecting, Streaming, Lost };

/// "stopped", "connecting", "streaming" or "lost".
const char* toString(SourceState state);

/// An open device pushing frames into the LatestFrame it was opened with, until destroyed.
class DeviceStream {
 public:
  virtual ~DeviceStream() = default;
  /// False once the device has stopped delivering by itself.
  virtual bool running() const = 0;
};

/// Opens the device streaming into `sink`; throws DeviceError if it cannot.
using DeviceOpener = std::function<std::unique_ptr<DeviceStream>(LatestFrame& sink)>;

struct SupervisorOptions {
  double lost_after_s = 2.0;       ///< no frame for this long = device lost
  double backoff_initial_s = 0.5;  ///< first reconnect delay, doubled after every failed attempt
  double backoff_max_s = 8.0;
  double poll_s = 0.05;  ///< how often the supervisor checks the device
};

struct SourceStats {
  std::uint64_t received = 0;    ///< frames delivered by the device
  std::uint64_t dropped = 0;     ///< frames replaced before wait() took them
  std::uint64_t reconnects = 0;  ///< successful reopenings after a loss
};

class SupervisedSource {
 public:
  /// Called on every state change with the new state and a human-readable reason, from the thread
  /// of start()/stop() or from the supervisor thread.
  using StateCallback = std::function<void(SourceState, const std::string&)>;

  /// Opens nothing yet; std::invalid_argument if the options are inconsistent.
  SupervisedSource(DeviceOpener open, SupervisorOptions options, StateCallback on_state);
  /// Stops the device and the supervisor.
  virtual ~SupervisedSource();
  SupervisedSource(const SupervisedSource&) = delete;
  SupervisedSource& operator=(const SupervisedSource&) = delete;

  /// Opens the device and starts supervising; rethrows the opener's DeviceError if it cannot.
  void start();
  /// Closes the device and stops the supervisor; idempotent.
  void stop();
  /// Swaps the newest unread frame into `out`; false if none arrives within `timeout_s`.
  bool wait(DepthFrame& out, double timeout_s);

  /// Frame and reconnect counters.
  SourceStats stats() const;
  /// Current connection state.
  SourceState state() const;

 private:
  void supervise();
  void setState(SourceState state, const std::string& reason);
  bool sleepUnlessStopped(double seconds_to_sleep);  // false if stop() was called meanwhile

  DeviceOpener open_;
  SupervisorOptions options_;
  StateCallback on_state_;
  LatestFrame frames_;
  std::unique_ptr<DeviceStream> device_;  // start/stop and the supervisor only, never concurrently

  mutable std::mutex mutex_;  // guards state_, reconnects_, stopping_
  std::condition_variable stop_cv_;
  SourceState state_ = SourceState::Stopped;
  std::uint64_t reconnects_ = 0;
  bool stopping_ = false;
  std::thread supervisor_;
};

}  // namespace baxter_guard::io
