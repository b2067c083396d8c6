// Two-view geometry in the conventions of DESIGN.md: E = [t]× R, f1ᵀ E f2 = 0 (Eq. (6)).
#pragma once

#include "linalg.hpp"
#include "simd.hpp"

#include <type_traits>

namespace npoint {

// Rodrigues' formula exp([w]×).
inline Mat3 so3_exp(const Vec3& w) {
    const double th = w.norm();
    const Mat3 K = skew(w);
    const Mat3 K2 = K * K;
    if (th < 1e-8) return Mat3::Identity() + K + 0.5 * K2;
    return Mat3::Identity() + (std::sin(th) / th) * K + ((1.0 - std::cos(th)) / (th * th)) * K2;
}

// b₁, b₂ with [b₁, b₂, t] a right-handed orthonormal frame (t unit).
inline void tangent_basis(const Vec3& t, Vec3& b1, Vec3& b2) {
    const Vec3 a = std::fabs(t(0)) < 0.9 ? Vec3(1.0, 0.0, 0.0) : Vec3(0.0, 1.0, 0.0);
    b1 = t.cross(a).normalized();
    b2 = t.cross(b1);
}

// Nearest rotation (polar factor; det +1 enforced) of a 3×3 matrix.
inline Mat3 nearest_rotation(const Mat3& M) {
    const Svd3 svd = svd3(M);
    Mat3 U = svd.U;
    const Mat3 V = svd.V;
    if (det3(U * V.transpose()) < 0) U.col(2) = -U.col(2);
    return U * V.transpose();
}

// (R, t) with [t]× R ∝ ±E, ‖t‖ = 1: the first of the four factorisations of
// Hartley & Zisserman §9.6.2 (the others follow by t ↦ −t and R ↦ (2ttᵀ − I)R).
inline void first_factorisation(const Mat3& E, Mat3& R, Vec3& t) {
    const Svd3 svd = svd3(E);
    Mat3 U = svd.U, V = svd.V;
    if (det3(U) < 0) U = -U;
    if (det3(V) < 0) V = -V;
    Mat3 W;
    W << 0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0;
    R = U * W * V.transpose();
    t = U.col(2);
}

struct Cheirality {
    Mat3 R;
    Vec3 t;
    Index in_front = 0;
};

namespace detail {

// Row i of f (as a scalar) or rows i, i + 1 (as two lanes) for the row passes below: every row
// is computed by the same expressions, in a lane or alone.
template <class T>
inline T component(const double* f, Index i, int k);
template <>
inline double component<double>(const double* f, Index i, int k) { return f[3 * i + k]; }
template <>
inline simd::v2d component<simd::v2d>(const double* f, Index i, int k) {
    return simd::pair(f, i, k);
}

// x = f1ᵢ and g = R f2ᵢ (each entry the 3-term sum in index order; Eigen's product may add
// them in another order, so results can differ from an Eigen version by an ulp).
template <class T>
struct RowPair {
    T x[3], g[3];
    RowPair(const double* f1, const double* f2, Index i, const Mat3& R) {
        const T y[3] = {component<T>(f2, i, 0), component<T>(f2, i, 1), component<T>(f2, i, 2)};
        for (int k = 0; k < 3; ++k) {
            x[k] = component<T>(f1, i, k);
            g[k] = (R(k, 0) * y[0] + R(k, 1) * y[1]) + R(k, 2) * y[2];
        }
    }
};

template <class T>
inline T dot3(const T (&a)[3], const T (&b)[3]) { return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]; }
template <class T>
inline T dot3(const T (&a)[3], const Vec3& b) { return (a[0] * b(0) + a[1] * b(1)) + a[2] * b(2); }

inline Index as_count(bool b) { return b; }
inline simd::v2l as_count(simd::v2l mask) { return -mask; }  // −1 / 0 lanes → 1 / 0

// The four cheirality counts of the rows of `r` (choose_cheirality) added to `count`.
template <class T, class C>
inline void add_cheirality_counts(const RowPair<T>& r, const Vec3& t, C (&count)[4]) {
    const T a = dot3(r.x, r.x), cc = dot3(r.g, r.g), p = dot3(r.x, t), q = dot3(r.g, t);
    const T xg = dot3(r.x, r.g);
    const T bs[2] = {xg, 2.0 * p * q - xg};
    for (int k = 0; k < 2; ++k) {
        const T b = bs[k];
        const auto ok = a * cc - b * b > 1e-12;  // parallel rays: in front for neither
        const T d1 = cc * p - b * q, d2 = b * p - a * q;  // depths × det
        // branch-free counts (the signs are unpredictable at three of the four poses)
        count[2 * k] += as_count(ok & (d1 > 0.0) & (d2 > 0.0));
        count[2 * k + 1] += as_count(ok & (d1 < 0.0) & (d2 < 0.0));
    }
}

// ‖f1ᵢ × R f2ᵢ‖ of the rows of `r`.
template <class T>
inline T parallax_sine(const RowPair<T>& r) {
    const T c0 = r.x[1] * r.g[2] - r.x[2] * r.g[1];
    const T c1 = r.x[2] * r.g[0] - r.x[0] * r.g[2];
    const T c2 = r.x[0] * r.g[1] - r.x[1] * r.g[0];
    const T s = (c0 * c0 + c1 * c1) + c2 * c2;
    if constexpr (std::is_same_v<T, double>) return std::sqrt(s);
    else return T{std::sqrt(s[0]), std::sqrt(s[1])};
}

}  // namespace detail

