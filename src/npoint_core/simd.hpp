// Two-lane vectors for the passes over the rows (GCC/Clang generic vectors: SSE2 on x86-64,
// NEON on ARM64, scalar code elsewhere). A lane computes exactly what the scalar code computes
// for its row — the same IEEE-754 operations in the same order (no contraction into FMA:
// CMakeLists.txt) — so results are those of the scalar loops, bit for bit.
#pragma once

namespace npoint::simd {

typedef double v2d __attribute__((vector_size(16)));
typedef long long v2l __attribute__((vector_size(16)));  // lane masks of comparisons: −1 / 0

// Component k of rows i and i + 1 of a row-major (n, 3) array.
inline v2d pair(const double* f, long long i, int k) { return v2d{f[3 * i + k], f[3 * i + 3 + k]}; }

inline double sum(v2d x) { return x[0] + x[1]; }
inline long long sum(v2l x) { return x[0] + x[1]; }

}  // namespace npoint::simd
