// The `adjugate` relaxation's multipliers at a local solution, found in a canonical frame.
//
// With U = [b₁, b₂, t] and V = Rᵀ[−b₂, b₁, t] (both right-handed), E = [t]×R = U diag(1,1,0) Vᵀ.
// The 23 constraints (EEᵀ = [t]×[t]×ᵀ, tᵀt = 1, EᵀE = [q]×[q]×ᵀ, qᵀq = 1, adj E = q tᵀ) are
// invariant under x = [e; t; q] ↦ M x, M = blkdiag(Uᵀ⊗Vᵀ, Uᵀ, Vᵀ), so at the canonical point
// x̃ = [vec D; e₃; e₃] the stationarity matrix, its pseudo-inverse, the 13-dimensional
// multiplier family and the complements of the known null vectors are constants (computed
// once, in Python, from npoint.formulations and passed in). Per problem only
// C̃ = (Uᵀ⊗Vᵀ) C (U⊗V) changes. The multipliers found there are mapped back to the original
// frame (Σ λᵢAᵢ = Mᵀ(Σ λ̃ᵢAᵢ)M, read off by the pseudo-inverse of [vec Aᵢ]), where the rigorous
// verdict (verdict.hpp) is taken: the frame only has to be good enough to find λ.
#pragma once

#include "geometry.hpp"

#include <algorithm>
#include <vector>

namespace npoint {

using Mat8 = Eigen::Matrix<double, 8, 8>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec23 = Eigen::Matrix<double, 23, 1>;

constexpr int kM = 23;   // constraints of the adjugate formulation
constexpr int kN = 15;   // its variables x = [e; t; q]

// Vectors and matrices over the multiplier family (k ≤ kM directions) and τ: dynamic size
// with inline storage, so that the search allocates nothing.
using VecK = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kM + 1, 1>;
using MatK = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kM + 1, kM + 1>;

struct Nonzero {
    int i, p, q;  // constraint i has entry a at (p, q) of its 15×15 matrix
    double a;
};

// Constants of the adjugate certificate (npoint/core.py builds them from the formulation).
struct AdjugateConstants {
    Eigen::Matrix<double, kM, 9> P9;          // pseudo-inverse of G restricted to C̃x̃ (e part)
    Eigen::MatrixXd NZ;                       // 23 × k: the reduced multiplier family
    Eigen::Matrix<double, 9, 8> We;           // complement of x̃_e
    Eigen::Matrix<double, 6, 5> Wa;           // complement of x̃_a
    std::vector<Mat8> Me;                     // k reduced e-directions
    std::vector<Eigen::Matrix<double, 5, 5>> Ma;
    Eigen::MatrixXd Ap;                       // k × 25: pseudo-inverse for the closed-form guess
    std::vector<Nonzero> Apinv;               // λ from vec(Σ λᵢAᵢ): λᵢ += a·S(p, q)
    std::vector<Nonzero> nonzeros;            // sparse Aᵢ (entries ±½, ±1: products are exact)
    int max_terms = 0;                        // most constraints touching one entry of Q
    Eigen::Matrix<double, kM, 1> b;
    double feasible_norm2 = 4.0;              // ‖x‖² on the feasible set
    int k() const { return static_cast<int>(NZ.cols()); }
};

// The constants from the row-major arrays npoint/core.py (engine) computes from the
// formulation: P9 (23 × 9), NZ (23 × k), We (9 × 8), Wa (6 × 5), Me (k × 8 × 8), Ma (k × 5 × 5),
// Ap (k × 25), Apinv (23 × 225), A (23 × 15 × 15), b (23).
inline AdjugateConstants make_adjugate_constants(const double* P9, const double* NZ, int k,
                                                 const double* We, const double* Wa,
                                                 const double* Me, const double* Ma,
                                                 const double* Ap, const double* Apinv,
                                                 const double* A, const double* b,
                                                 double feasible_norm2) {
    using RM = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    AdjugateConstants c;
    c.P9 = Eigen::Map<const RM>(P9, kM, 9);
    c.NZ = Eigen::Map<const RM>(NZ, kM, k);
    c.We = Eigen::Map<const RM>(We, 9, 8);
    c.Wa = Eigen::Map<const RM>(Wa, 6, 5);
    c.Ap = Eigen::Map<const RM>(Ap, k, 25);
    // the pseudo-inverse is sparse (222 of 5175 entries); the rest is rounding noise
    double top = 0.0;
    for (int i = 0; i < kM * 225; ++i) top = std::max(top, std::fabs(Apinv[i]));
    for (int i = 0; i < kM; ++i)
        for (int j = 0; j < 225; ++j)
            if (std::fabs(Apinv[225 * i + j]) > 1e-12 * top)
                c.Apinv.push_back({i, j / 15, j % 15, Apinv[225 * i + j]});
    for (int j = 0; j < k; ++j) {
        c.Me.push_back(Eigen::Map<const Eigen::Matrix<double, 8, 8, Eigen::RowMajor>>(Me + 64 * j));
        c.Ma.push_back(Eigen::Map<const Eigen::Matrix<double, 5, 5, Eigen::RowMajor>>(Ma + 25 * j));
    }
    int count[225] = {0};
    for (int i = 0; i < kM; ++i)
        for (int p = 0; p < kN; ++p)
            for (int q = 0; q < kN; ++q) {
                const double a = A[225 * i + 15 * p + q];
                if (a != 0.0) {
                    c.nonzeros.push_back({i, p, q, a});
                    ++count[15 * p + q];
                }
            }
    c.max_terms = *std::max_element(count, count + 225);
    c.b = Eigen::Map<const Eigen::Matrix<double, kM, 1>>(b);
    c.feasible_norm2 = feasible_norm2;
    return c;
}

struct SearchOptions {
    std::vector<double> guess_fractions{0.5, 0.25, 0.75, 0.1, 0.9, 0.05};
    int max_newton = 80;  // barrier Newton steps (~7 when it succeeds, docs/notes/speed.md)
};

enum class Search : int { closed_form = 0, barrier = 1, not_found = 2 };

struct Multipliers {
    Vec23 lam = Vec23::Zero();  // original frame, units of the scaled C (0 when not computed)
    double margin = 0.0;      // smallest eigenvalue of Q̃ on the complement of the null vectors
    double min_eig = 0.0;     // estimate of the smallest eigenvalue of Q̃: min(margin, 0)
    double stationarity = 0.0;
    Search status = Search::closed_form;
    int steps = 0;
};


// K = Uᵀ ⊗ Vᵀ in the row-major vec convention, and the canonical frame of (R, t).
inline void canonical_frame(const Mat3& R, const Vec3& t_in, Mat3& U, Mat3& V, Mat9& K) {
    const Vec3 t = t_in / t_in.norm();
    Vec3 b1, b2;
    tangent_basis(t, b1, b2);
    U.col(0) = b1;
    U.col(1) = b2;
    U.col(2) = t;
    Mat3 F;
    F.col(0) = -b2;
    F.col(1) = b1;
    F.col(2) = t;
    V = R.transpose() * F;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j) K(3 * a + b, 3 * i + j) = U(i, a) * V(j, b);
}

