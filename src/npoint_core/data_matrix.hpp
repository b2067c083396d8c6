// The data matrix C of Eq. (9) / weighted Eq. (13), with a rigorous bound on its rounding error.
#pragma once

#include "common.hpp"
#include "simd.hpp"

#include <array>

namespace npoint {

// Rows per leaf of the pairwise summation (recursive summation inside a leaf).
constexpr Index kLeaf = 16;

struct DataMatrix {
    Mat9 C;            // computed C = Σ wᵢ kᵢkᵢᵀ, kᵢ = f1ᵢ ⊗ f2ᵢ (row-major vec)
    double W = 0.0;    // computed Σ wᵢ
    int terms = 0;     // m: every summand carries at most m rounding factors (1 + δ)
    Index n = 0;

    // g = γ_m / (1 − γ_m): |Ĉ_pq − C_pq| ≤ g·sqrt(Ĉ_pp Ĉ_qq) + 4·n·η (docs/notes/rigour.md §2).
    double rel_bound() const {
        const double g = gamma(terms);
        return up(g / down(1.0 - g));
    }
    // Upper bound of ‖Ĉ − C‖₂ (≤ ‖E‖_F = g·tr Ĉ + 36·n·η).
    double norm_bound() const {
        return up(up(rel_bound() * up(C.trace() * (1.0 + 16 * kU))) + 36.0 * n * kEta);
    }
};

namespace detail {

using Acc = std::array<double, 46>;  // 45 upper-triangular entries of C, then Σw

// kᵢkᵢᵀ = (aaᵀ) ⊗ (bbᵀ) for kᵢ = a ⊗ b: C[(p,q),(r,s)] = Σ wᵢ (aₚaᵣ)(b_q b_s) has 36 distinct
// entries (symmetric in (p, r) and in (q, s)). Each summand is still rounded 4 times when
// formed: aₚaᵣ, b_q b_s, w·(aₚaᵣ), ·(b_q b_s).
constexpr int kPairs[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};

inline int pair_index(int p, int r) {
    static constexpr int idx[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
    return idx[p][r];
}

// Rows lo…hi−1 into acc[j][l] = Σ wᵢ Aⱼ(aᵢ) B_l(bᵢ) (Aⱼ = aₚaᵣ, B_l = b_q b_s for the pairs of
// kPairs), added in row order (recursive summation). Each row adds Aⱼ·(B₀…B₅) to row j of acc,
// two columns per vector lane: the scalar sums, faster.
template <bool Weighted>
inline void leaf_rows(const double* f1, const double* f2, const double* w, Index lo, Index hi,
                      double (&acc)[6][6]) {
    using simd::v2d;
    v2d s[6][3];
    for (int j = 0; j < 6; ++j)
        for (int l = 0; l < 3; ++l) s[j][l] = v2d{acc[j][2 * l], acc[j][2 * l + 1]};
    for (Index i = lo; i < hi; ++i) {
        const double* a = f1 + 3 * i;
        const double* b = f2 + 3 * i;
        const v2d B[3] = {{b[0] * b[0], b[0] * b[1]}, {b[0] * b[2], b[1] * b[1]},
                          {b[1] * b[2], b[2] * b[2]}};
        double A[6];
        for (int j = 0; j < 6; ++j) {
            A[j] = a[kPairs[j][0]] * a[kPairs[j][1]];
            if constexpr (Weighted) A[j] = w[i] * A[j];
        }
        for (int j = 0; j < 6; ++j) {
            const v2d aj = {A[j], A[j]};
            for (int l = 0; l < 3; ++l) s[j][l] += aj * B[l];
        }
    }
    for (int j = 0; j < 6; ++j)
        for (int l = 0; l < 3; ++l) {
            acc[j][2 * l] = s[j][l][0];
            acc[j][2 * l + 1] = s[j][l][1];
        }
}

inline void leaf(const double* f1, const double* f2, const double* w, Index lo, Index hi,
                 Acc& s) {
    double acc[6][6] = {{0.0}}, W = 0.0;
    if (w) {
        leaf_rows<true>(f1, f2, w, lo, hi, acc);
        for (Index k = lo; k < hi; ++k) W += w[k];
    } else {
        leaf_rows<false>(f1, f2, w, lo, hi, acc);  // wᵢ = 1: the products are the same
        W = static_cast<double>(hi - lo);
    }
    int c = 0;
    for (int u = 0; u < 9; ++u)
        for (int v = u; v < 9; ++v)  // u = 3p + q, v = 3r + s
            s[c++] = acc[pair_index(u / 3, v / 3)][pair_index(u % 3, v % 3)];
    s[45] = W;
}

inline int pairwise(const double* f1, const double* f2, const double* w, Index lo, Index hi,
                    Acc& s) {
    if (hi - lo <= kLeaf) {
        leaf(f1, f2, w, lo, hi, s);
        return 0;
    }
    const Index mid = lo + (hi - lo) / 2;
    Acc r;
    const int d1 = pairwise(f1, f2, w, lo, mid, s);
    const int d2 = pairwise(f1, f2, w, mid, hi, r);
    for (int c = 0; c < 46; ++c) s[c] += r[c];
    return 1 + std::max(d1, d2);
}

}  // namespace detail

// C of Eq. (9)/(13) from unit bearings (n rows of f1, f2; w may be null for unit weights).
// Pairwise summation over leaves of kLeaf rows: a summand is rounded 4 times when formed
// (see leaf) and takes part in at most (kLeaf − 1) + depth additions, so
// m = 3 + kLeaf + depth (Higham, Lemma 3.1 and §4.2).
inline DataMatrix data_matrix(const double* f1, const double* f2, const double* w, Index n) {
    detail::Acc s;
    DataMatrix out;
    const int depth = n > 0 ? detail::pairwise(f1, f2, w, 0, n, s) : (s.fill(0.0), 0);
    int c = 0;
    for (int p = 0; p < 9; ++p)
        for (int q = p; q < 9; ++q) {
            out.C(p, q) = out.C(q, p) = s[c];
            ++c;
        }
    out.W = s[45];
    out.terms = 3 + static_cast<int>(kLeaf) + depth;
    out.n = n;
    return out;
}

// C(w) by plain recursive summation (no bound): the inner rounds of Algorithm 2.
inline Mat9 data_matrix_fast(const double* f1, const double* f2, const double* w, Index n) {
    detail::Acc s;
    detail::leaf(f1, f2, w, 0, n, s);
    Mat9 C;
    int c = 0;
    for (int p = 0; p < 9; ++p)
        for (int q = p; q < 9; ++q) {
            C(p, q) = C(q, p) = s[c];
            ++c;
        }
    return C;
}

}  // namespace npoint
