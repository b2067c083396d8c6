// What both binding files (bindings.cpp, bindings_robust.cpp) need: array types, new output
// arrays owned by numpy, the ValueError of a failed check, and fixed-size inputs read from
// arrays whose shape is checked first (a wrong shape is an error, never an out-of-bounds read).
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include "npoint_core/common.hpp"

#include <initializer_list>
#include <utility>
#include <string>

namespace npoint::py {

namespace nb = nanobind;

template <class T>
using InArray = nb::ndarray<const T, nb::c_contig, nb::device::cpu>;
template <class T>
using OutArray = nb::ndarray<nb::numpy, T>;

// A zero-filled array of `shape`, owned by the returned numpy array.
template <class T = double>
OutArray<T> new_array(std::initializer_list<size_t> shape) {
    size_t n = 1;
    for (size_t s : shape) n *= s;
    T* data = new T[n == 0 ? 1 : n]();
    nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<T*>(p); });
    return OutArray<T>(data, shape.size(), shape.begin(), owner);
}

inline void require(bool ok, const std::string& what) {
    if (!ok) throw nb::value_error(what.c_str());
}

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

// An (N, 3) array of bearings.
inline const double* rows3(const InArray<double>& a, const char* name, Index& n) {
    require(a.ndim() == 2 && a.shape(1) == 3, std::string(name) + " must have shape (N, 3)");
    n = static_cast<Index>(a.shape(0));
    return a.data();
}

// Two (N, 3) arrays of bearings with the same N.
inline std::pair<const double*, const double*> rows3_pair(const InArray<double>& f1,
                                                          const InArray<double>& f2, Index& n) {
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
