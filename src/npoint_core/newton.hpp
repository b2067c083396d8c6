// Local minimisation of the algebraic error eᵀCe (Eq. (7)) on SO(3) × S²: damped Newton.
#pragma once

#include "geometry.hpp"

#include <array>

namespace npoint {

struct NewtonOptions {
    int max_iter = 100;
    double grad_tol = 1e-15;  // on the Riemannian gradient of eᵀ(C / tr C)e
    int max_retries = 40;     // damping increases per iteration
};

struct NewtonResult {
    Mat3 R;
    Vec3 t;
    double cost = 0.0;
    double initial_cost = 0.0;
    int iterations = 0;
    double gradient_norm = 0.0;
    bool converged = false;
};

// L with LᵀL = C (9×9): ‖L e‖² evaluates eᵀCe to relative, not absolute, precision.
inline Mat9 factor(const Eig9& eig) {
    const Vec9 s = eig.values.cwiseMax(0.0).cwiseSqrt();
    return s.asDiagonal() * eig.vectors.transpose();
}

// The factor of Newton's cost and the 8-point start from a scaled C (tr C ≈ 1), without the
// eigendecomposition where possible: L = Gᵀ for the Cholesky factor G Gᵀ = C + εI,
// ε = 2⁻⁴³ tr C (it exists for the rank-8 C of exact data; on the essential manifold
// ‖e‖² = 2, so ε adds the constant 2ε to the cost: same minimiser, same steps), and the
// eigenvector of C's smallest eigenvalue by inverse iteration with G (C + εI has C's
// eigenvectors). When the iteration has not settled within `max_iter` steps — the ratio of the
// two smallest eigenvalues above ~0.45 — or G does not exist, the eigendecomposition gives both
// (offset 0).
struct StartFactor {
    Mat9 L;              // LᵀL = C + offset·I
    double offset = 0.0;
    Vec9 v0;             // unit eigenvector of the smallest eigenvalue of C
};

inline StartFactor start_factor(const Mat9& C, int max_iter = 40) {
    StartFactor out;
    const double eps = std::ldexp(C.trace(), -43);
    Mat9 G;
    if (cholesky(C + eps * Mat9::Identity(), G)) {
        const Mat9 Gi = lower_inverse(G);  // (C + εI)⁻¹ = Giᵀ Gi
        Vec9 x;
        for (int i = 0; i < 9; ++i) x(i) = 1.0 + 0.37 * i;
        x.normalize();
        for (int k = 0; k < max_iter; ++k) {
            Vec9 y = (Gi.transpose() * (Gi * x)).normalized();
            if (y.dot(x) < 0.0) y = -y;
            const double d = (y - x).norm();
            x = y;
            if (d < 1e-14) {
                out.L = G.transpose();
                out.offset = eps;
                out.v0 = x;
                return out;
            }
        }
    }
    const Eig9 eig = eig9(C);
    out.L = factor(eig);
    out.v0 = eig.vectors.col(0);
    return out;
}

inline double cost_L(const Mat9& L, const Mat3& R, const Vec3& t) {
    return (L * vec_rm(skew(t) * R)).squaredNorm();
}

namespace detail {

inline const Mat3& generator(int a) {
    static const Mat3 G[3] = {skew(Vec3::UnitX()), skew(Vec3::UnitY()), skew(Vec3::UnitZ())};
    return G[a];
}

}  // namespace detail

// Gradient g and Hessian H of f(ω, δ) = ‖L vec(E(ω, δ))‖² at 0, for
// E(ω, δ) = [t(δ)]× R exp([ω]×), t(δ) = normalise(t + δ₁b₁ + δ₂b₂): with J = ∂vec E (9×5) and
// T_ab = ∂²vec E/∂ξₐ∂ξ_b (∂t/∂δⱼ = bⱼ, ∂²t/∂δᵢ∂δⱼ = −δᵢⱼ t at 0),
// g = 2 (LJ)ᵀ L e and H = 2 (LJ)ᵀ(LJ) + 2 Σ T_ab · LᵀL e.
inline void derivatives(const Mat9& L, const Mat3& R, const Vec3& t, const Vec3& b1,
                        const Vec3& b2, Vec5& g, Mat5& H) {
    static const auto sym = [] {
        std::array<Mat3, 9> s;
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b)
                s[3 * a + b] = 0.5 * (detail::generator(a) * detail::generator(b) +
                                      detail::generator(b) * detail::generator(a));
        return s;
    }();
    const Mat3 TR = skew(t) * R;
    const Mat3 Bx1 = skew(b1) * R, Bx2 = skew(b2) * R;
    Mat95 J;
    for (int a = 0; a < 3; ++a) J.col(a) = vec_rm(TR * detail::generator(a));
    J.col(3) = vec_rm(Bx1);
    J.col(4) = vec_rm(Bx2);
    const Vec9 e = vec_rm(TR);
    const Vec9 r = L * e;
    const Eigen::Matrix<double, 9, 5> LJ = L * J;
    const Vec9 Ce = L.transpose() * r;
    g = 2.0 * LJ.transpose() * r;
    H = 2.0 * LJ.transpose() * LJ;
    // + 2 T_ab·Ce with T_ab = vec(X·S) (X = TR, Bx1, Bx2; S = sym_ab or a generator):
    // vec(X·S)·vec(M) = ⟨S, XᵀM⟩ for M = mat(Ce), so three 3×3 products serve all 25 terms;
    // T_33 = T_44 = −e, T_34 = 0
    const Mat3 M = unvec_rm(Ce);
    const Mat3 G0 = TR.transpose() * M, G1 = Bx1.transpose() * M, G2 = Bx2.transpose() * M;
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) H(a, b) += 2.0 * sym[3 * a + b].cwiseProduct(G0).sum();
        const double h3 = 2.0 * detail::generator(a).cwiseProduct(G1).sum();
        const double h4 = 2.0 * detail::generator(a).cwiseProduct(G2).sum();
        H(3, a) += h3;
        H(a, 3) += h3;
        H(4, a) += h4;
        H(a, 4) += h4;
    }
    const double eCe = e.dot(Ce);
    H(3, 3) -= 2.0 * eCe;
    H(4, 4) -= 2.0 * eCe;
}

