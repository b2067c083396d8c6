// The hypothesis stage of the robust estimator: LO-MSAC on bearing vectors.
//
// Minimal samples (seeded, sampling.hpp) → minimal solver (5-, 7- or 8-point) → for each E the
// factorisation (R, t) with the whole sample in front of both cameras → truncated-quadratic
// score Σᵢ min(eᵢ², θ²) of the Sampson error on the sphere (MSAC: Torr & Zisserman, "MLESAC",
// CVIU 78, 2000), with bail-out once a partial sum reaches the best score → adaptive stopping
// after k = log(1 − confidence) / log(1 − wˢ) samples (Fischler & Bolles 1981; w the inlier
// ratio of the best model, s the sample size) → local optimisation whenever a sample gives the
// best minimal model so far (LO-RANSAC: Chum, Matas & Kittler, DAGM 2003; Lebeda, Matas & Chum,
// BMVC 2012): by default npoint's non-minimal solve, damped Newton on C(consensus)/tr C
// (Eq. (9), newton.hpp) from the current pose, repeated while it helps → a final local
// optimisation of the best model, by default Levenberg–Marquardt on the truncated Sampson
// score itself (sampson_lm.hpp): the algebraic refit's optimum is biased away from the
// Sampson one for narrow fields of view and short baselines (measured: on a 60° scene with a
// baseline of 0.15 depth units its optimum on the true inliers is 21° off in translation, and
// IRLS with Sampson weights 1/dᵢ drifts from the truth to a 50 % higher Sampson cost).
//
// Deterministic: one xoshiro256** stream per call, seeded by `seed`; no threads, no clocks.
#pragma once

#include "data_matrix.hpp"
#include "five_point.hpp"
#include "newton.hpp"
#include "sampling.hpp"
#include "sampson_lm.hpp"
#include "seven_eight_point.hpp"

#include <limits>
#include <vector>

