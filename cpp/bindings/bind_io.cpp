// Bindings of the io area: the OpenNI2 and libfreenect depth sources, the latest-frame buffer
// behind them, and the Kinect v1 raw-depth model.

#include "baxter_guard/io/freenect_source.hpp"
#include "baxter_guard/io/kinect_raw.hpp"
#include "baxter_guard/io/openni2_source.hpp"
#include "bindings/numpy_checks.hpp"

#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <mutex>

namespace baxter_guard::bindings {
namespace {

using io::DepthFrame;
using io::FreenectDepth;
using io::FreenectOptions;
using io::FreenectSource;
using io::KinectRawModel;
using io::LatestFrame;
using io::OpenNI2Options;
using io::OpenNI2Source;
using io::SourceState;

/// (depth (H, W) uint16 copy, t seconds, seq) of a frame, or None if `got` is false.
py::object frameTuple(bool got, const DepthFrame& f) {
  if (!got) return py::none();
  py::array_t<std::uint16_t> depth({f.height, f.width});
  std::copy(f.depth_mm.begin(), f.depth_mm.end(), depth.mutable_data());
  return py::make_tuple(depth, f.t_s, f.seq);
}

/// A Python callable held by C++ threads: called and released with the GIL held.
struct PyStateCallback {
  py::object fn;
  ~PyStateCallback() {
    py::gil_scoped_acquire gil;
    fn = py::object();
  }
  void operator()(SourceState state, const std::string& reason) const {
    py::gil_scoped_acquire gil;
    try {
      fn(state, reason);
    } catch (py::error_already_set& e) {
      e.discard_as_unraisable("baxter_guard frame source state callback");
    }
  }
};

/// The consumer-side frame that waits swap with, so that steady-state waits allocate nothing in C++
/// (the numpy array handed to Python is a copy). Locked only with the GIL released.
struct ConsumerFrame {
  std::mutex mutex;
  DepthFrame frame;

  /// Runs `wait(DepthFrame&) -> bool` without the GIL; the frame tuple or None.
  template <typename Wait>
  py::object take(Wait&& wait) {
    std::unique_lock<std::mutex> lock(mutex, std::defer_lock);
    bool got = false;
    {
      py::gil_scoped_release nogil;
      lock.lock();
      got = wait(frame);
    }
    return frameTuple(got, frame);
  }
};

struct PyLatestFrame {
  LatestFrame buffer;
  ConsumerFrame consumer;
};

/// A source with the consumer-side frame its waits swap with.
template <typename Source>
struct PySource {
  template <typename... Args>
  explicit PySource(Args&&... args) : source(std::forward<Args>(args)...) {}
  Source source;
  ConsumerFrame consumer;
};

/// Deletes a source with the GIL released, so that its threads can finish a Python callback.
struct ReleaseGilDelete {
  template <typename Source>
  void operator()(PySource<Source>* p) const {
    py::gil_scoped_release nogil;
    delete p;
  }
};

template <typename Source>
using SourceHolder = std::unique_ptr<PySource<Source>, ReleaseGilDelete>;

/// on_state(state, reason) held for C++ threads; an empty callback for None.
io::SupervisedSource::StateCallback stateCallback(const py::object& on_state) {
  if (on_state.is_none()) return {};
  auto held = std::make_shared<PyStateCallback>(PyStateCallback{on_state});
  return [held](SourceState s, const std::string& why) { (*held)(s, why); };
}

/// start/stop/wait and the counters every supervised source has.
template <typename Source>
void bindSourceMethods(py::class_<PySource<Source>, SourceHolder<Source>>& cls) {
  using Self = PySource<Source>;
  cls.def(
         "start", [](Self& self) { self.source.start(); }, py::call_guard<py::gil_scoped_release>(),
         "Opens the device and streams; DeviceError (a RuntimeError) naming the device if it cannot.")
      .def(
          "stop", [](Self& self) { self.source.stop(); }, py::call_guard<py::gil_scoped_release>(),
          "Stops streaming; idempotent.")
      .def(
          "wait",
          [](Self& self, double timeout_s) {
            return self.consumer.take([&](DepthFrame& f) { return self.source.wait(f, timeout_s); });
          },
          py::arg("timeout_s"), "(depth (H, W) uint16 mm, t Unix seconds, seq) of the newest frame, or None.")
      .def_property_readonly("state", [](const Self& s) { return s.source.state(); })
      .def_property_readonly("received", [](const Self& s) { return s.source.stats().received; })
      .def_property_readonly("dropped", [](const Self& s) { return s.source.stats().dropped; })
      .def_property_readonly("reconnects", [](const Self& s) { return s.source.stats().reconnects; });
}

/// A uint16 array of the shape of `a` filled by `f(element)`, computed without the GIL.
template <typename In, int Flags, typename F>
py::array_t<std::uint16_t> mapped(const py::array_t<In, Flags>& a, F f) {
  py::array_t<std::uint16_t> out(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()));
  const In* in = a.data();
  std::uint16_t* o = out.mutable_data();
  const auto n = static_cast<std::size_t>(a.size());
  py::gil_scoped_release nogil;
  for (std::size_t i = 0; i < n; ++i) o[i] = f(in[i]);
  return out;
}

}  // namespace