// Damped Newton (Levenberg–Marquardt safeguarding of the exact Hessian of the pulled-back
// cost) from (R, t): R ← R exp([ω]×), t ← normalise(t + Bδ), B an orthonormal basis of the
// tangent plane at t. Never returns a higher cost. `L` is the factor of C (scaled so that
// tr C ≈ 1 for grad_tol to be meaningful). Near the minimiser f is flat to rounding; a small
// undamped step is accepted when it does not raise f beyond that noise (64·2⁻⁵² relative).
// `offset`: LᵀL = C + offset·I (start_factor); the costs reported are those of C, to the
// rounding of the factor (~1e-16·tr C absolute: a noise-free start reports ~1e-16, not ~1e-30;
// the certificate's cost comes from the residuals, verdict.hpp).
inline NewtonResult refine(const Mat9& L, Mat3 R, Vec3 t, const NewtonOptions& opt,
                           double offset = 0.0) {
    constexpr double eps = 2.0 * kU;
    t /= t.norm();
    double f = cost_L(L, R, t);
    const double f0 = f - offset * vec_rm(skew(t) * R).squaredNorm();  // eᵀCe at the start
    const double scale = std::max(L.squaredNorm(), 1e-300);  // tr(LᵀL)
    double mu = 0.0, g_norm = std::numeric_limits<double>::infinity();
    int it = 0;
    bool converged = false;
    while (it < opt.max_iter) {
        ++it;
        Vec3 b1, b2;
        tangent_basis(t, b1, b2);
        Vec5 g;
        Mat5 H;
        derivatives(L, R, t, b1, b2, g, H);
        g_norm = g.norm();
        if (g_norm <= opt.grad_tol) {
            converged = true;
            break;
        }
        // indefinite H: shift to λ_min(H + μI) ≥ 1e-12·scale (eigenvalues only when the
        // cheap Cholesky test fails)
        Mat5 LH;
        if (!cholesky(H - 1e-12 * scale * Mat5::Identity(), LH)) {
            const double lam_min = min_eig(H);
            if (lam_min < 1e-12 * scale) mu = std::max(mu, 1e-12 * scale - 2.0 * lam_min);
        }
        bool improved = false;
        Vec5 step = Vec5::Zero();
        Mat3 R_new = R;
        Vec3 t_new = t;
        double f_new = f;
        for (int k = 0; k < opt.max_retries; ++k) {
            const Mat5 Hm = H + mu * Mat5::Identity();
            step = cholesky(Hm, LH) ? cholesky_solve(LH, Vec5(-g))  // H + μI ≻ 0 up to rounding
                                    : Vec5(lu_solve(Hm, -g));
            R_new = R * so3_exp(step.head<3>());
            t_new = (t + step(3) * b1 + step(4) * b2).normalized();
            f_new = cost_L(L, R_new, t_new);
            const bool small = step.norm() < 1e-6;
            const bool noise_ok = mu == 0.0 && small && f_new <= f * (1.0 + 64.0 * eps);
            if (f_new <= f || noise_ok) {
                improved = true;
                break;
            }
            mu = std::max(10.0 * mu, 1e-10 * scale);
        }
        if (!improved) {  // no decrease is representable: f is at its floating-point floor
            converged = true;
            break;
        }
        R = R_new;
        t = t_new;
        f = f_new;
        mu *= 0.1;
        if (step.norm() < 1e-13) {
            converged = true;
            break;
        }
    }
    const Svd3 svd = svd3(R);
    R = svd.U * svd.V.transpose();
    const double f1 = cost_L(L, R, t) - offset * vec_rm(skew(t) * R).squaredNorm();
    NewtonResult out{R, t, std::max(f1, 0.0), std::max(f0, 0.0), it, g_norm, converged};
    return out;
}

}  // namespace npoint