namespace npoint {

enum class MinimalSolver : int { five = 5, seven = 7, eight = 8 };

// The refit of the local optimisation.
enum class LoRefit : int {
    algebraic = 0,  // damped Newton on C = Σ kᵢkᵢᵀ over the consensus (Eq. (9)), newton.hpp
    irls = 1,       // the same with wᵢ = 1/dᵢ (Sampson denominator at the current E, Eq. (13)):
                    // Σ wᵢrᵢ² = Σ eᵢ² there, but the fixed point is not the Sampson minimiser
    sampson = 2,    // Levenberg–Marquardt on the truncated Sampson error itself, sampson_lm.hpp
};

struct RansacOptions {
    double threshold = 1.0 / 800.0;  // θ (radians) on the Sampson error on the sphere
    double confidence = 0.999;
    Index min_iterations = 50;
    Index max_iterations = 10000;
    std::uint64_t seed = 0;
    MinimalSolver solver = MinimalSolver::five;
    int lo_iterations = 4;          // refits (LM steps) per local optimisation; 0: no LO
    int final_lo_iterations = 20;   // refits (LM steps) of the final LO of the best model
    int lo_newton_iterations = 10;  // Newton iterations per algebraic / irls refit
    double lo_threshold_factor = 1.0;  // algebraic / irls: refit on the rows with e < factor·θ
    LoRefit lo_refit = LoRefit::algebraic;
    LoRefit final_refit = LoRefit::sampson;
};

struct RansacResult {
    Mat3 R = Mat3::Identity();
    Vec3 t = Vec3::UnitZ();
    double score = std::numeric_limits<double>::infinity();  // Σ min(eᵢ², θ²)
    Index inliers = 0;           // rows with eᵢ < θ
    Index inliers_in_front = 0;  // of those, in front of both cameras at (R, t)
    Index iterations = 0;        // samples drawn (after re-drawing degenerate ones)
    Index models = 0;            // hypotheses scored
    Index degenerate = 0;        // samples re-drawn as degenerate
    Index lo_runs = 0;           // local optimisations started
    Index lo_improvements = 0;   // refits (LM steps) that lowered the score
    bool success = false;        // a model with ≥ kMinConsensus inliers was found
};

// Bearings of one sample closer than this (sine of the angle) in either view are degenerate:
// they carry no independent epipolar constraint at any realistic noise level.
constexpr double kMinSampleSeparation = 1e-6;
constexpr int kMaxSampleAttempts = 100;
// A result is a success when at least this many rows support it: the smallest problem of
// npoint's non-minimal solve (kMinPoints in rows.hpp) — a minimal sample alone always
// "supports" its own model.
constexpr Index kMinConsensus = 8;

// MSAC score Σᵢ min(eᵢ², θ²) of E over n unit rows and the number of inliers (eᵢ² < θ²).
// Returns +∞ as soon as a partial sum reaches `bound` (checked every 64 rows): the model
// cannot beat the best one.
inline double msac_score(const double* f1, const double* f2, Index n, const Mat3& E, double th2,
                         double bound, Index& inliers) {
    double s = 0.0;
    Index count = 0;
    for (Index i0 = 0; i0 < n; i0 += 64) {
        const Index i1 = std::min<Index>(n, i0 + 64);
        for (Index i = i0; i < i1; ++i) {
            double r2, d, term;
            sampson_parts(f1 + 3 * i, f2 + 3 * i, E, r2, d);
            count += msac_term(r2, d, th2, term);
            s += term;
        }
        if (s >= bound) return std::numeric_limits<double>::infinity();
    }
    inliers = count;
    return s;
}

// Samples needed so that one of them is all-inlier with probability `confidence`, for
// inlier ratio w = inliers / n and sample size s: log(1 − confidence) / log(1 − wˢ), capped.
inline Index required_iterations(Index inliers, Index n, int s, double confidence, Index cap) {
    const double ws = std::pow(static_cast<double>(inliers) / static_cast<double>(n), s);
    if (ws >= 1.0) return 0;
    if (!(ws > 0.0)) return cap;
    const double k = std::log1p(-confidence) / std::log1p(-ws);
    return k >= static_cast<double>(cap) ? cap : static_cast<Index>(std::ceil(k));
}

namespace detail {

inline bool degenerate_sample(const Vec3* x1, const Vec3* x2, int k) {
    constexpr double eps2 = kMinSampleSeparation * kMinSampleSeparation;
    for (int i = 0; i < k; ++i)
        for (int j = i + 1; j < k; ++j)
            if (x1[i].cross(x1[j]).squaredNorm() < eps2 || x2[i].cross(x2[j]).squaredNorm() < eps2)
                return true;
    return false;
}

inline int minimal_solve(MinimalSolver s, const Vec3* x1, const Vec3* x2, Mat3* E) {
    switch (s) {
        case MinimalSolver::five: return relpose_5pt(x1, x2, E);
        case MinimalSolver::seven: return relpose_7pt(x1, x2, E);
        case MinimalSolver::eight: return relpose_8pt(x1, x2, 8, E);
    }
    return 0;
}

struct Model {
    Mat3 R = Mat3::Identity();
    Vec3 t = Vec3::UnitZ();
    double score = std::numeric_limits<double>::infinity();
    Index inliers = 0;
};

class HypothesisLoop {
  public:
    HypothesisLoop(const double* f1, const double* f2, Index n, const RansacOptions& opt)
        : f1_(f1), f2_(f2), n_(n), opt_(opt), th2_(opt.threshold * opt.threshold),
          k_(static_cast<int>(opt.solver)), rng_(opt.seed) {
        // a model must beat "every row an outlier"
        best_.score = best_minimal_ = th2_ * static_cast<double>(n);
    }

