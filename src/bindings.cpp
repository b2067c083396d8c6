// Python bindings of the compiled core (nanobind): npoint._core. Every entry point releases
// the GIL while it computes; inputs are C-contiguous float64 arrays checked by shape here and
// by value in the core (bad rows and weights are reported, not crashed on).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <iterator>
#include <optional>
#include <string_view>
#include <utility>

#define NPOINT_NUMPY_IMPORT  // this translation unit imports NumPy's C API (NB_MODULE below)
#include "bindings_common.hpp"
#include "npoint_core/pipeline.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using npoint::Index;

namespace {

template <class T>
using In = npoint::py::InArray<T>;
using Out = npoint::py::OutArray<double>;
using npoint::py::F64Array;
using npoint::py::mat3;
using npoint::py::new_array;
using npoint::py::require;
using npoint::py::optional_weights;
using npoint::py::rows3_pair;
using npoint::py::vec3;

// Scalar outputs of a solve, one row per problem; SCALARS names the columns.
constexpr std::string_view kScalarNames[] = {
    "error", "error_row", "scale_exp", "W", "in_front", "pure_rotation", "iterations",
    "gradient_norm", "converged", "initial_cost", "newton_cost", "margin", "min_eig",
    "stationarity", "search", "search_steps", "certified", "reason", "lower", "upper", "cost",
    "gap", "gap_rel", "tol_abs", "tol_rel", "allowed", "floor", "delta", "sigma", "eps_C",
    "eps_Q", "rump_c", "manifold", "attempts"};

constexpr size_t kNumScalars = std::size(kScalarNames);
const std::vector<std::string> kScalars(std::begin(kScalarNames), std::end(kScalarNames));

// The column of a scalar (a misspelt name in a constant expression does not compile).
constexpr Py_ssize_t col(std::string_view name) {
    for (size_t i = 0; i < kNumScalars; ++i)
        if (kScalarNames[i] == name) return static_cast<Py_ssize_t>(i);
    throw "no such scalar";
}
constexpr Py_ssize_t kColCost = col("cost"), kColPure = col("pure_rotation"),
                     kColInitialCost = col("initial_cost");

void write_scalars(double* s, const npoint::ProblemResult& r) {
    const auto& v = r.verdict;
    const auto& m = r.mult;
    const auto& nw = r.newton;
    const double scale = std::ldexp(1.0, r.scale_exp);
    const double vals[] = {
        double(int(r.error)), double(r.error_row), double(r.scale_exp), r.W, double(r.in_front),
        r.pure_rotation, double(nw.iterations), nw.gradient_norm, double(nw.converged),
        nw.initial_cost * scale, nw.cost, m.margin, m.min_eig, m.stationarity,
        double(int(m.status)), double(m.steps), double(v.certified), double(int(v.reason)),
        v.lower, v.upper, v.cost, v.gap, v.gap_rel, v.tol_abs, v.tol_rel, v.allowed, v.floor,
        v.delta, v.sigma, v.eps_C, v.eps_Q, v.rump_c, v.manifold, double(v.attempts)};
    static_assert(sizeof(vals) / sizeof(double) == kNumScalars, "kScalars and write_scalars disagree");
    std::copy(std::begin(vals), std::end(vals), s);
}

// The settings of a solve (Newton, multiplier search, tolerances), converted once per
// npoint.core.CoreOptions (its `settings`), not per call.
npoint::SolveOptions make_settings(int max_iter, double grad_tol, int max_retries,
                                   std::vector<double> fractions, int max_newton, double tol_rel,
                                   double tol_abs) {
    npoint::SolveOptions opt;
    opt.newton = {max_iter, grad_tol, max_retries};
    opt.search.guess_fractions = std::move(fractions);
    opt.search.max_newton = max_newton;
    opt.tol = {tol_rel, tol_abs};
    return opt;
}

// A tuple of floats, without an intermediate array (the single-problem path).
nb::tuple float_tuple(const double* v, size_t n) {
    PyObject* t = PyTuple_New(static_cast<Py_ssize_t>(n));
    if (!t) throw nb::python_error();
    for (size_t i = 0; i < n; ++i) {
        PyObject* x = PyFloat_FromDouble(v[i]);
        if (!x) {
            Py_DECREF(t);
            throw nb::python_error();
        }
        PyTuple_SET_ITEM(t, static_cast<Py_ssize_t>(i), x);
    }
    return nb::steal<nb::tuple>(t);
}

// Whether `a` and `b` are numpy.ndarrays (not subclasses) of native float64 with one shape
// (N, 3): the arrays npoint.problem.as_pair passes through unchanged (any memory layout).
bool plain_rows(PyObject* a, PyObject* b) {
    if (!PyArray_CheckExact(a) || !PyArray_CheckExact(b)) return false;
    auto* x = reinterpret_cast<PyArrayObject*>(a);
    auto* y = reinterpret_cast<PyArrayObject*>(b);
    for (PyArrayObject* z : {x, y})
        if (PyArray_TYPE(z) != NPY_FLOAT64 || !PyArray_ISNOTSWAPPED(z) || PyArray_NDIM(z) != 2 ||
            PyArray_DIM(z, 1) != 3)
            return false;
    return PyArray_DIM(x, 0) == PyArray_DIM(y, 0);
}

// The Python objects Engine.estimate1 builds its result from (Engine.set_result, once).
struct ResultTypes {
    nb::object estimate;  // npoint.Estimate
    nb::object pending;   // npoint.estimate.PendingCertificate: a tuple subclass
    nb::object clock;     // time.perf_counter
    nb::object total;     // "total", the key of timings
    std::vector<nb::object> keys;  // the fields of kEstimateFields, interned
};

// The fields Engine.estimate1 sets, in the order of its values (npoint.estimate.FAST_FIELDS
// passes these names; the other fields keep the class's defaults).
constexpr size_t kEstimateFields = 13;

// A new reference, or the Python error raised.
nb::object checked(PyObject* o) {
    if (!o) throw nb::python_error();
    return nb::steal(o);
}

class Engine {
  public:
    npoint::AdjugateConstants c;
    ResultTypes types;

