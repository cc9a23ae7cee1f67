// baxter_guard._core: registers every binding area. Private: use the baxter_guard package.

#include "baxter_guard/versions.hpp"

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace baxter_guard::bindings {
void bindKinematics(py::module_& m);
void bindPerception(py::module_& m);
void bindIo(py::module_& m);
}  // namespace baxter_guard::bindings

PYBIND11_MODULE(_core, m) {
  m.doc() = "baxter_guard C++ core (private; use the baxter_guard package)";
  m.def("library_versions", &baxter_guard::libraryVersions, "Versions of PCL, Eigen and KDL compiled in.");
  baxter_guard::bindings::bindKinematics(m);
  baxter_guard::bindings::bindPerception(m);
  baxter_guard::bindings::bindIo(m);
}
