#include "baxter_guard/io/openni2_source.hpp"

#include <pcl/exceptions.h>
#include <pcl/io/openni2_grabber.h>  // before the wrapper: defines HAVE_OPENNI2, which the wrapper tests
#include <pcl/io/openni2/openni2_metadata_wrapper.h>
#include <OpenNI.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>

namespace baxter_guard::io {
namespace {

using Grabber = pcl::io::OpenNI2Grabber;

/// The grabber depth mode for a width×height@fps request; std::invalid_argument if there is none.
Grabber::Mode depthMode(const OpenNI2Options& o) {
  struct Entry {
    int width, height, fps;
    Grabber::Mode mode;
  };
  static const Entry modes[] = {
      {640, 480, 30, Grabber::OpenNI_VGA_30Hz},  {640, 480, 25, Grabber::OpenNI_VGA_25Hz},
      {320, 240, 30, Grabber::OpenNI_QVGA_30Hz}, {320, 240, 25, Grabber::OpenNI_QVGA_25Hz},
      {320, 240, 60, Grabber::OpenNI_QVGA_60Hz}, {1280, 1024, 15, Grabber::OpenNI_SXGA_15Hz},
  };
  for (const auto& e : modes)
    if (e.width == o.width && e.height == o.height && e.fps == o.fps) return e.mode;
  throw std::invalid_argument("OpenNI2 depth mode " + std::to_string(o.width) + "x" + std::to_string(o.height) + "@" +
                              std::to_string(o.fps) +
                              " is not supported (640x480@30/25, 320x240@30/25/60, 1280x1024@15)");
}

/// The description of a PCL exception on one line, without its "function in file @ line : " prefix.
std::string description(const pcl::PCLException& e) {
  std::string what = e.what();
  const auto colon = what.find(": ");
  if (colon != std::string::npos) what.erase(0, colon + 2);
  std::replace_if(
      what.begin(), what.end(), [](char c) { return c == '\n' || c == '\t'; }, ' ');
  const auto end = what.find_last_not_of(' ');
  return end == std::string::npos ? what : what.substr(0, end + 1);
}

/// The DeviceError for a failure to open `uri`, with a hint when no device is attached at all.
DeviceError deviceError(const std::string& uri, const std::string& reason) {
  std::string message = "OpenNI2 device '" + uri + "': ";
  if (reason.find("No devices connected") != std::string::npos)
    message += "no devices connected (is the sensor plugged in? for a Kinect v1 use --source freenect)";
  else
    message += reason;
  return DeviceError(message);
}

/// True if `uri` names a recording (PCL treats only existing files as such, and reports any other
/// unknown URI as "No devices connected." when no sensor is attached).
bool isOniPath(const std::string& uri) {
  const std::string suffix = ".oni";
  if (uri.size() < suffix.size()) return false;
  std::string tail = uri.substr(uri.size() - suffix.size());
  std::transform(tail.begin(), tail.end(), tail.begin(), [](unsigned char c) { return std::tolower(c); });
  return tail == suffix;
}

/// True if the frame's pixels are 100 µm units rather than millimetres.
bool isHundredMicrons(const pcl::io::DepthImage& image) {
  const auto* wrapper = dynamic_cast<const pcl::io::openni2::Openni2FrameWrapper*>(image.getMetaData().get());
  return wrapper && wrapper->getMetaData().getVideoMode().getPixelFormat() == openni::PIXEL_FORMAT_DEPTH_100_UM;
}

/// An open OpenNI2Grabber whose depth callback (on the grabber's thread) copies into `sink`.
class GrabberStream : public DeviceStream {
 public:
  GrabberStream(const std::string& uri, Grabber::Mode mode, LatestFrame& sink) {
    if (isOniPath(uri) && !std::filesystem::is_regular_file(uri)) throw deviceError(uri, "no such .oni file");
    try {
      grabber_ = std::make_unique<Grabber>(uri, mode);
      std::function<Grabber::sig_cb_openni_depth_image> on_depth = [&sink](const pcl::io::DepthImage::Ptr& image) {
        copyInto(sink, *image);
      };
      grabber_->registerCallback(on_depth);
      grabber_->start();
    } catch (const pcl::PCLException& e) {
      throw deviceError(uri, description(e));
    } catch (const std::exception& e) {
      throw deviceError(uri, e.what());
    }
  }

  bool running() const override { return grabber_->isRunning(); }

 private:
  /// Pushes the image's depth in millimetres, stamped with the Unix time of arrival.
  static void copyInto(LatestFrame& sink, pcl::io::DepthImage& image) {
    const auto width = image.getWidth();
    const auto height = image.getHeight();
    const double t_s = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    const bool hundred_microns = isHundredMicrons(image);
    sink.pushWith(static_cast<int>(width), static_cast<int>(height), t_s, [&](std::uint16_t* depth_mm) {
      image.fillDepthImageRaw(width, height, depth_mm);
      if (hundred_microns)
        std::transform(depth_mm, depth_mm + width * height, depth_mm, [](std::uint16_t d) { return d / 10; });
    });
  }

  std::unique_ptr<Grabber> grabber_;  // its destructor stops the stream
};

}  // namespace

std::vector<std::string> openni2DeviceUris() {
  if (openni::OpenNI::initialize() != openni::STATUS_OK)
    throw DeviceError(std::string("OpenNI2 could not start: ") + openni::OpenNI::getExtendedError());
  openni::Array<openni::DeviceInfo> devices;
  openni::OpenNI::enumerateDevices(&devices);
  std::vector<std::string> uris;
  for (int i = 0; i < devices.getSize(); ++i) uris.emplace_back(devices[i].getUri());
  return uris;  // OpenNI2 stays initialised: shutting it down would end any grabber of this process
}

OpenNI2Source::OpenNI2Source(std::string uri, OpenNI2Options options, StateCallback on_state)
    : SupervisedSource([uri, mode = depthMode(options)](
                           LatestFrame& sink) { return std::make_unique<GrabberStream>(uri, mode, sink); },
                       options.supervisor, std::move(on_state)),
      uri_(std::move(uri)) {}

}  // namespace baxter_guard::io
