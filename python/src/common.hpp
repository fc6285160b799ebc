// Shared by the translation units of the extension tec._tec: numpy views of C++ buffers
// (no copies; the buffer's owner is kept alive by the array's base), input checks that
// raise tec.InvalidArgument (a ValueError) naming the argument, and the per-file init
// functions the module calls.
#pragma once

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>

#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace tecpy {

namespace py = pybind11;
using tec::Index;

/// A capsule that deletes `object` when the last array viewing it is collected.
template <class T>
py::capsule owner(std::unique_ptr<T> object) {
  return py::capsule(object.release(), [](void* p) { delete static_cast<T*>(p); });
}

/// A numpy array over `data` (no copy), C-ordered with the given shape (row strides =
/// the product of the later extents), whose base is `base` (kept alive by the array).
template <class T>
py::array_t<T> view(const T* data, std::vector<py::ssize_t> shape, py::handle base, bool writable) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t step = sizeof(T);
  for (std::size_t k = shape.size(); k-- > 0;) {
    strides[k] = step;
    step *= shape[k];
  }
  py::array_t<T> a(std::move(shape), std::move(strides), data, base);
  if (!writable) py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

/// A (n, 3) view of a 3 × n column-major Eigen matrix (the same bytes).
template <class Derived>
py::array_t<typename Derived::Scalar> rows3(const Eigen::PlainObjectBase<Derived>& m, py::handle base, bool writable) {
  static_assert(Derived::RowsAtCompileTime == 3 && !Derived::IsRowMajor);
  return view(m.data(), {static_cast<py::ssize_t>(m.cols()), 3}, base, writable);
}

/// Raised as tec.InvalidArgument (a ValueError).
[[noreturn]] inline void invalid(const std::string& message) { throw tec::InvalidArgument(message); }

/// The numpy dtype's name, for messages ("float64", "complex128", "<U1", ...).
inline std::string dtype_name(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

/// `obj` as a contiguous float64 numpy array with the given number of dimensions; real
/// integer and floating dtypes are converted (float64 C-contiguous input is used as it is),
/// anything else (bool, complex, object, strings, not an array) is refused naming `what`.
inline py::array_t<double, py::array::c_style> real_array(py::handle obj, const std::string& what, int ndim) {
  py::array a = py::array::ensure(obj);
  if (!a) invalid(what + " must be a numpy array of real numbers, got " + py::str(py::type::handle_of(obj)).cast<std::string>());
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    invalid(what + " must hold real numbers (float or integer dtype), got dtype " + dtype_name(a));
  if (a.ndim() != ndim) {
    std::string shape = "(";
    for (py::ssize_t k = 0; k < a.ndim(); ++k) shape += (k ? ", " : "") + std::to_string(a.shape(k));
    shape += a.ndim() == 1 ? ",)" : ")";
    invalid(what + " must be a " + std::to_string(ndim) + "-D array, got shape " + shape);
  }
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
}

/// An (n, 3) real array as tec's 3 × n positions (one copy: the C++ API owns its matrices).
inline Eigen::Matrix3Xd positions(py::handle obj, const std::string& what) {
  auto a = real_array(obj, what, 2);
  if (a.shape(1) != 3)
    invalid(what + " must have shape (n, 3), got (" + std::to_string(a.shape(0)) + ", " + std::to_string(a.shape(1)) + ")");
  Eigen::Matrix3Xd out(3, a.shape(0));
  if (a.shape(0) > 0) std::memcpy(out.data(), a.data(), sizeof(double) * 3 * static_cast<std::size_t>(a.shape(0)));
  return out;
}

/// A 1-D real array of length n (or any length if n < 0) as an Eigen vector (one copy).
inline Eigen::VectorXd vector(py::handle obj, const std::string& what, Index n = -1) {
  auto a = real_array(obj, what, 1);
  if (n >= 0 && a.shape(0) != n)
    invalid(what + " has " + std::to_string(a.shape(0)) + " entries, expected " + std::to_string(n));
  Eigen::VectorXd out(a.shape(0));
  if (a.shape(0) > 0) std::memcpy(out.data(), a.data(), sizeof(double) * static_cast<std::size_t>(a.shape(0)));
  return out;
}

void init_cloud(py::module_& m);
void init_laplacian(py::module_& m);
void init_eigenbasis(py::module_& m);
void init_explorer(py::module_& m);

}  // namespace tecpy
