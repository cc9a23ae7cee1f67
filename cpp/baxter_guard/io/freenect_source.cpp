#include "baxter_guard/io/freenect_source.hpp"

#include "baxter_guard/io/kinect_raw.hpp"

#include <libfreenect.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

namespace baxter_guard::io {
namespace {

constexpr int kWidth = 640;  // FREENECT_RESOLUTION_MEDIUM, the only depth resolution of a Kinect v1
constexpr int kHeight = 480;

/// libfreenect's latest error-level log message (its log callback has no user pointer).
std::mutex log_mutex;
std::string last_log;

void rememberLog(freenect_context*, freenect_loglevel, const char* message) {
  const std::lock_guard<std::mutex> lock(log_mutex);
  last_log = message ? message : "";
  while (!last_log.empty() && (last_log.back() == '\n' || last_log.back() == ' ')) last_log.pop_back();
}

std::string takeLastLog() {
  const std::lock_guard<std::mutex> lock(log_mutex);
  std::string message;
  std::swap(message, last_log);
  return message;
}

/// A libfreenect context with its log routed to rememberLog; DeviceError(prefix + why) if none.
freenect_context* openContext(const std::string& prefix) {
  freenect_context* context = nullptr;
  if (freenect_init(&context, nullptr) < 0 || context == nullptr) {
    const std::string why = takeLastLog();
    throw DeviceError(prefix + "libfreenect could not start (no USB access?)" + (why.empty() ? "" : ": " + why));
  }
  freenect_set_log_callback(context, rememberLog);
  freenect_set_log_level(context, FREENECT_LOG_ERROR);
  freenect_select_subdevices(context, FREENECT_DEVICE_CAMERA);
  return context;
}

/// An open Kinect whose depth callback (on the pump thread) writes millimetres into `sink`.
class FreenectStream : public DeviceStream {
 public:
  FreenectStream(const FreenectOptions& options, LatestFrame& sink) : depth_(options.depth), sink_(sink) {
    const std::string name = "Kinect v1 #" + std::to_string(options.device_index) + " (libfreenect): ";
    if (depth_ == FreenectDepth::Millimetres && !fakenectPath().empty())
      throw DeviceError(name + "fakenect (FAKENECT_PATH=" + fakenectPath() +
                        ") replays raw 11-bit depth only; use --freenect-depth raw");
    context_ = openContext(name);
    try {
      open(name, options.device_index);
    } catch (...) {
      close();
      throw;
    }
    pump_ = std::thread([this] { pump(); });
  }

  ~FreenectStream() override {
    stopping_ = true;
    if (pump_.joinable()) pump_.join();
    close();
  }

  bool running() const override { return running_; }

 private:
  void open(const std::string& name, int index) {
    const int count = freenect_num_devices(context_);
    if (count <= 0)
      throw DeviceError(name + "no Kinect found on USB (plugged in, and powered by its own mains adapter?)");
    if (index >= count)
      throw DeviceError(name + "only " + std::to_string(count) + " Kinect" + (count == 1 ? "" : "s") +
                        " on USB (indices 0.." + std::to_string(count - 1) + ")");
    if (freenect_open_device(context_, &device_, index) < 0 || device_ == nullptr) {
      device_ = nullptr;
      const std::string why = takeLastLog();
      throw DeviceError(name + "cannot open it" + (why.empty() ? "" : ": " + why) +
                        " (permissions: libfreenect0.5's udev rule gives the plugdev group access)");
    }
    const auto format = depth_ == FreenectDepth::Millimetres ? FREENECT_DEPTH_MM : FREENECT_DEPTH_11BIT;
    const freenect_frame_mode mode = freenect_find_depth_mode(FREENECT_RESOLUTION_MEDIUM, format);
    if (!mode.is_valid || mode.width != kWidth || mode.height != kHeight)
      throw DeviceError(name + "libfreenect has no 640x480 " + toString(depth_) + " depth mode");
    freenect_set_user(device_, this);
    freenect_set_depth_callback(device_, onDepth);
    if (freenect_set_depth_mode(device_, mode) < 0 || freenect_start_depth(device_) < 0) {
      const std::string why = takeLastLog();
      throw DeviceError(name + "cannot start the depth stream" + (why.empty() ? "" : ": " + why));
    }
    depth_started_ = true;
  }

  void close() {
    if (device_ != nullptr) {
      if (depth_started_) freenect_stop_depth(device_);
      freenect_close_device(device_);
      device_ = nullptr;
    }
    if (context_ != nullptr) {
      freenect_shutdown(context_);
      context_ = nullptr;
    }
  }

  /// Runs libfreenect's event loop until stopped or it fails (device unplugged; end of a fakenect dump).
  void pump() {
    while (!stopping_) {
      timeval timeout{0, 100000};
      if (freenect_process_events_timeout(context_, &timeout) < 0) {
        running_ = false;
        return;
      }
    }
  }

  static void onDepth(freenect_device* device, void* data, std::uint32_t /*device_timestamp*/) {
    static_cast<FreenectStream*>(freenect_get_user(device))->push(data);
  }

  /// `data`: the frame's 640x480 uint16 values, not necessarily 2-byte aligned (fakenect hands out a pointer
  /// just past a dump file's PGM header, at any offset), so it is copied as bytes, never read as uint16_t.
  void push(const void* data) {
    const double t_s = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    constexpr std::size_t pixels = static_cast<std::size_t>(kWidth) * kHeight;
    sink_.pushWith(kWidth, kHeight, t_s, [&](std::uint16_t* depth_mm) {
      std::memcpy(depth_mm, data, pixels * sizeof(std::uint16_t));
      if (depth_ == FreenectDepth::Millimetres) return;
      const auto& table = KinectRawModel::depthMmTable();
      std::transform(depth_mm, depth_mm + pixels, depth_mm, [&table](std::uint16_t raw) { return table[raw & 0x7FF]; });
    });
  }

  FreenectDepth depth_;
  LatestFrame& sink_;
  freenect_context* context_ = nullptr;
  freenect_device* device_ = nullptr;
  bool depth_started_ = false;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> running_{true};
  std::thread pump_;
};

FreenectOptions validated(FreenectOptions options) {
  if (options.device_index < 0)
    throw std::invalid_argument("libfreenect device index must be >= 0, got " + std::to_string(options.device_index));
  return options;
}

}  // namespace

const char* toString(FreenectDepth depth) { return depth == FreenectDepth::Millimetres ? "mm" : "raw"; }

FreenectSource::FreenectSource(FreenectOptions options, StateCallback on_state)
    : SupervisedSource(
          [o = validated(options)](LatestFrame& sink) { return std::make_unique<FreenectStream>(o, sink); },
          options.supervisor, std::move(on_state)),
      options_(options) {}

int freenectDeviceCount() {
  freenect_context* context = openContext("libfreenect: ");
  const int count = freenect_num_devices(context);
  freenect_shutdown(context);
  return std::max(count, 0);
}

std::string fakenectPath() {
  const char* path = std::getenv("FAKENECT_PATH");
  return path ? path : "";
}

}  // namespace baxter_guard::io
