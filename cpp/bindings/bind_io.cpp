// Bindings of the io area: the OpenNI2 depth source and the latest-frame buffer behind it.

#include "baxter_guard/io/openni2_source.hpp"
#include "bindings/numpy_checks.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <mutex>

namespace baxter_guard::bindings {
namespace {

using io::DepthFrame;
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
      e.discard_as_unraisable("baxter_guard OpenNI2Source state callback");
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

struct PySource {
  PySource(const std::string& uri, const OpenNI2Options& options, OpenNI2Source::StateCallback on_state)
      : source(uri, options, std::move(on_state)) {}
  OpenNI2Source source;
  ConsumerFrame consumer;
};

/// Deletes a source with the GIL released, so that its threads can finish a Python callback.
struct ReleaseGilDelete {
  void operator()(PySource* p) const {
    py::gil_scoped_release nogil;
    delete p;
  }
};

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
      .def_property_readonly("received", [](const PyLatestFrame& s) { return s.buffer.received(); }, "Frames pushed so far.")
      .def_property_readonly("dropped", [](const PyLatestFrame& s) { return s.buffer.dropped(); },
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

  py::class_<PySource, std::unique_ptr<PySource, ReleaseGilDelete>>(
      m, "OpenNI2Source", "Depth frames from an OpenNI2 device or .oni file (pcl::io::OpenNI2Grabber).")
      .def(py::init([](const std::string& uri, const OpenNI2Options& options, const py::object& on_state) {
             OpenNI2Source::StateCallback callback;
             if (!on_state.is_none()) {
               auto held = std::make_shared<PyStateCallback>(PyStateCallback{on_state});
               callback = [held](SourceState s, const std::string& why) { (*held)(s, why); };
             }
             return std::unique_ptr<PySource, ReleaseGilDelete>(new PySource(uri, options, std::move(callback)));
           }),
           py::arg("uri") = "", py::arg("options") = OpenNI2Options(), py::arg("on_state") = py::none(),
           "uri: '' (any device), '#N', a device URI or a .oni path; on_state(state, reason) on every change.")
      .def(
          "start", [](PySource& self) { self.source.start(); }, py::call_guard<py::gil_scoped_release>(),
          "Opens the device and streams; DeviceError (a RuntimeError) naming the URI if it cannot.")
      .def(
          "stop", [](PySource& self) { self.source.stop(); }, py::call_guard<py::gil_scoped_release>(),
          "Stops streaming; idempotent.")
      .def(
          "wait",
          [](PySource& self, double timeout_s) {
            return self.consumer.take([&](DepthFrame& f) { return self.source.wait(f, timeout_s); });
          },
          py::arg("timeout_s"), "(depth (H, W) uint16 mm, t Unix seconds, seq) of the newest frame, or None.")
      .def_property_readonly("uri", [](const PySource& s) { return s.source.uri(); })
      .def_property_readonly("state", [](const PySource& s) { return s.source.state(); })
      .def_property_readonly("received", [](const PySource& s) { return s.source.stats().received; })
      .def_property_readonly("dropped", [](const PySource& s) { return s.source.stats().dropped; })
      .def_property_readonly("reconnects", [](const PySource& s) { return s.source.stats().reconnects; });
}

}  // namespace baxter_guard::bindings
