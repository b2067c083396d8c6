// What the binding files (bindings*.cpp) need: array types, new output arrays owned by numpy,
// the ValueError of a failed check, and fixed-size inputs read from arrays whose shape is
// checked first (a wrong shape is an error, never an out-of-bounds read).
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

// Output arrays are made by NumPy's C API (one call), not by nanobind's ndarray export (which
// calls numpy.array(obj, copy=…) from Python: ~0.8 µs per array warm, several µs with cold
// caches — 3 of them were a fifth of a single solve). bindings.cpp imports the API table
// (NPOINT_NUMPY_IMPORT); the other translation units share it.
#define PY_ARRAY_UNIQUE_SYMBOL npoint_core_ARRAY_API
#ifndef NPOINT_NUMPY_IMPORT
#define NO_IMPORT_ARRAY
#endif
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include "npoint_core/common.hpp"

#include <cstdint>
#include <initializer_list>
#include <type_traits>
#include <utility>
#include <string>

namespace npoint::py {

namespace nb = nanobind;

template <class T>
using InArray = nb::ndarray<const T, nb::c_contig, nb::device::cpu>;
static_assert(sizeof(bool) == 1, "NumPy's bool arrays hold one byte per element");

template <class T>
constexpr int npy_type() {
    if constexpr (std::is_same_v<T, double>) return NPY_FLOAT64;
    else if constexpr (std::is_same_v<T, bool>) return NPY_BOOL;
    else if constexpr (std::is_same_v<T, int64_t>) return NPY_INT64;
    else static_assert(sizeof(T) == 0, "no NumPy type for T");
}

inline bool is_ndarray(PyObject* o) { return PyArray_Check(o); }

// A C-contiguous numpy.ndarray of T (a Python object; data() points at its elements).
template <class T>
class OutArray : public nb::object {
  public:
    NB_OBJECT_DEFAULT(OutArray, nb::object, "numpy.ndarray", is_ndarray)
    T* data() const { return static_cast<T*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(ptr()))); }
};

// A zero-filled array of `shape`, owned by numpy.
template <class T = double>
OutArray<T> new_array(std::initializer_list<size_t> shape) {
    npy_intp dims[NPY_MAXDIMS];
    int nd = 0;
    for (size_t s : shape) dims[nd++] = static_cast<npy_intp>(s);
    PyObject* a = PyArray_ZEROS(nd, dims, npy_type<T>(), 0);
    if (!a) throw nb::python_error();
    return nb::steal<OutArray<T>>(a);
}

inline void require(bool ok, const std::string& what) {
    if (!ok) throw nb::value_error(what.c_str());
}

// A C-contiguous float64 NumPy array made from `obj` by NumPy's C API (the array itself when it
// is one; else a converted copy), for the single-problem path: nanobind's ndarray caster goes
// through obj.__dlpack__() (a Python method call and a capsule per argument).
class F64Array {
  public:
    explicit F64Array(nb::handle obj) {
        PyObject* a = PyArray_FROMANY(obj.ptr(), NPY_FLOAT64, 0, 0, NPY_ARRAY_IN_ARRAY);
        if (!a) throw nb::python_error();
        keep_ = nb::steal(a);
    }
    int ndim() const { return PyArray_NDIM(arr()); }
    size_t shape(int i) const { return static_cast<size_t>(PyArray_DIM(arr(), i)); }
    const double* data() const { return static_cast<const double*>(PyArray_DATA(arr())); }

  private:
    nb::object keep_;
    PyArrayObject* arr() const { return reinterpret_cast<PyArrayObject*>(keep_.ptr()); }
};

// A (3, 3) row-major matrix, a (9, 9) row-major matrix and a 3-vector.
inline Mat3 mat3(const InArray<double>& a, const char* name) {
    require(a.ndim() == 2 && a.shape(0) == 3 && a.shape(1) == 3,
            std::string(name) + " must have shape (3, 3)");
    return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(a.data());
}

inline Mat9 mat9(const InArray<double>& a, const char* name) {
    require(a.ndim() == 2 && a.shape(0) == 9 && a.shape(1) == 9,
            std::string(name) + " must have shape (9, 9)");
    return Eigen::Map<const Eigen::Matrix<double, 9, 9, Eigen::RowMajor>>(a.data());
}

inline Vec3 vec3(const InArray<double>& a, const char* name) {
    require(a.ndim() == 1 && a.shape(0) == 3, std::string(name) + " must have shape (3,)");
    return Eigen::Map<const Vec3>(a.data());
}

// An (N, 3) array of bearings (an InArray<double> or an F64Array).
template <class A>
const double* rows3(const A& a, const char* name, Index& n) {
    require(a.ndim() == 2 && a.shape(1) == 3, std::string(name) + " must have shape (N, 3)");
    n = static_cast<Index>(a.shape(0));
    return a.data();
}

// Two (N, 3) arrays of bearings with the same N.
template <class A>
std::pair<const double*, const double*> rows3_pair(const A& f1, const A& f2, Index& n) {
    Index n2 = 0;
    const double* a = rows3(f1, "f1", n);
    const double* b = rows3(f2, "f2", n2);
    require(n == n2, "f1 and f2 must have the same number of rows");
    return {a, b};
}

// Optional per-row weights: null for None, else a (n,) float64 array kept alive in `keep`.
inline const double* optional_weights(const nb::object& w_obj, Index n, InArray<double>& keep) {
    if (w_obj.is_none()) return nullptr;
    keep = nb::cast<InArray<double>>(w_obj);
    require(keep.ndim() == 1 && Index(keep.shape(0)) == n, "weights must have shape (N,)");
    return keep.data();
}

}  // namespace npoint::py