    // One problem, the lean path of npoint.solve: (R, t, E, λ · 2^scale_exp as a (23,) array,
    // the scalars of kScalars as a tuple).
    nb::tuple solve1(nb::handle f1_obj, nb::handle f2_obj, nb::object w_obj, nb::object R0_obj,
                     nb::object t0_obj, const npoint::SolveOptions& settings, bool certify,
                     int start) {
        Index n = 0;
        const npoint::ProblemResult r =
            run(f1_obj, f2_obj, w_obj, R0_obj, t0_obj, settings, certify, start, n);
        auto [R, t, E, lam] = pose_arrays(r);
        return nb::make_tuple(R, t, E, lam, scalars(r));
    }

    // The same problem as an npoint.Estimate, built here (its Python construction cost ~10 µs
    // of a solve with cold caches, docs/notes/speed.md): the 13 fields of
    // npoint.estimate.FAST_FIELDS, the certificate a PendingCertificate (None without
    // `certify`), timings {"total": clock() − t_start}. Returns the scalars tuple instead when
    // the core reports an input error (npoint.core.raise_for_error names it), and None unless
    // f1 and f2 are float64 numpy.ndarrays of one shape (N, 3) (the caller checks them then).
    nb::object estimate1(nb::handle f1_obj, nb::handle f2_obj, nb::object w_obj,
                         nb::object R0_obj, nb::object t0_obj,
                         const npoint::SolveOptions& settings, bool certify, int start,
                         double prt, nb::handle path, double t_start) {
        if (!plain_rows(f1_obj.ptr(), f2_obj.ptr())) return nb::none();
        require(types.estimate.is_valid(), "Engine.set_result was not called");
        Index n = 0;
        const npoint::ProblemResult r =
            run(f1_obj, f2_obj, w_obj, R0_obj, t0_obj, settings, certify, start, n);
        nb::tuple s = scalars(r);
        if (r.error != npoint::InputError::none) return std::move(s);
        auto [R, t, E, lam] = pose_arrays(r);
        nb::object cert = nb::none();
        if (certify) {  // PendingCertificate((certified, s, lam)): tuple.__new__ on the subclass
            const nb::object triple = checked(
                PyTuple_Pack(3, r.verdict.certified ? Py_True : Py_False, s.ptr(), lam.ptr()));
            cert = checked(PyObject_CallOneArg(types.pending.ptr(), triple.ptr()));
        }
        PyObject* sp = s.ptr();
        const nb::object values[kEstimateFields] = {
            E, R, t, nb::borrow(PyTuple_GET_ITEM(sp, kColCost)),
            checked(PyLong_FromSsize_t(static_cast<Py_ssize_t>(n))),
            checked(PyLong_FromSsize_t(static_cast<Py_ssize_t>(r.in_front))),
            nb::bool_(r.pure_rotation < prt), nb::borrow(PyTuple_GET_ITEM(sp, kColPure)),
            nb::borrow(PyTuple_GET_ITEM(sp, kColInitialCost)), nb::borrow(path),
            checked(PyLong_FromLong(r.newton.iterations)), cert, timings(t_start)};
        // object.__new__(Estimate), then the fields into the instance's own dict (replacing the
        // dict with PyObject_GenericSetDict loses them on CPython 3.13, python/cpython#133912)
        auto* et = reinterpret_cast<PyTypeObject*>(types.estimate.ptr());
        const nb::object no_args = checked(PyTuple_New(0));
        nb::object est = checked(PyBaseObject_Type.tp_new(et, no_args.ptr(), nullptr));
        const nb::object fields = checked(PyObject_GenericGetDict(est.ptr(), nullptr));
        for (size_t i = 0; i < kEstimateFields; ++i)
            if (PyDict_SetItem(fields.ptr(), types.keys[i].ptr(), values[i].ptr()) < 0)
                throw nb::python_error();
        return est;
    }

