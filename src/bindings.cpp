// Python bindings of the compiled core (nanobind): npoint._core. Every entry point releases
// the GIL while it computes; inputs are C-contiguous float64 arrays checked by shape here and
// by value in the core (bad rows and weights are reported, not crashed on).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <utility>

#include "bindings_common.hpp"
#include "npoint_core/gnc.hpp"
#include "npoint_core/pipeline.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using npoint::Index;

namespace {

template <class T>
using In = npoint::py::InArray<T>;
using Out = npoint::py::OutArray<double>;
using npoint::py::mat3;
using npoint::py::mat9;
using npoint::py::new_array;
using npoint::py::require;
using npoint::py::vec3;

const double* rows3(const In<double>& a, const char* name, Index& n) {
    require(a.ndim() == 2 && a.shape(1) == 3, std::string(name) + " must have shape (N, 3)");
    n = static_cast<Index>(a.shape(0));
    return a.data();
}

// Two (N, 3) arrays of bearings with the same N.
std::pair<const double*, const double*> rows3_pair(const In<double>& f1, const In<double>& f2,
                                                   Index& n) {
    Index n2 = 0;
    const double* a = rows3(f1, "f1", n);
    const double* b = rows3(f2, "f2", n2);
    require(n == n2, "f1 and f2 must have the same number of rows");
    return {a, b};
}

// Optional per-row weights: null for None, else a (n,) float64 array kept alive in `keep`.
const double* optional_weights(const nb::object& w_obj, Index n, In<double>& keep) {
    if (w_obj.is_none()) return nullptr;
    keep = nb::cast<In<double>>(w_obj);
    require(keep.ndim() == 1 && Index(keep.shape(0)) == n, "weights must have shape (N,)");
    return keep.data();
}

// Scalar outputs of a solve, one row per problem; SCALARS names the columns.
const std::vector<std::string> kScalars = {
    "error", "error_row", "scale_exp", "W", "in_front", "pure_rotation", "iterations",
    "gradient_norm", "converged", "initial_cost", "newton_cost", "margin", "min_eig",
    "stationarity", "search", "search_steps", "certified", "reason", "lower", "upper", "cost",
    "gap", "gap_rel", "tol_abs", "tol_rel", "allowed", "floor", "delta", "sigma", "eps_C",
    "eps_Q", "rump_c", "manifold", "attempts"};

constexpr size_t kNumScalars = 34;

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

class Engine {
  public:
    npoint::AdjugateConstants c;

    // One problem, the lean path of npoint.solve: (R, t, E, λ · 2^scale_exp as a tuple, the
    // scalars of kScalars as a tuple).
    nb::tuple solve1(In<double> f1, In<double> f2, nb::object w_obj, nb::object R0_obj,
                     nb::object t0_obj, const npoint::SolveOptions& settings, bool certify,
                     int start) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        In<double> w_arr;
        const double* w = optional_weights(w_obj, n, w_arr);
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
        npoint::ProblemResult r;
        {
            nb::gil_scoped_release release;
            npoint::Workspace ws;
            r = npoint::solve_one(c, a, b, w, n, given ? &R0 : nullptr, given ? &t0 : nullptr,
                                  opt, ws);
        }
        Out R = new_array({3, 3}), t = new_array({3}), E = new_array({3, 3});
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.data()) = r.R;
        Eigen::Map<npoint::Vec3>(t.data()) = r.t;
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(E.data()) =
            npoint::skew(r.t) * r.R;
        double s[kNumScalars];
        write_scalars(s, r);
        const npoint::Vec23 lam = r.mult.lam * std::ldexp(1.0, r.scale_exp);
        return nb::make_tuple(R, t, E, float_tuple(lam.data(), 23), float_tuple(s, kNumScalars));
    }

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

