// The common route of npoint.solve for one problem, and a batch of problems on threads:
// unit rows → C (Eq. (9)/(13)) → start (8-point, a given pose, or the second eigenvector) →
// damped Newton → multipliers of the adjugate relaxation → cheirality → rigorous verdict.
#pragma once

#include "newton.hpp"
#include "rows.hpp"
#include "verdict.hpp"

#include <algorithm>
#include <atomic>
#include <thread>

namespace npoint {

enum class Start : int { eight_point = 0, given = 1, second_eigenvector = 2 };

struct SolveOptions {
    NewtonOptions newton;
    SearchOptions search;
    Tolerance tol;            // tol.abs < 0: automatic, capped by tolerance_abs_cap
    bool certify = true;
    Start start = Start::eight_point;
};

struct ProblemResult {
    InputError error = InputError::none;
    Index error_row = -1;   // the offending row, or the count of positive weights (too_few)
    Mat3 R = Mat3::Identity();
    Vec3 t = Vec3::UnitZ();
    Multipliers mult;
    NewtonResult newton;
    Verdict verdict;
    int scale_exp = 0;
    double W = 0.0;
    Index in_front = 0;
    double pure_rotation = 0.0;
};

// The cap of the automatic absolute tolerance, in cost units: 1e-12 · Σᵢ min(wᵢ, w_med), w_med
// the median positive weight. For equal weights 1e-12 · Σw (a mean squared residual of 1e-12);
// clipping at the median keeps a few very large weights from inflating it (rigour.md §5).
inline double tolerance_abs_cap(const double* w, Index n) {
    if (!w) return 1e-12 * static_cast<double>(n);
    std::vector<double> pos;
    pos.reserve(n);
    for (Index i = 0; i < n; ++i)
        if (w[i] > 0.0) pos.push_back(w[i]);
    if (pos.empty()) return 0.0;
    auto mid = pos.begin() + pos.size() / 2;
    std::nth_element(pos.begin(), mid, pos.end());
    const double med = *mid;
    double s = 0.0;
    for (double x : pos) s += std::min(x, med);
    return 1e-12 * s;
}

struct Workspace {
    std::vector<double> g1, g2;
};

inline ProblemResult solve_one(const AdjugateConstants& c, const double* f1, const double* f2,
                               const double* w, Index n, const Mat3* R0, const Vec3* t0,
                               const SolveOptions& opt, Workspace& ws) {
    ProblemResult out;
    const double *g1 = nullptr, *g2 = nullptr;
    BadRow b1 = unit_rows_view(f1, n, ws.g1, g1);
    if (!b1.ok()) {
        out.error = b1.issue == RowIssue::nonfinite ? InputError::f1_nonfinite : InputError::f1_zero;
        out.error_row = b1.row;
        return out;
    }
    BadRow b2 = unit_rows_view(f2, n, ws.g2, g2);
    if (!b2.ok()) {
        out.error = b2.issue == RowIssue::nonfinite ? InputError::f2_nonfinite : InputError::f2_zero;
        out.error_row = b2.row;
        return out;
    }
    out.error = check_weights(w, n, out.error_row);
    if (out.error != InputError::none) return out;
    const DataMatrix dm = data_matrix(g1, g2, w, n);
    out.W = dm.W;
    out.scale_exp = std::ilogb(dm.C.trace());
    const Mat9 Cs = dm.C * std::ldexp(1.0, -out.scale_exp);
    const StartFactor sf = start_factor(Cs);
    Mat3 R;
    Vec3 t;
    if (opt.start == Start::given && R0 && t0) {
        R = *R0;
        t = *t0 / t0->norm();
    } else if (opt.start == Start::second_eigenvector) {
        // project to the manifold first (its SVD may not be (1, 1, 0))
        const Svd3 svd = svd3(unvec_rm(Vec9(eig9(Cs).vectors.col(1))));
        first_factorisation(svd.U * Vec3(1.0, 1.0, 0.0).asDiagonal() * svd.V.transpose(), R, t);
    } else {
        first_factorisation(unvec_rm(sf.v0), R, t);
    }
    out.newton = refine(sf.L, R, t, opt.newton, sf.offset);
    const Cheirality ch = choose_cheirality(g1, g2, n, out.newton.R, out.newton.t);
    out.R = ch.R;
    out.t = ch.t;
    out.in_front = ch.in_front;
    out.pure_rotation = pure_rotation_statistic(g1, g2, n, out.R);
    const UpperBound ub = upper_bound(g1, g2, w, n, dm, out.R, out.t);
    out.verdict.cost = ub.cost;
    if (opt.certify) {
        out.mult = AdjugateSearch(c).run(Cs, out.newton.R, out.newton.t, opt.search);
        Tolerance tol = opt.tol;
        if (tol.abs < 0.0) tol.abs_cap = tolerance_abs_cap(w, n);
        out.verdict = verdict(c, dm, out.scale_exp, out.mult.lam, out.mult.min_eig, ub, tol);
    }
    return out;
}

// Problems b = 0…B−1 are rows offsets[b]…offsets[b+1] of f1, f2, w; `init` (may be null) is
// per problem. `threads` workers take problems from a shared counter (order-independent
// results: every problem is computed the same way on any thread).
template <class Sink>
void solve_batch(const AdjugateConstants& c, const double* f1, const double* f2, const double* w,
                 const Index* offsets, Index B, const double* R0s, const double* t0s,
                 const bool* has_init, const SolveOptions& opt, int threads, Sink&& sink) {
    std::atomic<Index> next{0};
    auto work = [&]() {
        Workspace ws;
        for (Index b = next++; b < B; b = next++) {
            const Index lo = offsets[b], hi = offsets[b + 1];
            SolveOptions o = opt;
            Mat3 R0;
            Vec3 t0;
            const bool given = has_init && has_init[b];
            if (given) {
                R0 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R0s + 9 * b);
                t0 = Eigen::Map<const Vec3>(t0s + 3 * b);
                o.start = Start::given;
            }
            sink(b, solve_one(c, f1 + 3 * lo, f2 + 3 * lo, w ? w + lo : nullptr, hi - lo,
                              given ? &R0 : nullptr, given ? &t0 : nullptr, o, ws));
        }
    };
    threads = static_cast<int>(std::max<Index>(1, std::min<Index>(threads, B)));
    if (threads == 1) {
        work();
        return;
    }
    std::vector<std::thread> pool;
    for (int i = 0; i < threads; ++i) pool.emplace_back(work);
    for (auto& th : pool) th.join();
}

}  // namespace npoint