void bindIo(py::module_& m) {
  py::register_exception<io::DeviceError>(m, "DeviceError", PyExc_RuntimeError);

  py::enum_<SourceState>(m, "SourceState")
      .value("STOPPED", SourceState::Stopped)
      .value("CONNECTING", SourceState::Connecting)
      .value("STREAMING", SourceState::Streaming)
      .value("LOST", SourceState::Lost)
      .def("__str__", [](SourceState s) { return io::toString(s); });

  py::class_<PyLatestFrame>(m, "LatestFrameBuffer", "Latest-frame-wins hand-over of depth frames between threads.")
      .def(py::init<>())
      .def(
          "push",
          [](PyLatestFrame& self, const py::handle& depth, double t) {
            const auto a = requireArray<std::uint16_t>(depth, "depth", {-1, -1});
            const auto height = static_cast<int>(a.shape(0));
            const auto width = static_cast<int>(a.shape(1));
            py::gil_scoped_release nogil;
            self.buffer.push(a.data(), width, height, t);
          },
          py::arg("depth"), py::arg("t"), "Copies an (H, W) uint16 frame in, replacing (dropping) an unread one.")
      .def(
          "wait",
          [](PyLatestFrame& self, double timeout_s) {
            const std::chrono::duration<double> timeout(std::max(0.0, timeout_s));
            return self.consumer.take([&](DepthFrame& f) { return self.buffer.wait(f, timeout); });
          },
          py::arg("timeout_s"), "(depth, t, seq) of the newest unread frame, or None after timeout_s seconds.")
      .def_property_readonly(
          "received", [](const PyLatestFrame& s) { return s.buffer.received(); }, "Frames pushed so far.")
      .def_property_readonly(
          "dropped", [](const PyLatestFrame& s) { return s.buffer.dropped(); },
          "Frames replaced before anyone read them.");

  py::class_<io::SupervisorOptions>(m, "SupervisorOptions", "When a source counts as lost and how it reconnects.")
      .def(py::init<>())
      .def_readwrite("lost_after_s", &io::SupervisorOptions::lost_after_s)
      .def_readwrite("backoff_initial_s", &io::SupervisorOptions::backoff_initial_s)
      .def_readwrite("backoff_max_s", &io::SupervisorOptions::backoff_max_s)
      .def_readwrite("poll_s", &io::SupervisorOptions::poll_s);

  py::class_<OpenNI2Options>(m, "OpenNI2Options", "Depth mode and reconnect policy of an OpenNI2Source.")
      .def(py::init<>())
      .def_readwrite("width", &OpenNI2Options::width)
      .def_readwrite("height", &OpenNI2Options::height)
      .def_readwrite("fps", &OpenNI2Options::fps)
      .def_readwrite("supervisor", &OpenNI2Options::supervisor);

  using PyOpenNI2 = PySource<OpenNI2Source>;
  py::class_<PyOpenNI2, SourceHolder<OpenNI2Source>> openni2(
      m, "OpenNI2Source", "Depth frames from an OpenNI2 device or .oni file (pcl::io::OpenNI2Grabber).");
  openni2
      .def(py::init([](const std::string& uri, const OpenNI2Options& options, const py::object& on_state) {
             return SourceHolder<OpenNI2Source>(new PyOpenNI2(uri, options, stateCallback(on_state)));
           }),
           py::arg("uri") = "", py::arg_v("options", OpenNI2Options(), "OpenNI2Options()"),
           py::arg("on_state") = py::none(),
           "uri: '' (any device), '#N', a device URI or a .oni path; on_state(state, reason) on every change.")
      .def_property_readonly("uri", [](const PyOpenNI2& s) { return s.source.uri(); });
  bindSourceMethods(openni2);

  py::enum_<FreenectDepth>(m, "FreenectDepth")
      .value("MM", FreenectDepth::Millimetres)
      .value("RAW", FreenectDepth::Raw)
      .def("__str__", [](FreenectDepth d) { return io::toString(d); });

  py::class_<FreenectOptions>(m, "FreenectOptions",
                              "Device index, depth mode and reconnect policy of a FreenectSource.")
      .def(py::init<>())
      .def_readwrite("device_index", &FreenectOptions::device_index)
      .def_readwrite("depth", &FreenectOptions::depth)
      .def_readwrite("supervisor", &FreenectOptions::supervisor);

  using PyFreenect = PySource<FreenectSource>;
  py::class_<PyFreenect, SourceHolder<FreenectSource>> freenect(
      m, "FreenectSource", "Depth frames (640x480 mm) from a Kinect v1 through libfreenect, or fakenect's replay.");
  freenect
      .def(py::init([](const FreenectOptions& options, const py::object& on_state) {
             return SourceHolder<FreenectSource>(new PyFreenect(options, stateCallback(on_state)));
           }),
           py::arg_v("options", FreenectOptions(), "FreenectOptions()"), py::arg("on_state") = py::none(),
           "on_state(state, reason) on every change; ValueError for a negative device index.")
      .def_property_readonly("device_index", [](const PyFreenect& s) { return s.source.options().device_index; });
  bindSourceMethods(freenect);

  m.def("openni2_device_uris", &io::openni2DeviceUris, py::call_guard<py::gil_scoped_release>(),
        "URIs of the OpenNI2 devices attached now; DeviceError if OpenNI2 cannot start.");
  m.def("freenect_device_count", &io::freenectDeviceCount, py::call_guard<py::gil_scoped_release>(),
        "Kinect v1 devices libfreenect sees on USB (fakenect: always 1); DeviceError if libfreenect cannot start.");
  m.def("fakenect_path", &io::fakenectPath,
        "The dump fakenect replays (FAKENECT_PATH), or '' on the real libfreenect.");

  m.attr("KINECT_RAW_NO_READING") = KinectRawModel::kNoReading;
  m.def(
      "kinect_raw_from_depth_m",
      [](const py::array_t<double, py::array::c_style | py::array::forcecast>& z_m) {
        return mapped(z_m, [](double z) { return KinectRawModel::rawFromDepthM(z); });
      },
      py::arg("z_m"),
      "Kinect v1 raw 11-bit values (uint16, 2047 = no reading) nearest depths in metres (0/inf/NaN = no reading).");
  m.def(
      "kinect_depth_mm_from_raw",
      [](const py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast>& raw) {
        const auto& table = KinectRawModel::depthMmTable();
        return mapped(raw, [&table](std::uint16_t r) { return table[r & 0x7FF]; });
      },
      py::arg("raw"), "Millimetres (uint16, 0 = no reading) of raw values: the lookup FreenectSource applies.");
}

}  // namespace baxter_guard::bindings
