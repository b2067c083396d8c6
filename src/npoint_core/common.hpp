// Shared types and the IEEE-754 constants of the error analysis (docs/notes/rigour.md).
#pragma once

#include <Eigen/Dense>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace npoint {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Mat95 = Eigen::Matrix<double, 9, 5>;
using Vec15 = Eigen::Matrix<double, 15, 1>;
using Mat15 = Eigen::Matrix<double, 15, 15>;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Index = std::int64_t;

// Unit roundoff of binary64 with rounding to nearest: u = 2^-53 (Higham, "Accuracy and
// Stability of Numerical Algorithms", 2nd ed., §2.1), and the smallest positive subnormal
// eta = 2^-1074 (underflow term of Rump, BIT 46 (2006), Thm 2.3).
constexpr double kU = 0x1p-53;
constexpr double kEta = 0x1p-1074;

// gamma_k = k u / (1 - k u) (Higham, Lemma 3.1) for integer k < 2^52, evaluated so that the
// computed value is >= the exact one: k u and 1 - k u are exact, and the correctly rounded
// quotient is moved up by one ulp.
inline double up(double x);
inline double gamma(double k) {
    const double ku = k * kU;
    return up(ku / (1.0 - ku));
}

// x rounded up / down by one ulp: a computed value within half an ulp of the exact result
// becomes a rigorous upper / lower bound of it. std::nextafter(x, ±∞) on the bit pattern
// (inline: the libm call cost ~1 µs per certificate): ±0 ↦ ±η, NaN and the far infinity stay.
inline double up(double x) {
    if (!(x < std::numeric_limits<double>::infinity())) return x;  // +∞, NaN
    if (x == 0.0) return kEta;
    std::uint64_t b;
    std::memcpy(&b, &x, sizeof b);
    b = x > 0.0 ? b + 1 : b - 1;  // the next larger magnitude, or the next smaller one
    std::memcpy(&x, &b, sizeof b);
    return x;
}
inline double down(double x) { return -up(-x); }

inline Mat3 skew(const Vec3& v) {
    Mat3 S;
    S << 0.0, -v(2), v(1), v(2), 0.0, -v(0), -v(1), v(0), 0.0;
    return S;
}

// vec(M) row-major (Eq. (3)).
inline Vec9 vec_rm(const Mat3& M) {
    Vec9 e;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) e(3 * a + b) = M(a, b);
    return e;
}

inline Mat3 unvec_rm(const Vec9& e) {
    Mat3 M;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) M(a, b) = e(3 * a + b);
    return M;
}

}  // namespace npoint
