// Bearing rows: validation and scaling to unit norm (DESIGN.md, Conventions).
#pragma once

#include "common.hpp"
#include "simd.hpp"

#include <cmath>
#include <vector>

namespace npoint {

enum class RowIssue : int { none = 0, nonfinite = 1, zero = 2 };

struct BadRow {
    Index row = -1;
    RowIssue issue = RowIssue::none;
    bool ok() const { return row < 0; }
};

// Rows whose computed squared norm is within this of 1 are unit "to rounding" and kept as
// they are. A row this function returns has |‖f‖² − 1| ≤ ~13u (three roundings in the norm,
// three in the scaling, three in ‖f‖²), so normalising twice changes nothing.
constexpr double kUnitSlack = 32 * kU;

// Scale every row of the (n, 3) row-major array `f` to unit Euclidean norm, into `out`.
// A row whose largest entry lies outside [2⁻⁵⁰⁰, 2⁵⁰⁰] is first multiplied by the power of
// two (exact) that brings it into [1, 2), so no finite non-zero row over- or underflows. Stops at the first
// non-finite or all-zero row and reports it. This is the one normalisation of the package:
// the certificate's data are the rows it returns.
inline BadRow unit_rows(const double* f, Index n, double* out) {
    for (Index i = 0; i < n; ++i) {
        const double* a = f + 3 * i;
        if (!(std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2])))
            return {i, RowIssue::nonfinite};
        const double m = std::max({std::fabs(a[0]), std::fabs(a[1]), std::fabs(a[2])});
        if (m == 0.0) return {i, RowIssue::zero};
        double x = a[0], y = a[1], z = a[2];
        if (!(m > 0x1p-500 && m < 0x1p500)) {  // squares would over- or underflow: rescale
            const int e = std::ilogb(m);
            x = std::scalbn(x, -e);
            y = std::scalbn(y, -e);
            z = std::scalbn(z, -e);
        }
        const double s = x * x + y * y + z * z;
        if (std::fabs(s - 1.0) <= kUnitSlack) {  // unit to rounding: kept, so this is idempotent
            out[3 * i] = a[0];
            out[3 * i + 1] = a[1];
            out[3 * i + 2] = a[2];
            continue;
        }
        const double inv = 1.0 / std::sqrt(s);
        out[3 * i] = x * inv;
        out[3 * i + 1] = y * inv;
        out[3 * i + 2] = z * inv;
    }
    return {};
}

// The rows of `f` as unit_rows returns them, without copying when they already are: `out`
// points at `f` itself when every row is finite with squared norm within kUnitSlack of 1 (the
// rows unit_rows keeps as they are), else at `buf`, filled by unit_rows.
inline BadRow unit_rows_view(const double* f, Index n, std::vector<double>& buf,
                             const double*& out) {
    using simd::v2d;
    Index i = 0;
    const v2d slack = {kUnitSlack, kUnitSlack};
    for (; i + 2 <= n; i += 2) {  // two rows per step, as the scalar loop below computes them
        const v2d x = simd::pair(f, i, 0), y = simd::pair(f, i, 1), z = simd::pair(f, i, 2);
        const v2d d = ((x * x + y * y) + z * z) - 1.0;
        const simd::v2l ok = (d <= slack) & (d >= -slack);  // false for NaN
        if (!(ok[0] && ok[1])) break;
    }
    for (; i < n; ++i) {
        const double* a = f + 3 * i;
        const double s = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
        if (!(std::fabs(s - 1.0) <= kUnitSlack)) break;  // also NaN; ±inf give s = inf
    }
    if (i == n) {
        out = f;
        return {};
    }
    buf.resize(3 * n);
    out = buf.data();
    return unit_rows(f, n, buf.data());
}

// Weights (Eq. (13)) and the size of a problem: what the core checks before solving.
constexpr int kMinPoints = 8;

enum class InputError : int {
    none = 0, f1_nonfinite = 1, f1_zero = 2, f2_nonfinite = 3, f2_zero = 4,
    weight_nonfinite = 5, weight_negative = 6, too_few = 7, weight_range = 8,
};

// Positive weights must lie in [kMinWeight, kMaxWeight]: beyond, C, its squared entries and
// the rounding bounds of the certificate under- or overflow (weights of 1e-310 gave a NaN pose,
// 1e308 an overflow). Only the ratios of the weights matter for the pose.
constexpr double kMinWeight = 1e-100;
constexpr double kMaxWeight = 1e100;

inline InputError check_weights(const double* w, Index n, Index& where) {
    if (!w) {
        where = n;
        return n < kMinPoints ? InputError::too_few : InputError::none;
    }
    Index pos = 0;
    for (Index i = 0; i < n; ++i) {
        if (!std::isfinite(w[i])) { where = i; return InputError::weight_nonfinite; }
        if (w[i] < 0.0) { where = i; return InputError::weight_negative; }
        if (w[i] > 0.0 && (w[i] < kMinWeight || w[i] > kMaxWeight)) {
            where = i;
            return InputError::weight_range;
        }
        pos += w[i] > 0.0;
    }
    where = pos;
    return pos < kMinPoints ? InputError::too_few : InputError::none;
}

}  // namespace npoint