    RansacResult run(std::uint8_t* mask) {
        RansacResult out;
        if (n_ < k_) return out;
        Index needed = opt_.max_iterations;
        Index it = 0;
        for (; it < opt_.max_iterations; ++it) {
            if (it >= opt_.min_iterations && it >= needed) break;
            if (!draw_sample(out.degenerate)) continue;
            Model candidate;
            if (!best_minimal_model(out, candidate)) continue;
            if (opt_.lo_iterations > 0)
                local_optimisation(out, candidate, opt_.lo_iterations, opt_.lo_refit);
            if (candidate.score < best_.score) {
                best_ = candidate;
                have_best_ = true;
                needed = required_iterations(best_.inliers, n_, k_, opt_.confidence,
                                             opt_.max_iterations);
            }
        }
        out.iterations = it;
        if (have_best_ && opt_.final_lo_iterations > 0)
            local_optimisation(out, best_, opt_.final_lo_iterations, opt_.final_refit);
        finish(out, mask);
        return out;
    }

  private:
    const double *f1_, *f2_;
    Index n_;
    const RansacOptions& opt_;
    double th2_;
    int k_;
    Xoshiro256 rng_;
    Index idx_[8];
    Vec3 x1_[8], x2_[8];
    double s1_[24], s2_[24];  // the sample as contiguous rows, for choose_cheirality
    Mat3 models_[kMaxSolutions5pt];
    bool have_best_ = false;
    Model best_;           // the best model so far (after local optimisation)
    double best_minimal_;  // the best score of a minimal-sample model so far
    std::vector<double> g1_, g2_, w_;  // rows gathered for a refit (allocated once)

    Vec3 row(const double* f, Index i) const { return Vec3(f[3 * i], f[3 * i + 1], f[3 * i + 2]); }

    bool draw_sample(Index& degenerate) {
        for (int attempt = 0; attempt < kMaxSampleAttempts; ++attempt) {
            sample_distinct(rng_, n_, k_, idx_);
            for (int j = 0; j < k_; ++j) {
                x1_[j] = row(f1_, idx_[j]);
                x2_[j] = row(f2_, idx_[j]);
            }
            if (!degenerate_sample(x1_, x2_, k_)) return true;
            ++degenerate;
        }
        return false;
    }

    // Solve the drawn sample and score its hypotheses (bail-out at the best minimal score);
    // true, with the best of them in `out_model`, when one beats every earlier minimal model.
    // Local optimisation starts from every such model, not only from those that beat the
    // locally optimised best: as in LO-RANSAC (Chum et al. 2003), LO is triggered by the
    // so-far-the-best *sample*, which keeps several basins in play on flat score surfaces
    // (short baselines).
    bool best_minimal_model(RansacResult& out, Model& out_model) {
        const int m = minimal_solve(opt_.solver, x1_, x2_, models_);
        if (m == 0) return false;
        for (int j = 0; j < k_; ++j)
            for (int a = 0; a < 3; ++a) {
                s1_[3 * j + a] = x1_[j](a);
                s2_[3 * j + a] = x2_[j](a);
            }
        bool improved = false;
        for (int i = 0; i < m; ++i) {
            Mat3 R;
            Vec3 t;
            first_factorisation(models_[i], R, t);
            const Cheirality ch = choose_cheirality(s1_, s2_, k_, R, t);
            if (ch.in_front < k_) continue;
            ++out.models;
            Index inl = 0;
            const double s = msac_score(f1_, f2_, n_, skew(ch.t) * ch.R, th2_, best_minimal_, inl);
            if (s < best_minimal_) {
                best_minimal_ = s;
                out_model = {ch.R, ch.t, s, inl};
                improved = true;
            }
        }
        return improved;
    }

    // Gather the rows with e² < τ² under (R, t) into g1_, g2_ (weights into w_); their count.
    Index gather(const Mat3& R, const Vec3& t, double tau2, bool weights) {
        if (g1_.empty()) {
            g1_.resize(3 * n_);
            g2_.resize(3 * n_);
            w_.resize(n_);
        }
        const Mat3 E = skew(t) * R;
        Index m = 0;
        for (Index i = 0; i < n_; ++i) {
            double r2, d, term;
            sampson_parts(f1_ + 3 * i, f2_ + 3 * i, E, r2, d);
            if (!msac_term(r2, d, tau2, term)) continue;
            for (int a = 0; a < 3; ++a) {
                g1_[3 * m + a] = f1_[3 * i + a];
                g2_[3 * m + a] = f2_[3 * i + a];
            }
            if (weights) w_[m] = 1.0 / std::max(d, 1e-8);
            ++m;
        }
        return m;
    }

