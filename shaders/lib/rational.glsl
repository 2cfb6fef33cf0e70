// Rational (homogeneous) evaluation: derivatives of P = A / w from the
// derivatives of H = (A, w), mirroring geometry/bezier.py (curves) and
// geometry/_surface.py rational_table (surfaces).

#include "bernstein.glsl"

// Curves, Leibniz on A = w P:
//   P^(k) = (A^(k) - sum_(j=1..k) C(k, j) w^(j) P^(k-j)) / w
void project_curve_derivatives(in realvec4 h[CURVEPATCH_MAX_ORDER + 1], int order,
                               out realvec3 p[CURVEPATCH_MAX_ORDER + 1]) {
    for (int k = 0; k <= CURVEPATCH_MAX_ORDER; ++k) {
        p[k] = realvec3(0);
    }
    real w = h[0].w;
    for (int k = 0; k <= order; ++k) {
        realvec3 acc = h[k].xyz;
        for (int j = 1; j <= k; ++j) {
            acc -= binomial(k, j) * h[j].w * p[k - j];
        }
        p[k] = acc / w;
    }
}

// Surfaces: the order of the derivative tables T[a][b] = d^(a+b) / du^a dv^b.
#define CURVEPATCH_TABLE_SIZE 4

// Leibniz in two variables on A = w S:
//   S^(k,l) = (A^(k,l) - sum_((i,j) != (0,0)) C(k,i) C(l,j) w^(i,j) S^(k-i,l-j)) / w
// solved in increasing k + l up to 3, written out term by term: the loop
// form is slow to JIT on llvmpipe inside the patch evaluator's order loop
// (docs/gpu.md). Entries above the table's order come from zero
// derivatives of H and are zero.
void project_patch_table(in realvec4 h[CURVEPATCH_TABLE_SIZE][CURVEPATCH_TABLE_SIZE],
                         out realvec3 s[CURVEPATCH_TABLE_SIZE][CURVEPATCH_TABLE_SIZE]) {
#define CP_W(K, L) h[K][L].w
    real w = h[0][0].w;
    for (int k = 0; k < CURVEPATCH_TABLE_SIZE; ++k) {
        for (int l = 0; l < CURVEPATCH_TABLE_SIZE; ++l) {
            s[k][l] = realvec3(0);
        }
    }
    s[0][0] = h[0][0].xyz / w;
    s[1][0] = (h[1][0].xyz - CP_W(1, 0) * s[0][0]) / w;
    s[0][1] = (h[0][1].xyz - CP_W(0, 1) * s[0][0]) / w;
    s[2][0] = (h[2][0].xyz - real(2) * CP_W(1, 0) * s[1][0] - CP_W(2, 0) * s[0][0]) / w;
    s[1][1] = (h[1][1].xyz - CP_W(1, 0) * s[0][1] - CP_W(0, 1) * s[1][0] - CP_W(1, 1) * s[0][0]) / w;
    s[0][2] = (h[0][2].xyz - real(2) * CP_W(0, 1) * s[0][1] - CP_W(0, 2) * s[0][0]) / w;
    s[3][0] = (h[3][0].xyz - real(3) * CP_W(1, 0) * s[2][0] - real(3) * CP_W(2, 0) * s[1][0]
               - CP_W(3, 0) * s[0][0]) / w;
    s[2][1] = (h[2][1].xyz - real(2) * CP_W(1, 0) * s[1][1] - CP_W(2, 0) * s[0][1] - CP_W(0, 1) * s[2][0]
               - real(2) * CP_W(1, 1) * s[1][0] - CP_W(2, 1) * s[0][0]) / w;
    s[1][2] = (h[1][2].xyz - real(2) * CP_W(0, 1) * s[1][1] - CP_W(0, 2) * s[1][0] - CP_W(1, 0) * s[0][2]
               - real(2) * CP_W(1, 1) * s[0][1] - CP_W(1, 2) * s[0][0]) / w;
    s[0][3] = (h[0][3].xyz - real(3) * CP_W(0, 1) * s[0][2] - real(3) * CP_W(0, 2) * s[0][1]
               - CP_W(0, 3) * s[0][0]) / w;
#undef CP_W
}
