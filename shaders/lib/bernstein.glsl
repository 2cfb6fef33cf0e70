// Bernstein basis with derivatives, and de Casteljau with derivatives: the
// kernel of every Bezier evaluator (mirrors geometry/bernstein.py).
//
//   b_i^n(t) = C(n, i) t^i (1 - t)^(n - i),   i = 0..n,  t in [0, 1]
//
// Sizes (override with #define before including):
//   CURVEPATCH_MAX_POINTS  control points per curve segment / patch row (degree + 1)
//   CURVEPATCH_MAX_ORDER   highest derivative order the tables hold

#include "precision.glsl"

#ifndef CURVEPATCH_MAX_POINTS
#define CURVEPATCH_MAX_POINTS 16
#endif
#ifndef CURVEPATCH_MAX_ORDER
#define CURVEPATCH_MAX_ORDER 3
#endif

// C(n, k) as a real (exact for the small n used here).
real binomial(int n, int k) {
    real c = real(1);
    for (int i = 1; i <= k; ++i) {
        c = c * real(n - k + i) / real(i);
    }
    return c;
}

// n! / (n - k)!: the factor of the k-th derivative of a degree-n Bezier.
real falling_factorial(int n, int k) {
    real f = real(1);
    for (int i = 0; i < k; ++i) {
        f *= real(n - i);
    }
    return f;
}

// Basis tables (patches) hold up to degree CURVEPATCH_BASIS_POINTS - 1: 8 by
// default (degree 7), 4 in programs built for bicubic-or-lower data
// (renderer/gpu/packing.py patch_program_defines: a quarter of the table code,
// bitwise the same results, since every loop is guarded by the degree).
#ifndef CURVEPATCH_BASIS_POINTS
#define CURVEPATCH_BASIS_POINTS 8
#endif
#define CURVEPATCH_BASIS_TABLE_SIZE ((CURVEPATCH_MAX_ORDER + 1) * CURVEPATCH_BASIS_POINTS)

// table[k * CURVEPATCH_BASIS_POINTS + i] = d^k/dt^k b_i^n(t) for k = 0..order, i = 0..n,
// at the parameter pair = (t, 1 - t). The degree n - k basis comes from the triangle
//   b_i^r = (1 - t) b_i^(r-1) + t b_(i-1)^(r-1)
// (only convex combinations, no binomials), then the derivative rule
//   d/dt b_i^r = r (b_(i-1)^(r-1) - b_i^(r-1))
// is applied k times. Entries above the current degree are 0, so both
// recurrences run forwards over i = 0..r with b_(-1) = b_r^(r-1) = 0.
//
// The caller supplies 1 - t, so that a parameter and its mirror image give
// mirrored tables bit for bit (lib/patch.glsl evaluates shared edges from
// either side that way). At t = 0 the values are exactly (1, 0, ..., 0).
//
// Every loop has a constant trip count (guarded by the run-time degree) so
// that the compiler unrolls it and every array index is a constant: llvmpipe
// turns run-time indices into local arrays into long compare chains, slow to
// JIT (docs/gpu.md). The textbook in-place form with a descending loop
// i = r-1..1 is miscompiled by Mesa 22.3 llvmpipe.
void bernstein_table(int n, realvec2 pair, int order, out real table[CURVEPATCH_BASIS_TABLE_SIZE]) {
    real t = pair.x;
    real s = pair.y;
    for (int k = 0; k < CURVEPATCH_BASIS_TABLE_SIZE; ++k) {
        table[k] = real(0);
    }
    for (int k = 0; k <= CURVEPATCH_MAX_ORDER; ++k) {
        if (k > order || k > n) {
            continue;
        }
        precise real basis[CURVEPATCH_BASIS_POINTS];
        for (int i = 0; i < CURVEPATCH_BASIS_POINTS; ++i) {
            basis[i] = real(0);
        }
        basis[0] = real(1);
        for (int r = 1; r < CURVEPATCH_BASIS_POINTS; ++r) {
            if (r > n) {
                continue;
            }
            bool triangle = r <= n - k;
            real scale = real(r);
            real previous = real(0);
            for (int i = 0; i <= r; ++i) {
                real current = basis[i];
                basis[i] = triangle ? s * current + t * previous : scale * (previous - current);
                previous = current;
            }
        }
        for (int i = 0; i < CURVEPATCH_BASIS_POINTS; ++i) {
            table[k * CURVEPATCH_BASIS_POINTS + i] = basis[i];
        }
    }
}

// de Casteljau on p[0..n] at t, returning d[k] = d^k/dt^k of the curve for
// k = 0..order (zero above n). After r reductions p[0..n-r] are the level-r
// points, a degree n - r polynomial's coefficients on [t, 1]'s blossom, and
//   C^(k)(t) = n! / (n - k)! * Delta^k p^(n-k)_0      (forward difference)
// so each derivative is read off at its level: no separate hodograph pass.
// p is overwritten.
void de_casteljau_derivatives(inout realvec4 p[CURVEPATCH_MAX_POINTS], int n, real t, int order,
                              out realvec4 d[CURVEPATCH_MAX_ORDER + 1]) {
    real s = real(1) - t;
    for (int k = 0; k <= CURVEPATCH_MAX_ORDER; ++k) {
        d[k] = realvec4(0);
    }
    for (int r = 0; r <= n; ++r) {
        int m = n - r;
        if (r > 0) {
            for (int i = 0; i < m + 1; ++i) {
                p[i] = s * p[i] + t * p[i + 1];
            }
        }
        if (m <= order) {
            realvec4 diff[CURVEPATCH_MAX_ORDER + 1];
            for (int i = 0; i <= m; ++i) {
                diff[i] = p[i];
            }
            for (int level = 1; level <= m; ++level) {
                for (int i = 0; i <= m - level; ++i) {
                    diff[i] = diff[i + 1] - diff[i];
                }
            }
            d[m] = falling_factorial(n, m) * diff[0];
        }
    }
}
