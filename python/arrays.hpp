// NumPy at the module's edge: copies out of the library's flat arrays, and checked arguments in.
// Every array the module returns is a copy the caller owns (so it stays valid while the world
// steps on); every argument is checked for shape, dtype and finiteness, a ValueError naming it.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstring>
#include <string>
#include <vector>

#include "sim/base/types.hpp"

namespace softcontact_py {

namespace py = pybind11;

// (rows, cols) copy of a row-major Eigen matrix (MatX3 → float64 (V,3), MatX4i → int32 (T,4)).
template <class Mat>
py::array_t<typename Mat::Scalar> copy_rows(const Mat& M) {
  py::array_t<typename Mat::Scalar> a({static_cast<py::ssize_t>(M.rows()), static_cast<py::ssize_t>(M.cols())});
  if (M.size() > 0) std::memcpy(a.mutable_data(), M.data(), sizeof(typename Mat::Scalar) * M.size());
  return a;
}

// (n,) copy of a vector (int → int32 indices, double → float64).
template <class T>
py::array_t<T> copy_vector(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), sizeof(T) * v.size());
  return a;
}

inline py::array_t<double> vec3_array(const sim::Vec3& v) {
  py::array_t<double> a(3);
  for (int i = 0; i < 3; ++i) a.mutable_at(i) = v[i];
  return a;
}

inline std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// A real array of `ndim` dimensions whose last has `cols` entries (cols = 0: any), as float64,
// all finite; else ValueError "NAME: expected …".
inline py::array_t<double, py::array::c_style> real_array_arg(py::handle h, int ndim, py::ssize_t cols,
                                                              const std::string& name, const std::string& what) {
  py::array a = py::array::ensure(h);
  if (!a) {
    PyErr_Clear();
    throw py::value_error(name + ": expected " + what + ", got a " +
                          std::string(py::str(h.get_type().attr("__name__"))));
  }
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::value_error(name + ": expected " + what + " of real numbers, got dtype " +
                          std::string(py::str(a.dtype())));
  if (a.ndim() != ndim || (cols > 0 && a.shape(ndim - 1) != cols))
    throw py::value_error(name + ": expected " + what + ", got shape " + shape_text(a));
  auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!d) throw py::error_already_set();
  const double* p = d.data();
  for (py::ssize_t i = 0; i < d.size(); ++i)
    if (!std::isfinite(p[i])) throw py::value_error(name + ": expected finite numbers, got " + std::to_string(p[i]));
  return d;
}

// Three finite real numbers (a sequence or an array of shape (3,)).
inline sim::Vec3 vec3_arg(py::handle h, const std::string& name) {
  auto a = real_array_arg(h, 1, 3, name, "3 numbers (shape (3,))");
  return sim::Vec3(a.at(0), a.at(1), a.at(2));
}

}  // namespace softcontact_py