NB_MODULE(_core, m) {
    m.doc() = "npoint's compiled core (C++17, Eigen): see npoint/core.py";
    m.attr("SCALARS") = kScalars;
    m.attr("TOL_ABS_MAX_REL") = npoint::kTolAbsMaxRel;
    m.attr("EXACT_FIT_RESIDUAL") = npoint::kExactFitResidual;
    m.attr("MIN_WEIGHT") = npoint::kMinWeight;
    m.attr("MAX_WEIGHT") = npoint::kMaxWeight;
    register_robust(m);

    nb::class_<npoint::SolveOptions>(m, "Settings");
    m.def("make_settings", &make_settings, "max_iter"_a, "grad_tol"_a, "max_retries"_a,
          "fractions"_a, "max_newton"_a, "tol_rel"_a, "tol_abs"_a);

    nb::class_<Engine>(m, "Engine")
        .def("solve1", &Engine::solve1, "f1"_a, "f2"_a, "w"_a.none(), "R0"_a.none(),
             "t0"_a.none(), "settings"_a, "certify"_a, "start"_a)
        .def("solve", &Engine::solve, "f1"_a, "f2"_a, "w"_a.none(), "offsets"_a, "R0"_a.none(),
             "t0"_a.none(), "has_init"_a.none(), "settings"_a, "certify"_a, "start"_a,
             "threads"_a);
    m.def("make_engine", &make_engine);

    m.def("unit_rows", [](In<double> f) {
        Index n = 0;
        const double* a = rows3(f, "f", n);
        Out out = new_array({size_t(n), 3});
        npoint::BadRow bad;
        {
            nb::gil_scoped_release release;
            bad = npoint::unit_rows(a, n, out.data());
        }
        return nb::make_tuple(out, bad.row, int(bad.issue));
    });

    m.def("data_matrix", [](In<double> f1, In<double> f2, nb::object w_obj) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        In<double> w_arr;
        const double* w = optional_weights(w_obj, n, w_arr);
        Out C = new_array({9, 9});
        npoint::DataMatrix dm;
        {
            nb::gil_scoped_release release;
            dm = npoint::data_matrix(a, b, w, n);
        }
        Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>>(C.data()) = dm.C;
        return nb::make_tuple(C, dm.W, dm.norm_bound());
    }, "f1"_a, "f2"_a, "w"_a.none());

    m.def("validate", [](In<double> f1, In<double> f2, nb::object w_obj) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        In<double> w_arr;
        const double* w = optional_weights(w_obj, n, w_arr);
        Out g1 = new_array({size_t(n), 3}), g2 = new_array({size_t(n), 3});
        int code = 0;
        Index row = -1;
        {
            nb::gil_scoped_release release;
            npoint::BadRow b1 = npoint::unit_rows(a, n, g1.data());
            npoint::BadRow b2 = b1.ok() ? npoint::unit_rows(b, n, g2.data()) : npoint::BadRow{};
            if (!b1.ok()) {
                code = b1.issue == npoint::RowIssue::nonfinite ? 1 : 2;
                row = b1.row;
            } else if (!b2.ok()) {
                code = b2.issue == npoint::RowIssue::nonfinite ? 3 : 4;
                row = b2.row;
            } else {
                code = int(npoint::check_weights(w, n, row));
            }
        }
        return nb::make_tuple(g1, g2, code, row);
    }, "f1"_a, "f2"_a, "w"_a.none());

    m.def("decompose", [](In<double> f1, In<double> f2, In<double> E) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        const npoint::Mat3 Em = mat3(E, "E");
        npoint::Cheirality ch;
        {
            nb::gil_scoped_release release;
            npoint::Mat3 R;
            npoint::Vec3 t;
            npoint::first_factorisation(Em, R, t);
            ch = npoint::choose_cheirality(a, b, n, R, t);
        }
        Out Ro = new_array({3, 3}), to = new_array({3});
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Ro.data()) = ch.R;
        Eigen::Map<npoint::Vec3>(to.data()) = ch.t;
        return nb::make_tuple(Ro, to, ch.in_front);
    });

    m.def("cheirality", [](In<double> f1, In<double> f2, In<double> R, In<double> t) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        const npoint::Mat3 Rm = mat3(R, "R");
        const npoint::Vec3 tv = vec3(t, "t");
        npoint::Cheirality ch;
        Index here = 0;
        {
            nb::gil_scoped_release release;
            ch = npoint::choose_cheirality(a, b, n, Rm, tv);
            here = npoint::count_in_front(a, b, n, Rm, tv);
        }
        Out Ro = new_array({3, 3}), to = new_array({3});
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Ro.data()) = ch.R;
        Eigen::Map<npoint::Vec3>(to.data()) = ch.t;
        return nb::make_tuple(Ro, to, ch.in_front, here);
    });

    m.def("pure_rotation_statistic", [](In<double> f1, In<double> f2, In<double> R) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        const npoint::Mat3 Rm = mat3(R, "R");
        nb::gil_scoped_release release;
        return npoint::pure_rotation_statistic(a, b, n, Rm);
    });

    m.def("residuals", [](In<double> f1, In<double> f2, In<double> E) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        const npoint::Mat3 Em = mat3(E, "E");
        Out r = new_array({size_t(n)});
        double* pr = r.data();
        {
            nb::gil_scoped_release release;
            for (Index i = 0; i < n; ++i) pr[i] = npoint::residual(a, b, i, Em);
        }
        return r;
    });

    m.def("gnc_step", [](In<double> f1, In<double> f2, In<double> w, In<double> R, In<double> t,
                         int max_iter, int max_retries) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        require(w.ndim() == 1 && Index(w.shape(0)) == n, "w must have shape (N,)");
        const npoint::Mat3 Rm = mat3(R, "R");
        const npoint::Vec3 tv = vec3(t, "t");
        Out Ro = new_array({3, 3}), to = new_array({3}), r = new_array({size_t(n)});
        bool ok = false;
        {
            nb::gil_scoped_release release;
            npoint::GncStep st = npoint::gnc_step(a, b, w.data(), n, Rm, tv, max_iter, max_retries,
                                                  r.data());
            ok = st.ok;
            Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Ro.data()) = st.R;
            Eigen::Map<npoint::Vec3>(to.data()) = st.t;
        }
        return nb::make_tuple(Ro, to, r, ok);
    });

    m.def("loss_weights", [](int loss, In<double> r, double tau) {
        require(r.ndim() == 1, "r must be a vector");
        require(loss >= 0 && loss <= 7, "unknown loss");
        require(tau > 0 && std::isfinite(tau), "tau must be a positive number");
        const size_t n = r.shape(0);
        Out w = new_array({n});
        for (size_t i = 0; i < n; ++i)
            w.data()[i] = npoint::loss_weight(npoint::Loss(loss), r.data()[i], tau);
        return w;
    });

    m.def("sampson_errors", [](In<double> f1, In<double> f2, In<double> E) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        const npoint::Mat3 Em = mat3(E, "E");
        Out e = new_array({size_t(n)});
        double* pe = e.data();
        {
            nb::gil_scoped_release release;
            for (Index i = 0; i < n; ++i) pe[i] = std::sqrt(npoint::sampson2(a, b, i, Em));
        }
        return e;
    });

    m.def("gnc", [](In<double> f1, In<double> f2, nb::object prior_obj, In<double> w_in,
                    In<double> R, In<double> t, int loss, int residual, int objective,
                    double tau_start, double tau_min, double decay, int max_iter, int inner_iter,
                    int max_retries, double inlier_weight, bool weights_from_start) {
        Index n = 0;
        const auto [a, b] = rows3_pair(f1, f2, n);
        require(w_in.ndim() == 1 && Index(w_in.shape(0)) == n, "w must have shape (N,)");
        In<double> prior_arr;
        const double* prior = nullptr;
        if (!prior_obj.is_none()) {
            prior_arr = nb::cast<In<double>>(prior_obj);
            require(Index(prior_arr.shape(0)) == n, "prior weights must have N entries");
            prior = prior_arr.data();
        }
        npoint::GncOptions o;
        o.loss = npoint::Loss(loss);
        o.residual = npoint::Residual(residual);
        o.objective = npoint::Objective(objective);
        o.tau_start = tau_start;
        o.tau_min = tau_min;
        o.decay = decay;
        o.max_iter = max_iter;
        o.inner_iter = inner_iter;
        o.max_retries = max_retries;
        o.inlier_weight = inlier_weight;
        o.weights_from_start = weights_from_start;
        const npoint::Mat3 Rm = mat3(R, "R");
        const npoint::Vec3 tv = vec3(t, "t");
        Out w = new_array({size_t(n)});
        std::copy(w_in.data(), w_in.data() + n, w.data());
        npoint::GncResult r;
        {
            nb::gil_scoped_release release;
            r = npoint::gnc(a, b, prior, n, Rm, tv, o, w.data());
        }
        Out Ro = new_array({3, 3}), to = new_array({3}),
            hist = new_array({r.history.size(), 4});
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Ro.data()) = r.R;
        Eigen::Map<npoint::Vec3>(to.data()) = r.t;
        for (size_t k = 0; k < r.history.size(); ++k) {
            const auto& h = r.history[k];
            double* row = hist.data() + 4 * k;
            row[0] = h.tau2;
            row[1] = h.cost;
            row[2] = double(h.inliers);
            row[3] = h.weight_change;
        }
        return nb::make_tuple(Ro, to, w, r.iterations, r.converged, hist);
        }, "f1"_a, "f2"_a, "prior"_a.none(), "w"_a, "R"_a, "t"_a, "loss"_a, "residual"_a,
       "objective"_a, "tau_start"_a, "tau_min"_a, "decay"_a, "max_iter"_a, "inner_iter"_a,
       "max_retries"_a, "inlier_weight"_a, "weights_from_start"_a);

    m.def("derivatives", [](In<double> C, In<double> R, In<double> t) {
        // f, g, H of the Newton step at (R, t) and the tangent basis b₁, b₂ they refer to
        const npoint::Mat9 Cm = mat9(C, "C");
        const npoint::Mat3 Rm = mat3(R, "R");
        const npoint::Vec3 tv = vec3(t, "t").normalized();
        const npoint::StartFactor sf = npoint::start_factor(Cm);
        const npoint::Mat9& L = sf.L;
        npoint::Vec3 b1, b2;
        npoint::tangent_basis(tv, b1, b2);
        npoint::Vec5 g;
        npoint::Mat5 H;
        npoint::derivatives(L, Rm, tv, b1, b2, g, H);
        Out go = new_array({5}), Ho = new_array({5, 5}), bo = new_array({2, 3});
        Eigen::Map<npoint::Vec5>(go.data()) = g;
        Eigen::Map<Eigen::Matrix<double, 5, 5, Eigen::RowMajor>>(Ho.data()) = H;
        for (int i = 0; i < 3; ++i) {
            bo.data()[i] = b1(i);
            bo.data()[3 + i] = b2(i);
        }
        const double f = npoint::cost_L(L, Rm, tv) -
                         sf.offset * npoint::vec_rm(npoint::skew(tv) * Rm).squaredNorm();
        return nb::make_tuple(f, go, Ho, bo);
    });

    m.def("start_factor", [](In<double> C) {
        // (L, offset, v0) of the 8-point start and Newton's cost (newton.hpp)
        const npoint::Mat9 Cm = mat9(C, "C");
        const npoint::StartFactor sf = npoint::start_factor(Cm);
        Out L = new_array({9, 9}), v = new_array({9});
        Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>>(L.data()) = sf.L;
        Eigen::Map<npoint::Vec9>(v.data()) = sf.v0;
        return nb::make_tuple(L, sf.offset, v);
    });

    m.def("ulp_bounds", [](In<double> x) {
        // (up(x), down(x)) elementwise: the one-ulp roundings of the error analysis (common.hpp)
        require(x.ndim() == 1, "x must be a vector");
        const size_t n = x.shape(0);
        Out u = new_array({n}), d = new_array({n});
        for (size_t i = 0; i < n; ++i) {
            u.data()[i] = npoint::up(x.data()[i]);
            d.data()[i] = npoint::down(x.data()[i]);
        }
        return nb::make_tuple(u, d);
    });

    m.def("min_eig_estimate", [](In<double> S) {
        // (passes the Cholesky test, estimate from above of λ_min) for an 8×8 S (linalg.hpp)
        require(S.ndim() == 2 && S.shape(0) == 8 && S.shape(1) == 8, "S must be (8, 8)");
        const Eigen::Matrix<double, 8, 8> Sm =
            Eigen::Map<const Eigen::Matrix<double, 8, 8, Eigen::RowMajor>>(S.data());
        double lmin = 0.0;
        const bool ok = npoint::min_eig_estimate_pd(Sm, lmin);
        return nb::make_tuple(ok, lmin);
    });

    m.def("refine", [](In<double> C, In<double> R, In<double> t, int max_iter, double grad_tol,
                       int max_retries) {
        const npoint::Mat9 Cm = mat9(C, "C");
        const npoint::Mat3 Rm = mat3(R, "R");
        const npoint::Vec3 tv = vec3(t, "t");
        npoint::NewtonResult r;
        {
            nb::gil_scoped_release release;
            const npoint::StartFactor sf = npoint::start_factor(Cm);
            r = npoint::refine(sf.L, Rm, tv, {max_iter, grad_tol, max_retries}, sf.offset);
        }
        Out Ro = new_array({3, 3}), to = new_array({3});
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Ro.data()) = r.R;
        Eigen::Map<npoint::Vec3>(to.data()) = r.t;
        return nb::make_tuple(Ro, to, r.cost, r.initial_cost, r.iterations, r.gradient_norm,
                              r.converged);
    });
}