    void set_result(nb::type_object estimate, nb::type_object pending, nb::object clock,
                    const std::vector<std::string>& fields) {
        require(fields.size() == kEstimateFields, "set_result takes the 13 fields of FAST_FIELDS");
        require(PyType_IsSubtype(reinterpret_cast<PyTypeObject*>(pending.ptr()), &PyTuple_Type),
                "the pending certificate type must be a tuple subclass");
        types.estimate = estimate;
        types.pending = pending;
        types.clock = clock;
        types.total = checked(PyUnicode_InternFromString("total"));
        types.keys.clear();
        for (const std::string& f : fields)
            types.keys.push_back(checked(PyUnicode_InternFromString(f.c_str())));
    }

  private:
    npoint::ProblemResult run(nb::handle f1_obj, nb::handle f2_obj, const nb::object& w_obj,
                              const nb::object& R0_obj, const nb::object& t0_obj,
                              const npoint::SolveOptions& settings, bool certify, int start,
                              Index& n) {
        const F64Array f1(f1_obj), f2(f2_obj);
        const auto [a, b] = rows3_pair(f1, f2, n);
        std::optional<F64Array> w_arr;
        if (!w_obj.is_none()) {
            w_arr.emplace(w_obj);
            require(w_arr->ndim() == 1 && Index(w_arr->shape(0)) == n,
                    "weights must have shape (N,)");
        }
        const double* w = w_arr ? w_arr->data() : nullptr;
        npoint::SolveOptions opt = settings;
        opt.certify = certify;
        opt.start = static_cast<npoint::Start>(start);
        npoint::Mat3 R0;
        npoint::Vec3 t0;
        const bool given = !R0_obj.is_none();
        if (given) {
            R0 = mat3(nb::cast<In<double>>(R0_obj), "R0");
            t0 = vec3(nb::cast<In<double>>(t0_obj), "t0");
            opt.start = npoint::Start::given;
        }
        nb::gil_scoped_release release;
        npoint::Workspace ws;
        return npoint::solve_one(c, a, b, w, n, given ? &R0 : nullptr, given ? &t0 : nullptr,
                                 opt, ws);
    }

    static std::tuple<Out, Out, Out, Out> pose_arrays(const npoint::ProblemResult& r) {
        Out R = new_array({3, 3}), t = new_array({3}), E = new_array({3, 3}), lam = new_array({23});
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.data()) = r.R;
        Eigen::Map<npoint::Vec3>(t.data()) = r.t;
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(E.data()) =
            npoint::skew(r.t) * r.R;
        Eigen::Map<npoint::Vec23>(lam.data()) = r.mult.lam * std::ldexp(1.0, r.scale_exp);
        return {R, t, E, lam};
    }