// The four counts of choose_cheirality — points with positive midpoint depths in both views
// (the depths minimising ‖d₁f1 − d₂R'f2 − t'‖; parallel rays, det ≤ 1e-12, count as in front
// for neither) for (R, t), (R, −t), (HR, t), (HR, −t) — for unit t, two rows per step.
inline void cheirality_counts(const double* f1, const double* f2, Index n, const Mat3& R,
                              const Vec3& t, Index (&count)[4]) {
    simd::v2l lanes[4] = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
    Index i = 0;
    for (; i + 2 <= n; i += 2)
        detail::add_cheirality_counts(detail::RowPair<simd::v2d>(f1, f2, i, R), t, lanes);
    for (int k = 0; k < 4; ++k) count[k] = simd::sum(lanes[k]);
    if (i < n) detail::add_cheirality_counts(detail::RowPair<double>(f1, f2, i, R), t, count);
}

// Points in front of both cameras for (R, t) and for (R, −t) (the first two counts of
// cheirality_counts, the same arithmetic).
inline void count_in_front_pm(const double* f1, const double* f2, Index n, const Mat3& R,
                              const Vec3& t, Index& plus, Index& minus) {
    Index count[4];
    cheirality_counts(f1, f2, n, R, t / t.norm(), count);
    plus = count[0];
    minus = count[1];
}

inline Index count_in_front(const double* f1, const double* f2, Index n, const Mat3& R,
                            const Vec3& t) {
    Index plus, minus;
    count_in_front_pm(f1, f2, n, R, t, plus, minus);
    return plus;
}

// Step 6 of Algorithm 1 for the pose (R, t): of the four (R', t') with [t']×R' = ±[t]×R —
// (R, ±t), ((2ttᵀ − I)R, ±t) — the one with most points in front of both cameras (first
// in that order on ties). The twisted pair is formed from R directly, without an SVD, and all
// four are counted in one pass (two rows per step): for unit t the twisted ray g' = (2ttᵀ − I)g
// of g = R f2ᵢ has ‖g'‖ = ‖g‖, tᵀg' = tᵀg and xᵀg' = 2(xᵀt)(tᵀg) − xᵀg, so only xᵀg' changes.
inline Cheirality choose_cheirality(const double* f1, const double* f2, Index n, const Mat3& R,
                                    Vec3 t) {
    t /= t.norm();
    Index count[4];  // (R, t), (R, −t), (HR, t), (HR, −t)
    cheirality_counts(f1, f2, n, R, t, count);
    int best = 0;
    for (int k = 1; k < 4; ++k)
        if (count[k] > count[best]) best = k;
    const Mat3 H = 2.0 * t * t.transpose() - Mat3::Identity();
    return {best < 2 ? R : Mat3(H * R), best % 2 == 0 ? t : Vec3(-t), count[best]};
}

