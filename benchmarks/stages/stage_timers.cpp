// Stage timers of the certified fast path (src/npoint_core/pipeline.hpp, solve_one), one core.
// Built and run by benchmarks/stage_timers.py, which writes the problems and the adjugate
// constants (npoint.core.engine's inputs) into a directory this program reads. Not a test.
#include "npoint_core/pipeline.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace npoint;
using Clock = std::chrono::steady_clock;

namespace {

std::string g_dir;

std::vector<double> read(const std::string& name, size_t n) {
    std::vector<double> v(n);
    FILE* f = std::fopen((g_dir + "/" + name + ".bin").c_str(), "rb");
    if (!f || std::fread(v.data(), sizeof(double), n, f) != n) {
        std::fprintf(stderr, "cannot read %s/%s.bin\n", g_dir.c_str(), name.c_str());
        std::exit(2);
    }
    std::fclose(f);
    return v;
}

AdjugateConstants constants(int k) {
    const auto P9 = read("P9", 23 * 9), NZ = read("NZ", 23 * k), We = read("We", 72),
               Wa = read("Wa", 30), Me = read("Me", 64 * k), Ma = read("Ma", 25 * k),
               Ap = read("Ap", 25 * k), Apinv = read("Apinv", 23 * 225), A = read("A", 23 * 225),
               b = read("b", 23), feasible_norm2 = read("feasible_norm2", 1);
    return make_adjugate_constants(P9.data(), NZ.data(), k, We.data(), Wa.data(), Me.data(),
                                   Ma.data(), Ap.data(), Apinv.data(), A.data(), b.data(),
                                   feasible_norm2[0]);
}

double us(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::micro>(b - a).count();
}

}  // namespace

// usage: stage_timers DIR N PROBLEMS K REPEATS
int main(int argc, char** argv) {
    if (argc != 6) {
        std::fprintf(stderr, "usage: %s DIR N PROBLEMS K REPEATS\n", argv[0]);
        return 2;
    }
    g_dir = argv[1];
    const Index n = std::atol(argv[2]);
    const int problems = std::atoi(argv[3]), k = std::atoi(argv[4]), reps = std::atoi(argv[5]);
    const auto data = read("problems", size_t(problems) * 6 * n);
    const AdjugateConstants c = constants(k);
    const SolveOptions opt;
    Workspace ws;
    const char* names[] = {"unit-row check", "C of Eq. (9)", "start factor (Cholesky, inverse it.)",
                           "8-point factorisation", "Newton", "cheirality",
                           "pure-rotation statistic", "upper bound", "multiplier search",
                           "verdict", "whole solve_one"};
    double T[11] = {0};
    int certified = 0;
    volatile double sink = 0.0;
    for (int r = 0; r < reps; ++r)
        for (int p = 0; p < problems; ++p) {
            const double* f1 = data.data() + size_t(p) * 6 * n;
            const double* f2 = f1 + 3 * n;
            const double *g1 = nullptr, *g2 = nullptr;
            const auto t0 = Clock::now();
            unit_rows_view(f1, n, ws.g1, g1);
            unit_rows_view(f2, n, ws.g2, g2);
            const auto t1 = Clock::now();
            const DataMatrix dm = data_matrix(g1, g2, nullptr, n);
            const auto t2 = Clock::now();
            const int se = std::ilogb(dm.C.trace());
            const Mat9 Cs = dm.C * std::ldexp(1.0, -se);
            const StartFactor sf = start_factor(Cs);
            const auto t3 = Clock::now();
            Mat3 R;
            Vec3 t;
            first_factorisation(unvec_rm(sf.v0), R, t);
            const auto t4 = Clock::now();
            const NewtonResult nr = refine(sf.L, R, t, opt.newton, sf.offset);
            const auto t5 = Clock::now();
            const Cheirality ch = choose_cheirality(g1, g2, n, nr.R, nr.t);
            const auto t6 = Clock::now();
            const double pr = pure_rotation_statistic(g1, g2, n, ch.R);
            const auto t7 = Clock::now();
            const UpperBound ub = upper_bound(g1, g2, nullptr, n, dm, ch.R, ch.t);
            const auto t8 = Clock::now();
            const Multipliers m = AdjugateSearch(c).run(Cs, nr.R, nr.t, opt.search);
            const auto t9 = Clock::now();
            Tolerance tol = opt.tol;
            tol.abs_cap = tolerance_abs_cap(nullptr, n);
            const Verdict v = verdict(c, dm, se, m.lam, m.min_eig, ub, tol);
            const auto t10 = Clock::now();
            const ProblemResult whole = solve_one(c, f1, f2, nullptr, n, nullptr, nullptr, opt, ws);
            const auto t11 = Clock::now();
            certified += whole.verdict.certified;
            sink = sink + pr + v.gap;
            const Clock::time_point ts[] = {t0, t1, t2, t3, t4, t5, t6, t7, t8, t9, t10, t11};
            for (int s = 0; s < 11; ++s) T[s] += us(ts[s], ts[s + 1]);
        }
    const double total = double(reps) * problems;
    for (int s = 0; s < 11; ++s) std::printf("%-38s %7.2f us\n", names[s], T[s] / total);
    std::printf("certified %d of %d\n", certified, int(total));
    return 0;
}