    static nb::tuple scalars(const npoint::ProblemResult& r) {
        double s[kNumScalars];
        write_scalars(s, r);
        return float_tuple(s, kNumScalars);
    }

    nb::object timings(double t_start) const {
        const nb::object now = checked(PyObject_CallNoArgs(types.clock.ptr()));
        const double t = PyFloat_AsDouble(now.ptr());
        if (t == -1.0 && PyErr_Occurred()) throw nb::python_error();
        nb::object d = checked(PyDict_New());
        const nb::object total = checked(PyFloat_FromDouble(t - t_start));
        if (PyDict_SetItem(d.ptr(), types.total.ptr(), total.ptr()) < 0) throw nb::python_error();
        return d;
    }

  public:
    nb::tuple solve(In<double> f1, In<double> f2, nb::object w_obj, In<int64_t> offsets,
                    nb::object R0_obj, nb::object t0_obj, nb::object init_obj,
                    const npoint::SolveOptions& settings, bool certify, int start, int threads) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        require(offsets.ndim() == 1 && offsets.shape(0) >= 2, "offsets must have B + 1 entries");
        const Index B = static_cast<Index>(offsets.shape(0)) - 1;
        const int64_t* off = offsets.data();
        require(off[0] == 0 && off[B] == n, "offsets must run from 0 to N");
        for (Index i = 0; i < B; ++i) require(off[i + 1] >= off[i], "offsets must not decrease");
        In<double> w_arr;
        const double* w = optional_weights(w_obj, n, w_arr);
        const double *R0 = nullptr, *t0 = nullptr;
        const bool* has = nullptr;
        In<double> R0_arr, t0_arr;
        In<bool> has_arr;
        if (!init_obj.is_none()) {
            R0_arr = nb::cast<In<double>>(R0_obj);
            t0_arr = nb::cast<In<double>>(t0_obj);
            has_arr = nb::cast<In<bool>>(init_obj);
            require(R0_arr.ndim() == 3 && Index(R0_arr.shape(0)) == B && R0_arr.shape(1) == 3 &&
                        R0_arr.shape(2) == 3, "R0 must have shape (B, 3, 3)");
            require(t0_arr.ndim() == 2 && Index(t0_arr.shape(0)) == B && t0_arr.shape(1) == 3,
                    "t0 must have shape (B, 3)");
            require(has_arr.ndim() == 1 && Index(has_arr.shape(0)) == B, "has_init must be (B,)");
            R0 = R0_arr.data();
            t0 = t0_arr.data();
            has = has_arr.data();
        }
        npoint::SolveOptions opt = settings;
        opt.certify = certify;
        opt.start = static_cast<npoint::Start>(start);
        const size_t Bs = static_cast<size_t>(B);
        Out R = new_array({Bs, 3, 3}), t = new_array({Bs, 3}), lam = new_array({Bs, 23}),
            s = new_array({Bs, kScalars.size()}), E = new_array({Bs, 3, 3});
        double *pR = R.data(), *pt = t.data(), *pl = lam.data(), *ps = s.data(), *pE = E.data();
        {
            nb::gil_scoped_release release;
            npoint::solve_batch(c, a, b, w, off, B, R0, t0, has, opt, threads,
                                [&](Index k, const npoint::ProblemResult& r) {
                                    for (int i = 0; i < 3; ++i)
                                        for (int j = 0; j < 3; ++j) pR[9 * k + 3 * i + j] = r.R(i, j);
                                    for (int i = 0; i < 3; ++i) pt[3 * k + i] = r.t(i);
                                    const npoint::Mat3 Ek = npoint::skew(r.t) * r.R;
                                    for (int i = 0; i < 3; ++i)
                                        for (int j = 0; j < 3; ++j) pE[9 * k + 3 * i + j] = Ek(i, j);
                                    for (int i = 0; i < 23; ++i) pl[23 * k + i] = r.mult.lam(i);
                                    write_scalars(ps + kScalars.size() * k, r);
                                });
        }
        return nb::make_tuple(R, t, lam, s, E);
    }
};

