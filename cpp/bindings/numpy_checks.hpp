#pragma once
// Shape, dtype and contiguity checks at the Python boundary: ValueError naming what was received.

#include <Eigen/Geometry>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <string>
#include <vector>

namespace baxter_guard::bindings {

namespace py = pybind11;

/// "(480, 640) uint16" style description of an array for error messages.
inline std::string describe(const py::array& a) {
  std::string shape = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
  if (a.ndim() == 1) shape += ",";
  return shape + ") " + std::string(py::str(a.dtype()));
}

/// Returns `obj` as a C-contiguous array of T with the given shape (-1 = any), without copying.
/// Throws ValueError naming `what`, the expected and the received dtype/shape/layout.
template <typename T>
py::array_t<T> requireArray(const py::handle& obj, const std::string& what, const std::vector<py::ssize_t>& shape) {
  if (!py::isinstance<py::array>(obj))
    throw py::value_error(what + ": expected a numpy array, got " + std::string(py::str(py::type::of(obj))));
  const auto a = py::reinterpret_borrow<py::array>(obj);
  std::string expected = "(";
  for (std::size_t i = 0; i < shape.size(); ++i)
    expected += (i ? ", " : "") + (shape[i] < 0 ? std::string("N") : std::to_string(shape[i]));
  if (shape.size() == 1) expected += ",";
  expected += ") " + std::string(py::str(py::dtype::of<T>()));
  bool ok = a.dtype().is(py::dtype::of<T>()) && a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || a.shape(i) == shape[i];
  if (!ok) throw py::value_error(what + ": expected " + expected + ", got " + describe(a));
  if (!(a.flags() & py::array::c_style))
    throw py::value_error(what + ": expected a C-contiguous array, got a strided " + describe(a) +
                          " (use numpy.ascontiguousarray)");
  return py::reinterpret_borrow<py::array_t<T>>(a);
}

/// A 4x4 float64 array that is a rigid transform; ValueError naming `what` otherwise.
inline Eigen::Isometry3d rigidTransform(const py::handle& obj, const std::string& what) {
  const auto a = requireArray<double>(obj, what, {4, 4});
  const Eigen::Matrix4d m = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(a.data());
  if (!m.allFinite()) throw py::value_error(what + ": contains NaN or inf");
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-6 || R.determinant() < 0 || (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-12)
    throw py::value_error(what + ": not a rigid transform (rotation not orthonormal, |RᵀR - I| = " +
                          std::to_string(orthogonality) + ", or last row not [0 0 0 1])");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

}  // namespace baxter_guard::bindings