class AdjugateSearch {
  public:
    explicit AdjugateSearch(const AdjugateConstants& c) : c_(c) {}

    // Multipliers for the scaled data matrix Cs at the pose (R, t) (module comment).
    Multipliers run(const Mat9& Cs, const Mat3& R, const Vec3& t, const SearchOptions& opt) const {
        Mat3 U, V;
        Mat9 K;
        canonical_frame(R, t, U, V, K);
        Mat9 Ct = K * Cs * K.transpose();
        Ct = 0.5 * (Ct + Ct.transpose()).eval();
        const Vec9 g = Ct.col(0) + Ct.col(4);  // C̃ x̃ on the e part
        const Vec23 lam0 = c_.P9 * g;
        Mat9 Qe0;
        Mat6 Qa0;
        blocks(Ct, lam0, Qe0, Qa0);
        const Mat8 Ae0 = c_.We.transpose() * Qe0 * c_.We;
        const Eigen::Matrix<double, 5, 5> Aa0 = c_.Wa.transpose() * Qa0 * c_.Wa;
        const int k = c_.k();
        double m0 = 0.0;  // λ_min(Āe0), estimated when Āe0 ≻ 0 (it only aims the guess)
        if (!min_eig_estimate_pd(Ae0, m0)) m0 = min_eig(Ae0);
        VecK best_s = VecK::Zero(k);
        double best = -std::numeric_limits<double>::infinity();
        Multipliers out;
        out.status = Search::closed_form;
        Mat8 Le;
        Eigen::Matrix<double, 5, 5> La;
        if (m0 > 0.0) {
            for (double f : opt.guess_fractions) {
                const Eigen::Matrix<double, 5, 5> target =
                    Aa0 - f * m0 * Eigen::Matrix<double, 5, 5>::Identity();
                const VecK s =
                    c_.Ap * Eigen::Map<const Eigen::Matrix<double, 25, 1>>(target.data());
                Mat8 Se;
                Eigen::Matrix<double, 5, 5> Sa;
                reduced(Ae0, Aa0, s, Se, Sa);
                const bool pd_e = cholesky(Se, Le);
                if (pd_e && cholesky(Sa, La)) {
                    best = 0.0;
                    best_s = s;
                    break;
                }
                const double mn = pd_e ? min_eig(Sa) : block_min_eig(Se, Sa);
                if (mn > best) {
                    best = mn;
                    best_s = s;
                }
            }
        }
        if (best == -std::numeric_limits<double>::infinity())
            best = std::min(m0, min_eig(Aa0));
        if (!(best >= 0.0)) {
            int steps = 0;
            const VecK s = barrier(Ae0, Aa0, best_s, opt.max_newton, steps);
            Mat8 Se;
            Eigen::Matrix<double, 5, 5> Sa;
            reduced(Ae0, Aa0, s, Se, Sa);
            const double mn = block_min_eig(Se, Sa);
            if (mn > best) {
                best = mn;
                best_s = s;
            }
            out.status = best > 0.0 ? Search::barrier : Search::not_found;
            out.steps = steps;
        }
        const Vec23 lam_t = lam0 + c_.NZ * best_s;
        Mat9 Qe;
        Mat6 Qa;
        blocks(Ct, lam_t, Qe, Qa);
        // Q̃ ⪰ margin·I on the complement of the known null vectors (which it annihilates up
        // to the stationarity residual): min(margin, 0) estimates λ_min(Q̃)
        out.min_eig = std::min(best, 0.0);
        out.margin = best;
        Vec15 r;
        r.head<9>() = Qe.col(0) + Qe.col(4);
        r.tail<6>() = Qa.col(2) + Qa.col(5);
        out.stationarity = r.norm();
        out.lam = to_original_frame(lam_t, U, V, K);
        return out;
    }

