// Small dense decompositions. The Eigen decompositions are compiled once, in src/linalg.cpp
// (each fixed-size instantiation of an Eigen solver costs seconds of compile time); the
// Cholesky factorisation is written out because Rump's test (verdict.hpp) is a statement
// about the plain floating-point algorithm.
#pragma once

#include "common.hpp"

namespace npoint {

struct Svd3 {
    Mat3 U;
    Vec3 s;  // descending
    Mat3 V;  // A = U diag(s) Vᵀ
};

Svd3 svd3(const Mat3& A);

struct Eig9 {
    Vec9 values;   // ascending
    Mat9 vectors;  // columns
};

Eig9 eig9(const Mat9& C);

// Smallest eigenvalue of a symmetric matrix.
double min_eigenvalue(const Eigen::MatrixXd& S);

// x with A x = b (LU with partial pivoting).
Eigen::VectorXd lu_solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b);

// x with A x = b for symmetric A (LDLᵀ with pivoting, Eigen's LDLT).
Eigen::VectorXd ldlt_solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b);

// The least-squares solution of A x = b (m ≥ n) by Householder QR.
Eigen::VectorXd qr_solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b);

// For an m×k matrix M (k < m): the last m − k columns of Q in the Householder QR M = QR, an
// orthonormal basis of the null space of Mᵀ.
Eigen::MatrixXd qr_null_space(const Eigen::MatrixXd& M);

// The upper Hessenberg matrix H = QᵀAQ of a square A (Householder reduction).
Eigen::MatrixXd hessenberg(const Eigen::MatrixXd& A);

// Smallest eigenvalue of a symmetric n×n matrix (row-major `a`, 1 ≤ n ≤ 8) by the cyclic
// Jacobi method (Golub & Van Loan, Algorithm 8.5.3): no allocation and little code. Error
// ≲ 10·n·u·‖S‖_F; NaN in, NaN out.
double min_eigenvalue_small(const double* a, int n);

// λ_min of a symmetric matrix: it steers searches (Newton's damping, the multiplier search);
// no bound is ever taken from it. Up to 5×5 (Newton's Hessian, the search's a-block) by Jacobi:
// warm ~15 % slower than Eigen's tridiagonal QR (1.36 against 1.17 µs), but without its heap
// allocations and ~10 KB of code fetched cold; larger (the 8×8 e-block) by Eigen, where Jacobi
// is 1.8× slower warm (docs/notes/speed.md).
template <class M>
double min_eig(const M& S) {
    constexpr int n = M::RowsAtCompileTime;
    if constexpr (n != Eigen::Dynamic && n <= 5) {
        const Eigen::Matrix<double, n, n, n == 1 ? Eigen::ColMajor : Eigen::RowMajor> a = S;
        return min_eigenvalue_small(a.data(), n);
    } else {
        return min_eigenvalue(Eigen::MatrixXd(S));
    }
}

// L Lᵀ = S (lower L), the textbook algorithm (Higham, Algorithm 10.2); false when a pivot is
// not > 0, i.e. S is not numerically positive definite.
template <class M>
bool cholesky(const Eigen::MatrixBase<M>& S_in, typename M::PlainObject& L) {
    const typename M::PlainObject S = S_in;
    const int n = static_cast<int>(S.rows());
    L.setZero();
    for (int j = 0; j < n; ++j) {
        double d = S(j, j);
        for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
        if (!(d > 0.0)) return false;
        L(j, j) = std::sqrt(d);
        for (int i = j + 1; i < n; ++i) {
            double s = S(i, j);
            for (int k = 0; k < j; ++k) s -= L(i, k) * L(j, k);
            L(i, j) = s / L(j, j);
        }
    }
    return true;
}

// x with L Lᵀ x = b.
template <class M, class V>
V cholesky_solve(const M& L, const V& b) {
    const int n = static_cast<int>(L.rows());
    V y = b, x = b;
    for (int i = 0; i < n; ++i) {
        double s = b(i);
        for (int k = 0; k < i; ++k) s -= L(i, k) * y(k);
        y(i) = s / L(i, i);
    }
    for (int i = n - 1; i >= 0; --i) {
        double s = y(i);
        for (int k = i + 1; k < n; ++k) s -= L(k, i) * x(k);
        x(i) = s / L(i, i);
    }
    return x;
}

// L⁻¹ for lower-triangular L with a non-zero diagonal (forward substitution on I): inverse
// iterations and the barrier's S⁻¹ = L⁻ᵀL⁻¹ (search steps only, never part of a bound).
template <class M>
M lower_inverse(const M& L) {
    const int n = static_cast<int>(L.rows());
    M X = M::Zero();
    for (int i = 0; i < n; ++i) {
        const double r = 1.0 / L(i, i);
        X(i, i) = r;
        for (int c = 0; c < i; ++c) {
            double s = 0.0;
            for (int k = c; k < i; ++k) s -= L(i, k) * X(k, c);
            X(i, c) = s * r;
        }
    }
    return X;
}

// An estimate from above (up to rounding) of λ_min(S) for a symmetric S that passes the
// Cholesky test: the Rayleigh quotient after `iters` steps of inverse iteration from a fixed
// generic start (error ∝ (λ₁/λ₂)^(2·iters)). False, and no estimate, when the factorisation
// fails. It only steers the multiplier search (adjugate.hpp); no bound is ever taken from it.
template <class M>
bool min_eig_estimate_pd(const M& S, double& lmin, int iters = 4) {
    M L;
    if (!cholesky(S, L)) return false;
    const M Li = lower_inverse(L);  // S⁻¹ = Liᵀ Li
    using V = Eigen::Matrix<double, M::RowsAtCompileTime, 1>;
    V x;
    for (int i = 0; i < x.size(); ++i) x(i) = 1.0 + 0.37 * i;
    x.normalize();
    for (int k = 0; k < iters; ++k) x = (Li.transpose() * (Li * x)).normalized();
    lmin = x.dot(S * x);
    return true;
}

inline double det3(const Mat3& A) {
    return A(0, 0) * (A(1, 1) * A(2, 2) - A(1, 2) * A(2, 1)) -
           A(0, 1) * (A(1, 0) * A(2, 2) - A(1, 2) * A(2, 0)) +
           A(0, 2) * (A(1, 0) * A(2, 1) - A(1, 1) * A(2, 0));
}

}  // namespace npoint
