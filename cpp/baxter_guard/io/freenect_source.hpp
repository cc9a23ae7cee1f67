#pragma once
// Depth frames from a Kinect v1 through libfreenect (Debian libfreenect-dev): a pump thread runs
// freenect_process_events, the depth callback writes millimetres into the latest-frame buffer; a
// lost device is reopened with backoff (SupervisedSource). Only the camera subdevice is opened:
// the tilt motor and the LED are left alone.

#include "baxter_guard/io/supervised_source.hpp"

#include <string>

namespace baxter_guard::io {

/// How depth leaves libfreenect.
enum class FreenectDepth {
  Millimetres,  ///< FREENECT_DEPTH_MM: converted by libfreenect with the device's factory calibration
  Raw,          ///< FREENECT_DEPTH_11BIT, converted here by KinectRawModel (the only mode fakenect replays)
};

/// "mm" or "raw".
const char* toString(FreenectDepth depth);

struct FreenectOptions {
  int device_index = 0;  ///< libfreenect's device index (0 = the first Kinect on USB)
  FreenectDepth depth = FreenectDepth::Millimetres;
  SupervisorOptions supervisor;
};

class FreenectSource : public SupervisedSource {
 public:
  /// Opens nothing yet; std::invalid_argument for a negative device index. Frames are 640×480
  /// millimetres (0 = no reading) stamped with the Unix time of arrival.
  explicit FreenectSource(FreenectOptions options = {}, StateCallback on_state = {});

  const FreenectOptions& options() const { return options_; }

 private:
  FreenectOptions options_;
};

/// The Kinect v1 devices libfreenect sees on USB; DeviceError if libfreenect cannot start.
int freenectDeviceCount();

/// The dump directory when this process runs under fakenect (FAKENECT_PATH), else "".
std::string fakenectPath();

}  // namespace baxter_guard::io