    // λ with Σ λᵢAᵢ = Mᵀ(Σ λ̃ᵢAᵢ)M (M of the module comment).
    Vec23 to_original_frame(const Vec23& lam_t, const Mat3& U, const Mat3& V, const Mat9& K) const {
        Mat15 St;
        weighted_sum(lam_t, St);
        Mat6 Mt = Mat6::Zero();  // the (t, q) part of M
        Mt.topLeftCorner<3, 3>() = U.transpose();
        Mt.bottomRightCorner<3, 3>() = V.transpose();
        Mat15 S = Mat15::Zero();
        S.topLeftCorner<9, 9>() = K.transpose() * St.topLeftCorner<9, 9>() * K;
        S.bottomRightCorner<6, 6>() = Mt.transpose() * St.bottomRightCorner<6, 6>() * Mt;
        Vec23 lam = Vec23::Zero();
        for (const Nonzero& z : c_.Apinv) lam(z.i) += z.a * S(z.p, z.q);
        return lam;
    }

    // Σ λᵢAᵢ from the sparse Aᵢ.
    void weighted_sum(const Vec23& lam, Mat15& S) const {
        S.setZero();
        for (const Nonzero& z : c_.nonzeros) S(z.p, z.q) += lam(z.i) * z.a;
    }

  private:
    const AdjugateConstants& c_;

    // Σ log Lₐₐ (= ½ log det of L Lᵀ) with one logarithm when the product is normal (a line
    // search value only: the rounding of the product does not matter).
    template <class M>
    static double log_diag_sum(const M& L) {
        const double p = L.diagonal().prod();
        if (std::isnormal(p)) return std::log(p);
        return L.diagonal().array().log().sum();
    }

    // min(λ_min(Se), λ_min(Sa)): the eigenvalues of a block that fails the Cholesky test (so
    // the value is exact when it is ≤ 0); when both pass, the smaller of their estimates from
    // above (min_eig_estimate_pd). It steers the search; no bound is taken from it.
    static double block_min_eig(const Mat8& Se, const Eigen::Matrix<double, 5, 5>& Sa) {
        double me = 0.0, ma = 0.0;
        const bool pd_e = min_eig_estimate_pd(Se, me), pd_a = min_eig_estimate_pd(Sa, ma);
        if (pd_e && pd_a) return std::min(me, ma);
        if (pd_e) return min_eig(Sa);
        if (pd_a) return min_eig(Se);
        return std::min(min_eig(Se), min_eig(Sa));
    }

    void blocks(const Mat9& Ct, const Vec23& lam, Mat9& Qe, Mat6& Qa) const {
        Mat15 S;
        weighted_sum(lam, S);
        Qe = Ct - S.topLeftCorner<9, 9>();
        Qa = -S.bottomRightCorner<6, 6>();
    }

    template <class V>
    void reduced(const Mat8& Ae0, const Eigen::Matrix<double, 5, 5>& Aa0, const V& s, Mat8& Se,
                 Eigen::Matrix<double, 5, 5>& Sa) const {
        Se = Ae0;
        Sa = Aa0;
        for (int j = 0; j < s.size(); ++j) {
            Se -= s(j) * c_.Me[j];
            Sa -= s(j) * c_.Ma[j];
        }
    }