    // Local optimisation of `model` with up to `iterations` refits of kind `kind`, keeping the
    // best-scoring model. algebraic / irls: refit on the consensus of the current model (rows
    // with e < factor·θ) by damped Newton on C/tr C from its pose, then re-score; that refit
    // minimises a fixed consensus's (weighted) algebraic cost, not the truncated score, so
    // the score sequence is not monotone: the loop goes on through a refit that does not
    // improve the best model and stops after two in a row. sampson: LM steps on the score.
    void local_optimisation(RansacResult& out, Model& model, int iterations, LoRefit kind) {
        ++out.lo_runs;
        if (kind == LoRefit::sampson) {
            const SampsonLmResult r = sampson_lm(f1_, f2_, n_, model.R, model.t, th2_, iterations);
            if (r.score < model.score) {
                model = {r.R, r.t, r.score, r.inliers};
                out.lo_improvements += r.iterations;
            }
            return;
        }
        const double f = opt_.lo_threshold_factor;
        const bool weighted = kind == LoRefit::irls;
        Model current = model;
        int stalled = 0;
        for (int j = 0; j < iterations && stalled < 2; ++j) {
            const Index m = gather(current.R, current.t, f * f * th2_, weighted);
            if (m < 8) return;
            Mat9 C = data_matrix_fast(g1_.data(), g2_.data(), weighted ? w_.data() : nullptr, m);
            const double tr = C.trace();
            if (!(tr > 0.0) || !std::isfinite(tr)) return;
            C /= tr;
            const Eig9 eig = eig9(C);
            const NewtonResult nr =
                refine(factor(eig), current.R, current.t, {opt_.lo_newton_iterations, 1e-15, 40});
            Index inl = 0;
            const double bound = std::numeric_limits<double>::infinity();
            current = {nr.R, nr.t, msac_score(f1_, f2_, n_, skew(nr.t) * nr.R, th2_, bound, inl),
                       inl};
            if (current.score < model.score) {
                model = current;
                stalled = 0;
                ++out.lo_improvements;
            } else {
                ++stalled;
            }
        }
    }

    // Inlier mask and count at θ, and the factorisation of the final E with most inliers in
    // front (the sample's choice, re-checked on the whole consensus).
    void finish(RansacResult& out, std::uint8_t* mask) {
        if (!have_best_) {
            if (mask)
                for (Index i = 0; i < n_; ++i) mask[i] = 0;
            return;
        }
        const Index m = gather(best_.R, best_.t, th2_, false);
        const Cheirality ch = choose_cheirality(g1_.data(), g2_.data(), m, best_.R, best_.t);
        out.R = ch.R;
        out.t = ch.t;
        out.inliers_in_front = ch.in_front;
        out.score = best_.score;
        out.inliers = m;
        out.success = m >= kMinConsensus;
        if (mask) {
            const Mat3 E = skew(best_.t) * best_.R;  // the E of the score (±E of (R, t))
            for (Index i = 0; i < n_; ++i) {
                double r2, d, term;
                sampson_parts(f1_ + 3 * i, f2_ + 3 * i, E, r2, d);
                mask[i] = msac_term(r2, d, th2_, term) ? 1 : 0;
            }
        }
    }
};

}  // namespace detail

// LO-MSAC on n unit bearing pairs (f1ᵢ, f2ᵢ), rows validated by the caller. `mask` (n bytes,
// may be null) receives the inlier mask at θ of the returned pose.
inline RansacResult ransac(const double* f1, const double* f2, Index n, const RansacOptions& opt,
                           std::uint8_t* mask) {
    detail::HypothesisLoop loop(f1, f2, n, opt);
    return loop.run(mask);
}

}  // namespace npoint
