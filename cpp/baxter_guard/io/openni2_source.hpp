#pragma once
// Depth frames from an OpenNI2 device or .oni file through pcl::io::OpenNI2Grabber: the grabber's
// own thread copies each depth image (millimetres) into the latest-frame buffer; a lost device is
// reopened with backoff (SupervisedSource).

#include "baxter_guard/io/supervised_source.hpp"

#include <string>
#include <vector>

namespace baxter_guard::io {

struct OpenNI2Options {
  int width = 640;  ///< depth mode: 640×480@30/25, 320×240@30/25/60 or 1280×1024@15
  int height = 480;
  int fps = 30;
  SupervisorOptions supervisor;
};

class OpenNI2Source : public SupervisedSource {
 public:
  /// `uri`: "" (any device), "#N" (N-th device), a device URI, or a .oni file path. Opens nothing
  /// yet; std::invalid_argument for an unsupported depth mode. Frame times are Unix seconds at arrival.
  explicit OpenNI2Source(std::string uri, OpenNI2Options options = {}, StateCallback on_state = {});

  /// The URI the source was created with.
  const std::string& uri() const { return uri_; }

 private:
  std::string uri_;
};

/// URIs of the OpenNI2 devices attached now; DeviceError naming OpenNI2's reason if it cannot start.
std::vector<std::string> openni2DeviceUris();

}  // namespace baxter_guard::io