    // max τ over s s.t. Āe(s) ⪰ τI, Āa(s) ⪰ τI by a log-det barrier; stops as soon as
    // Ā(s) ≻ 0. Minimises −τ/μ − log det(Āe − τI) − log det(Āa − τI) by Newton steps with a
    // feasibility-keeping backtracking line search, dividing μ by 10 when the Newton
    // decrement is small.
    VecK barrier(const Mat8& Ae0, const Eigen::Matrix<double, 5, 5>& Aa0, const VecK& s0,
                 int max_newton, int& steps) const {
        using Mat5_ = Eigen::Matrix<double, 5, 5>;
        const int k = static_cast<int>(s0.size());
        const int nv = 8 + 5;
        VecK s = s0;
        Mat8 Se;
        Mat5_ Sa;
        reduced(Ae0, Aa0, s, Se, Sa);
        const double lmin = block_min_eig(Se, Sa);
        const double scale = std::max(Se.cwiseAbs().maxCoeff(), Sa.cwiseAbs().maxCoeff());
        const double delta = std::max(std::fabs(lmin), 1e-6 * scale);
        double tau = lmin - delta;
        double mu = delta / nv;
        Mat8 Le;
        Mat5_ La;
        const Mat8 Ie = Mat8::Identity();
        const Mat5_ Ia = Mat5_::Identity();
        std::vector<Mat8> Pe(k + 1), Pet(k + 1);
        std::vector<Mat5_> Pa(k + 1), Pat(k + 1);
        VecK z(k + 1), grad(k + 1), dz(k + 1);
        MatK H(k + 1, k + 1), LH(k + 1, k + 1);
        for (int it = 0; it < max_newton; ++it) {
            // τ lags λ_min(Ā(s)) on the central path: test Ā(s) ≻ 0 itself
            if (tau > 0.0 || (cholesky(Se, Le) && cholesky(Sa, La))) {
                steps = it;
                return s;
            }
            cholesky(Se - tau * Ie, Le);
            cholesky(Sa - tau * Ia, La);
            // gradient tr(Sᵢ⁻¹Mⱼ) and Hessian tr(S⁻¹MᵢS⁻¹Mⱼ) of −log det from Pⱼ = S⁻¹Mⱼ
            // (one product per direction; Pⱼᵀ = MⱼS⁻¹ since both are symmetric)
            const Mat8 Lie = lower_inverse(Le);
            const Mat5_ Lia = lower_inverse(La);
            const Mat8 Sie = Lie.transpose() * Lie;
            const Mat5_ Sia = Lia.transpose() * Lia;
            for (int j = 0; j < k; ++j) {
                Pe[j].noalias() = Sie * c_.Me[j];
                Pa[j].noalias() = Sia * c_.Ma[j];
            }
            Pe[k] = Sie;
            Pa[k] = Sia;
            for (int j = 0; j <= k; ++j) {
                Pet[j] = Pe[j].transpose();
                Pat[j] = Pa[j].transpose();
            }
            for (int i = 0; i <= k; ++i) {
                grad(i) = Pe[i].trace() + Pa[i].trace();
                for (int j = 0; j <= i; ++j)
                    H(i, j) = H(j, i) =
                        Pe[i].cwiseProduct(Pet[j]).sum() + Pa[i].cwiseProduct(Pat[j]).sum();
            }
            grad(k) -= 1.0 / mu;
            // H is a Gram matrix (of the whitened directions): positive definite unless they
            // are dependent, then LU
            if (cholesky(H, LH))
                dz = cholesky_solve(LH, VecK(-grad));
            else
                dz = lu_solve(Eigen::MatrixXd(H), Eigen::VectorXd(-grad));
            const double dec2 = -grad.dot(dz);
            const double f0 = -tau / mu - 2.0 * (log_diag_sum(Le) + log_diag_sum(La));
            double alpha = 1.0;
            bool accepted = false;
            Mat8 Se1;
            Mat5_ Sa1;
            for (int ls = 0; ls < 30; ++ls) {
                z.head(k) = s + alpha * dz.head(k);
                z(k) = tau + alpha * dz(k);
                reduced(Ae0, Aa0, z.head(k), Se1, Sa1);
                if (cholesky(Se1 - z(k) * Ie, Le) &&
                    cholesky(Sa1 - z(k) * Ia, La)) {
                    const double f1 = -z(k) / mu - 2.0 * (log_diag_sum(Le) + log_diag_sum(La));
                    if (f1 <= f0 - 0.25 * alpha * dec2) {
                        accepted = true;
                        break;
                    }
                }
                alpha *= 0.5;
            }
            if (accepted) {
                s = z.head(k);
                tau = z(k);
                Se = Se1;
                Sa = Sa1;
            }
            if (!accepted || dec2 < 1.0) {
                mu /= 10.0;
                if (mu < 1e-18 * scale) break;
            }
        }
        steps = max_newton;
        return s;
    }
};

}  // namespace npoint
