// numpy <-> Eigen conversions for the bindings: shape checks whose messages name the argument
// ("pose: expected (4, 4), got (3,)"), any real or integer dtype accepted and converted to float64.
// No physics here.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace hapticsim::bindings {

namespace py = pybind11;

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

inline bool AcceptAnyObject(PyObject* /*unused*/) { return true; }

// An argument that takes any array-like of numbers (a numpy array, a list, a tuple): converted and
// shape-checked by AsArray, ToVector3, ToPose. Only the type name differs from py::object: the
// generated stub reads numpy.typing.ArrayLike instead of typing.Any.
class ArrayLike : public py::object {
 public:
  PYBIND11_OBJECT_DEFAULT(ArrayLike, py::object, AcceptAnyObject)
};

inline std::string ShapeString(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    s += std::to_string(a.shape(i));
    if (a.ndim() == 1 || i + 1 < a.ndim()) s += (i + 1 < a.ndim()) ? ", " : ",";
  }
  return s + ")";
}

inline std::string ShapeString(const std::vector<py::ssize_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    s += (shape[i] < 0 ? std::string("N") : std::to_string(shape[i]));
    if (shape.size() == 1 || i + 1 < shape.size()) s += (i + 1 < shape.size()) ? ", " : ",";
  }
  return s + ")";
}

// Converts `obj` to a C-contiguous float64 array of the given shape (-1 = any length) or throws
// ValueError "<name>: expected (4, 4), got (3,)". Rejects non-numeric dtypes with TypeError.
inline DoubleArray AsArray(const py::handle& obj, const char* name, const std::vector<py::ssize_t>& shape) {
  py::array raw = py::array::ensure(obj);
  if (!raw) {
    throw py::type_error(std::string(name) + ": expected an array-like of numbers");
  }
  const char kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b') {
    throw py::type_error(std::string(name) + ": expected a real numeric dtype, got " +
                         std::string(py::str(raw.dtype())));
  }
  DoubleArray a = DoubleArray::ensure(raw);
  bool ok = static_cast<size_t>(a.ndim()) == shape.size();
  for (size_t i = 0; ok && i < shape.size(); ++i) {
    ok = shape[i] < 0 || a.shape(static_cast<py::ssize_t>(i)) == shape[i];
  }
  if (!ok) {
    throw py::value_error(std::string(name) + ": expected " + ShapeString(shape) + ", got " + ShapeString(a));
  }
  return a;
}

inline Eigen::Vector3d ToVector3(const py::handle& obj, const char* name) {
  const DoubleArray a = AsArray(obj, name, {3});
  return Eigen::Vector3d(a.at(0), a.at(1), a.at(2));
}

// A 4x4 homogeneous rigid transform. Rigidity and finiteness are checked by the core.
inline Eigen::Isometry3d ToPose(const py::handle& obj, const char* name) {
  const DoubleArray a = AsArray(obj, name, {4, 4});
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = a.at(r, c);
  }
  Eigen::Isometry3d pose;
  pose.matrix() = m;
  return pose;
}

inline py::array_t<double> FromVector3(const Eigen::Vector3d& v) {
  py::array_t<double> out(3);
  auto w = out.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) w(i) = v[i];
  return out;
}

inline py::array_t<double> FromPose(const Eigen::Isometry3d& pose) {
  py::array_t<double> out({4, 4});
  auto w = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) w(r, c) = pose.matrix()(r, c);
  }
  return out;
}

// (N, 4, 4) poses; rigidity and finiteness are checked by the core.
inline std::vector<Eigen::Isometry3d> ToPoses(const py::handle& obj, const char* name) {
  const DoubleArray poses = AsArray(obj, name, {-1, 4, 4});
  std::vector<Eigen::Isometry3d> path(static_cast<size_t>(poses.shape(0)));
  auto r = poses.unchecked<3>();
  for (size_t i = 0; i < path.size(); ++i) {
    Eigen::Matrix4d mat;
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) mat(a, b) = r(static_cast<py::ssize_t>(i), a, b);
    }
    path[i].matrix() = mat;
  }
  return path;
}

inline py::array_t<std::int64_t> ToArray(const std::vector<std::int64_t>& ns) {
  py::array_t<std::int64_t> a(static_cast<py::ssize_t>(ns.size()));
  auto w = a.mutable_unchecked<1>();
  for (size_t i = 0; i < ns.size(); ++i) w(static_cast<py::ssize_t>(i)) = ns[i];
  return a;
}

}  // namespace hapticsim::bindings

namespace pybind11::detail {
template <>
struct handle_type_name<hapticsim::bindings::ArrayLike> {
  static constexpr auto name = const_name("numpy.typing.ArrayLike");
};
}  // namespace pybind11::detail