Engine make_engine(In<double> P9, In<double> NZ, In<double> We,
                   In<double> Wa, In<double> Me, In<double> Ma, In<double> Ap, In<double> Apinv,
                   In<double> A, In<double> b, double feasible_norm2) {
    Engine e;
    auto& c = e.c;
    require(P9.ndim() == 2 && P9.shape(0) == 23 && P9.shape(1) == 9, "P9 must be (23, 9)");
    require(NZ.ndim() == 2 && NZ.shape(0) == 23 && NZ.shape(1) <= 23, "NZ must be (23, k ≤ 23)");
    const Index k = static_cast<Index>(NZ.shape(1));
    require(Me.ndim() == 3 && Index(Me.shape(0)) == k && Me.shape(1) == 8 && Me.shape(2) == 8,
            "Me must be (k, 8, 8)");
    require(Ma.ndim() == 3 && Index(Ma.shape(0)) == k && Ma.shape(1) == 5 && Ma.shape(2) == 5,
            "Ma must be (k, 5, 5)");
    require(Ap.ndim() == 2 && Index(Ap.shape(0)) == k && Ap.shape(1) == 25, "Ap must be (k, 25)");
    require(A.ndim() == 3 && A.shape(0) == 23 && A.shape(1) == 15 && A.shape(2) == 15,
            "A must be (23, 15, 15)");
    require(We.ndim() == 2 && We.shape(0) == 9 && We.shape(1) == 8, "We must be (9, 8)");
    require(Wa.ndim() == 2 && Wa.shape(0) == 6 && Wa.shape(1) == 5, "Wa must be (6, 5)");
    require(Apinv.ndim() == 2 && Apinv.shape(0) == 23 && Apinv.shape(1) == 225,
            "Apinv must be (23, 225)");
    require(b.ndim() == 1 && b.shape(0) == 23, "b must be (23,)");
    c = npoint::make_adjugate_constants(P9.data(), NZ.data(), static_cast<int>(k), We.data(),
                                        Wa.data(), Me.data(), Ma.data(), Ap.data(), Apinv.data(),
                                        A.data(), b.data(), feasible_norm2);
    return e;
}

}  // namespace

// Robust estimation (src/bindings_robust.cpp): minimal solvers, RANSAC, GNC.
void register_robust(nb::module_& m);
// Single kernels (src/bindings_kernels.cpp): rows, C, cheirality, Newton, GNC, Sampson.
void register_kernels(nb::module_& m);

NB_MODULE(_core, m) {
    if (_import_array() < 0) throw nb::python_error();
    m.doc() = "npoint's compiled core (C++17, Eigen): see npoint/core.py";
    m.attr("SCALARS") = kScalars;
    m.attr("TOL_ABS_MAX_REL") = npoint::kTolAbsMaxRel;
    m.attr("EXACT_FIT_RESIDUAL") = npoint::kExactFitResidual;
    m.attr("MIN_WEIGHT") = npoint::kMinWeight;
    m.attr("MAX_WEIGHT") = npoint::kMaxWeight;
    register_robust(m);
    register_kernels(m);

    nb::class_<npoint::SolveOptions>(m, "Settings");
    m.def("make_settings", &make_settings, "max_iter"_a, "grad_tol"_a, "max_retries"_a,
          "fractions"_a, "max_newton"_a, "tol_rel"_a, "tol_abs"_a);

    nb::class_<Engine>(m, "Engine")
        .def("solve1", &Engine::solve1, "f1"_a, "f2"_a, "w"_a.none(), "R0"_a.none(),
             "t0"_a.none(), "settings"_a, "certify"_a, "start"_a)
        .def("estimate1", &Engine::estimate1, "f1"_a.none(), "f2"_a.none(), "w"_a.none(),
             "R0"_a.none(), "t0"_a.none(), "settings"_a, "certify"_a, "start"_a, "prt"_a,
             "path"_a, "t_start"_a)
        .def("set_result", &Engine::set_result, "estimate"_a, "pending"_a, "clock"_a,
             "fields"_a)
        .def("solve", &Engine::solve, "f1"_a, "f2"_a, "w"_a.none(), "offsets"_a, "R0"_a.none(),
             "t0"_a.none(), "has_init"_a.none(), "settings"_a, "certify"_a, "start"_a,
             "threads"_a);
    m.def("make_engine", &make_engine);

}