// Mean of ‖f1ᵢ × R f2ᵢ‖ (§4.1, §7.2.3; Kneip & Lynen's pure-rotation statistic): the even and
// the odd rows summed in two lanes.
inline double pure_rotation_statistic(const double* f1, const double* f2, Index n,
                                      const Mat3& R) {
    simd::v2d lanes = {0.0, 0.0};
    Index i = 0;
    for (; i + 2 <= n; i += 2) lanes += detail::parallax_sine(detail::RowPair<simd::v2d>(f1, f2, i, R));
    double s = simd::sum(lanes);
    if (i < n) s += detail::parallax_sine(detail::RowPair<double>(f1, f2, i, R));
    return n > 0 ? s / static_cast<double>(n) : 0.0;
}

// Algebraic residual f1ᵀ E f2 (Eq. (6)) of row i.
inline double residual(const double* f1, const double* f2, Index i, const Mat3& E) {
    const Vec3 x(f1[3 * i], f1[3 * i + 1], f1[3 * i + 2]);
    const Vec3 y(f2[3 * i], f2[3 * i + 1], f2[3 * i + 2]);
    return x.dot(E * y);
}

// The two parts of the squared Sampson error of the epipolar constraint on the unit sphere for
// unit bearings x = f1ᵢ, y = f2ᵢ: r² = (xᵀEy)² and the denominator
// d = ‖(I − xxᵀ)Ey‖² + ‖(I − yyᵀ)Eᵀx‖² = ‖Ey‖² + ‖Eᵀx‖² − 2r². Plain scalar arithmetic: this is
// the inner loop of the robust score (ransac.hpp).
inline void sampson_parts(const double* x, const double* y, const Mat3& E, double& r2, double& d) {
    const double a0 = E(0, 0) * y[0] + E(0, 1) * y[1] + E(0, 2) * y[2];  // E y
    const double a1 = E(1, 0) * y[0] + E(1, 1) * y[1] + E(1, 2) * y[2];
    const double a2 = E(2, 0) * y[0] + E(2, 1) * y[1] + E(2, 2) * y[2];
    const double b0 = E(0, 0) * x[0] + E(1, 0) * x[1] + E(2, 0) * x[2];  // Eᵀ x
    const double b1 = E(0, 1) * x[0] + E(1, 1) * x[1] + E(2, 1) * x[2];
    const double b2 = E(0, 2) * x[0] + E(1, 2) * x[1] + E(2, 2) * x[2];
    const double r = x[0] * a0 + x[1] * a1 + x[2] * a2;
    r2 = r * r;
    d = a0 * a0 + a1 * a1 + a2 * a2 + b0 * b0 + b1 * b1 + b2 * b2 - 2.0 * r2;
}

// Squared Sampson error of the epipolar constraint on the unit sphere: the first-order
// distance of (f1, f2) to f1ᵀEf2 = 0 in the tangent planes of the two bearings, r²/d
// (sampson_parts), in radians² (≈ pixels² / focal² for a pinhole camera near its principal
// point).
inline double sampson2(const double* f1, const double* f2, Index i, const Mat3& E) {
    double r2, d;
    sampson_parts(f1 + 3 * i, f2 + 3 * i, E, r2, d);
    return d > 0.0 ? r2 / d : (r2 == 0.0 ? 0.0 : std::numeric_limits<double>::infinity());
}

}  // namespace npoint
