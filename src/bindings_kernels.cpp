// Python bindings of the single kernels of the compiled core (npoint._core): row
// normalisation and validation, C of Eq. (9)/(13), cheirality, residuals, the Newton step and
// its factor, the GNC round and loss weights, Sampson errors, and the small numerical helpers
// the tests check. Kept apart from the solve pipeline (bindings.cpp) so that the two compile in
// parallel: each translation unit including the core's headers instantiates them anew.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include "bindings_common.hpp"
#include "npoint_core/gnc.hpp"
#include "npoint_core/rows.hpp"

namespace nb = nanobind;
using npoint::Index;

namespace {

template <class T>
using In = npoint::py::InArray<T>;
using Out = npoint::py::OutArray<double>;
using npoint::py::mat3;
using npoint::py::mat9;
using npoint::py::new_array;
using npoint::py::optional_weights;
using npoint::py::require;
using npoint::py::rows3;
using npoint::py::rows3_pair;
using npoint::py::vec3;

// row(a, b, i, E) for every row i of (f1, f2), as an (N,) array (the GIL released).
template <class Row>
Out per_row(const In<double>& f1, const In<double>& f2, const In<double>& E, Row row) {
    Index n = 0;
    const auto [a, b] = rows3_pair(f1, f2, n);
    const npoint::Mat3 Em = mat3(E, "E");
    Out out = new_array({size_t(n)});
    double* po = out.data();
    {
        nb::gil_scoped_release release;
        for (Index i = 0; i < n; ++i) po[i] = row(a, b, i, Em);
    }
    return out;
}

}  // namespace

void register_kernels(nb::module_& m) {
    using namespace nb::literals;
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
        return per_row(f1, f2, E, [](const double* a, const double* b, Index i,
                                     const npoint::Mat3& Em) {
            return npoint::residual(a, b, i, Em);
        });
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
        return per_row(f1, f2, E, [](const double* a, const double* b, Index i,
                                     const npoint::Mat3& Em) {
            return std::sqrt(npoint::sampson2(a, b, i, Em));
        });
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

    m.def("min_eigenvalue_small", [](In<double> S) {
        // λ_min of a symmetric n×n S, n ≤ 8, by the cyclic Jacobi method (linalg.hpp)
        require(S.ndim() == 2 && S.shape(0) == S.shape(1) && S.shape(0) >= 1 && S.shape(0) <= 8,
                "S must be square, 1×1 to 8×8");
        return npoint::min_eigenvalue_small(S.data(), static_cast<int>(S.shape(0)));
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
