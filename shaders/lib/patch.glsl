// Tensor-product Bezier patches from the storage buffers (lib/buffers.glsl):
// position, partial derivatives and the unit normal with the CPU reference's
// degenerate-point fallback (geometry/patch.py normal, geometry/_surface.py
// unit_normals / limit_normals).
//
//   S(u, v) = sum_i sum_j b_i^m(u) b_j^n(v) H_ij,  H_ij = (w_ij P_ij, w_ij)
//
// Parameters travel as pairs (t, 1 - t): the tessellation stage and the
// compute tessellator build both members by one division each
// (subdomain_pair, grid_pair below), so the neighbour
// that runs a shared edge the other way holds the same pair swapped, bit
// for bit, and never a rounded 1 - t of its own.
//
// Shared edges are bit-identical. On the patch boundary (a member of a pair
// exactly 0) the net is read through a view (PatchView): `a` runs from the
// boundary into the patch, `b` along the boundary in a canonical direction
// that both patches of an edge agree on from the edge's control points
// alone (edge_order). The evaluation is then the same code on the same
// numbers in the same order on both sides: the edge row contracted along
// `b`, the other rows multiplied by basis values that are exactly 0. The
// normal on the boundary is the same formula from the same data too:
// cross(S_a, S_b) with S_b the shared edge's own derivative and S_a the
// patch's cross-boundary derivative from the differences of its first two
// rows; a seam whose stored nets mirror each other (C1 in float) gets
// normals equal up to orientation, bit for bit.

#include "buffers.glsl"
#include "rational.glsl"

#if CURVEPATCH_MAX_ORDER < 3
#error "lib/patch.glsl needs CURVEPATCH_MAX_ORDER >= 3 (third derivatives for the limit normal)"
#endif

struct PatchPoint {
    realvec3 position;
    realvec3 du;       // dS/du
    realvec3 dv;       // dS/dv
    realvec3 normal;   // unit
};

// A patch's net in the parameter frame (a, b): view point (i, j) is
// control_points[base + i * stride.x + j * stride.y], i = 0..degree.x,
// j = 0..degree.y. The identity view has (a, b) = (u, v); reversing a
// direction or swapping the two only changes base and strides.
struct PatchView {
    int base;
    ivec2 stride;
    ivec2 degree;
    bool rational;
};

realvec4 view_point(PatchView view, int i, int j) {
    return control_points[view.base + i * view.stride.x + j * view.stride.y];
}

// (a, b) = (u, v), or (v, u) when transposed.
PatchView patch_view(PatchRecord p, bool transposed) {
    ivec2 stride = ivec2(p.degree_v + 1, 1);
    ivec2 degree = ivec2(p.degree_u, p.degree_v);
    return transposed ? PatchView(p.first_point, stride.yx, degree.yx, p.rational)
                      : PatchView(p.first_point, stride, degree, p.rational);
}

// The view with direction `axis` (0: a, 1: b) reversed, index k -> degree - k.
PatchView reversed_view(PatchView view, int axis) {
    view.base += view.degree[axis] * view.stride[axis];
    view.stride[axis] = -view.stride[axis];
    return view;
}

// (t, 1 - t) of a parameter given alone (the compute evaluator, per-pixel use).
realvec2 parameter_pair(real t) {
    precise realvec2 pair = realvec2(t, real(1) - t);
    return pair;
}

// (k / n, (n - k) / n): grid parameter k of n and its complement, each by
// one division, so a neighbour that numbers the grid the other way holds
// the same pair swapped.
realvec2 grid_pair(int k, int n) {
    precise realvec2 pair = realvec2(real(k), real(n - k)) / real(n);
    return pair;
}

// Sub-domain coordinate c (gl_TessCoord.x or .y) of sub-domain `subdomain` of `count`:
//   ((subdomain + c) / count, ((count - 1 - subdomain) + (1 - c)) / count),
// each by one division. The tessellator's edge coordinates come in exact
// complements (1 - c is exact and is the coordinate the neighbour gets:
// GL 4.6 section 11.2.2 invariance, measured on llvmpipe in docs/gpu.md),
// so the patch across a shared edge that runs it the other way holds the
// same pair swapped, and the two sub-domains on either side of a sub-domain
// border hold the same pair.
realvec2 subdomain_pair(int subdomain, int count, float coordinate) {
    precise realvec2 pair = realvec2(real(subdomain) + real(coordinate), real(count - 1 - subdomain) + real(1.0 - coordinate))
                            / real(count);
    return pair;
}

// Row 0 of the view (the edge b runs along) against its reverse,
// lexicographically by point, then by (x, y, z, w): -1 if the row comes
// first, 1 if its reverse does, 0 for a palindrome. Two patches that share
// the edge see it in opposite or equal directions and therefore agree on
// the canonical one.
int edge_order(PatchView view) {
    int n = view.degree.y;
    for (int k = 0; 2 * k < n; ++k) {
        realvec4 first = view_point(view, 0, k);
        realvec4 last = view_point(view, 0, n - k);
        if (first.x != last.x) return first.x < last.x ? -1 : 1;
        if (first.y != last.y) return first.y < last.y ? -1 : 1;
        if (first.z != last.z) return first.z < last.z ? -1 : 1;
        if (first.w != last.w) return first.w < last.w ? -1 : 1;
    }
    return 0;
}

// h[a][b] = d^(a+b) H / da^a db^b of the view at the pairs (pa, pb) for
// a + b <= order (order <= 3). Contracts along b first (rows), then along a.
// On the boundary a = 0 (pa.x == 0) the first derivative across it is
//   H_a = m sum_j b_j(b) (H_1j - H_0j)   (m = degree along a)
// from the row differences, so that mirrored nets give mirrored H_a.
void patch_homogeneous_table(PatchView view, realvec2 pa, realvec2 pb, int order,
                             out realvec4 h[CURVEPATCH_TABLE_SIZE][CURVEPATCH_TABLE_SIZE]) {
    for (int a = 0; a < CURVEPATCH_TABLE_SIZE; ++a) {
        for (int b = 0; b < CURVEPATCH_TABLE_SIZE; ++b) {
            h[a][b] = realvec4(0);
        }
    }
    int m = view.degree.x;
    int n = view.degree.y;
    real ba[CURVEPATCH_BASIS_TABLE_SIZE];
    real bb[CURVEPATCH_BASIS_TABLE_SIZE];
    bernstein_table(m, pa, order, ba);
    bernstein_table(n, pb, order, bb);
    // Constant trip counts with run-time guards: the compiler unrolls these
    // and every local-array index is a constant (see lib/bernstein.glsl).
    for (int i = 0; i < CURVEPATCH_BASIS_POINTS; ++i) {
        if (i > m) {
            continue;
        }
        precise realvec4 row[CURVEPATCH_TABLE_SIZE];
        for (int b = 0; b < CURVEPATCH_TABLE_SIZE; ++b) {
            row[b] = realvec4(0);
        }
        for (int j = 0; j < CURVEPATCH_BASIS_POINTS; ++j) {
            if (j > n) {
                continue;
            }
            realvec4 c = view_point(view, i, j);
            for (int b = 0; b < CURVEPATCH_TABLE_SIZE; ++b) {
                row[b] += bb[b * CURVEPATCH_BASIS_POINTS + j] * c;
            }
        }
        for (int a = 0; a < CURVEPATCH_TABLE_SIZE; ++a) {
            for (int b = 0; b < CURVEPATCH_TABLE_SIZE - a; ++b) {
                h[a][b] += ba[a * CURVEPATCH_BASIS_POINTS + i] * row[b];
            }
        }
    }
    if (pa.x == real(0) && m >= 1) {
        precise realvec4 across = realvec4(0);
        for (int j = 0; j < CURVEPATCH_BASIS_POINTS; ++j) {
            if (j <= n) {
                across += bb[j] * (view_point(view, 1, j) - view_point(view, 0, j));
            }
        }
        h[1][0] = real(m) * across;
    }
}

// Whether this program's tables hold degrees (m, n) (< CURVEPATCH_BASIS_POINTS each).
bool degrees_fit(int m, int n) {
    return max(m, n) < CURVEPATCH_BASIS_POINTS;
}

// s[a][b] = d^(a+b) S / da^a db^b of the projected view, a + b <= order
// (NaN for a patch above the program's degree capacity).
void patch_view_table(PatchView view, realvec2 pa, realvec2 pb, int order,
                      out realvec3 s[CURVEPATCH_TABLE_SIZE][CURVEPATCH_TABLE_SIZE]) {
    if (!degrees_fit(view.degree.x, view.degree.y)) {
        for (int a = 0; a < CURVEPATCH_TABLE_SIZE; ++a) {
            for (int b = 0; b < CURVEPATCH_TABLE_SIZE; ++b) {
                s[a][b] = realvec3(real_nan());
            }
        }
        return;
    }
    realvec4 h[CURVEPATCH_TABLE_SIZE][CURVEPATCH_TABLE_SIZE];
    patch_homogeneous_table(view, pa, pb, order, h);
    if (view.rational) {
        project_patch_table(h, s);
        return;
    }
    // Polynomial: w = 1 exactly, no division (the basis sums to 1 only up to rounding).
    for (int a = 0; a < CURVEPATCH_TABLE_SIZE; ++a) {
        for (int b = 0; b < CURVEPATCH_TABLE_SIZE; ++b) {
            s[a][b] = h[a][b].xyz;
        }
    }
}

// s[a][b] = d^(a+b) S / du^a dv^b of patch p at (u, v), a + b <= order.
void patch_table(PatchRecord p, real u, real v, int order,
                 out realvec3 s[CURVEPATCH_TABLE_SIZE][CURVEPATCH_TABLE_SIZE]) {
    patch_view_table(patch_view(p, false), parameter_pair(u), parameter_pair(v), order, s);
}

// Limit normal at a point where Su x Sv degenerates (a collapsed edge or
// pole, e.g. the teapot's lid apex), from the table s (order 3) there, as in
// the CPU reference: approach along (u + h a, v + h b), where (a, b) = +-1
// point towards the domain centre. With the Taylor coefficients
//   Su_0 = S_u,  Su_1 = a S_uu + b S_uv,  Su_2 = (S_uuu + 2 a b S_uuv + S_uvv) / 2
//   Sv_0 = S_v,  Sv_1 = a S_uv + b S_vv,  Sv_2 = (S_uuv + 2 a b S_uvv + S_vvv) / 2
// (a^2 = b^2 = 1), Su x Sv = sum_k h^k C_k with C_k = sum_(i+j=k) Su_i x Sv_j,
// and the normal tends to C_k / |C_k| for the first C_k that is not
// negligible against sum_(i+j=k) |Su_i| |Sv_j|. The GPU tries k = 1, 2 (third
// derivatives); a patch degenerate beyond that gets the largest candidate
// (the CPU raises an error there), or +z if every candidate is zero.
// Written out term by term: loops over binomials here are slow to JIT on
// llvmpipe inside the evaluator's order loop (docs/gpu.md).
realvec3 limit_normal(in realvec3 s[CURVEPATCH_TABLE_SIZE][CURVEPATCH_TABLE_SIZE], real a, real b) {
    realvec3 su0 = s[1][0];
    realvec3 sv0 = s[0][1];
    realvec3 su1 = a * s[2][0] + b * s[1][1];
    realvec3 sv1 = a * s[1][1] + b * s[0][2];
    realvec3 su2 = real(0.5) * (s[3][0] + real(2) * a * b * s[2][1] + s[1][2]);
    realvec3 sv2 = real(0.5) * (s[2][1] + real(2) * a * b * s[1][2] + s[0][3]);
    realvec3 c1 = cross(su0, sv1) + cross(su1, sv0);
    real size1 = length(su0) * length(sv1) + length(su1) * length(sv0);
    realvec3 c2 = cross(su0, sv2) + cross(su1, sv1) + cross(su2, sv0);
    real size2 = length(su0) * length(sv2) + length(su1) * length(sv1) + length(su2) * length(sv0);
    real length1 = length(c1);
    real length2 = length(c2);
    if (length1 > CURVEPATCH_DEGENERATE_RATIO * size1) {
        return c1 / length1;
    }
    if (length2 > CURVEPATCH_DEGENERATE_RATIO * size2) {
        return c2 / length2;
    }
    realvec3 best = cross(su0, sv0);
    real best_length = length(best);
    if (length1 > best_length) {
        best = c1;
        best_length = length1;
    }
    if (length2 > best_length) {
        best = c2;
        best_length = length2;
    }
    return best_length > real(0) ? best / best_length : realvec3(0, 0, 1);
}

// Position, partials and unit normal (Su x Sv) / |Su x Sv| of patch `index`
// at the parameter pairs pu = (u, 1 - u), pv = (v, 1 - v); where
// |Su x Sv| <= RATIO (|Su|^2 + |Sv|^2) the normal is the limit normal above
// (CURVEPATCH_DEGENERATE_RATIO in lib/precision.glsl).
//
// The view: the identity inside the patch; on the boundary (u or v exactly
// 0 or 1; at a corner the u edge) a runs into the patch from that edge and
// b along it in the edge's canonical direction (edge_order; a palindromic
// edge, e.g. a collapsed one, is oriented so that b <= 1/2). Reversals and
// the swap map back exactly: S_u, S_v are +-S_a, +-S_b, and
// Su x Sv = orientation * (S_a x S_b) with orientation = +-1.
//
// One table call site, in a loop whose trip count depends on the data (first
// order 1, then order 3 only at degenerate points): the compiler keeps one
// copy of the table code instead of inlining two (half the code to JIT).
PatchPoint evaluate_patch_pairs(int index, realvec2 pu, realvec2 pv) {
    PatchRecord p = patch_record(index);
    if (!degrees_fit(p.degree_u, p.degree_v)) {
        realvec3 nan3 = realvec3(real_nan());
        return PatchPoint(nan3, nan3, nan3, nan3);
    }
    bool on_u_edge = pu.x == real(0) || pu.y == real(0);
    bool on_v_edge = pv.x == real(0) || pv.y == real(0);
    bool transposed = on_v_edge && !on_u_edge;
    PatchView view = patch_view(p, transposed);
    realvec2 pa = transposed ? pv : pu;
    realvec2 pb = transposed ? pu : pv;
    // Directions towards the domain centre for the limit normal, in (a, b).
    real toward_a = pa.x < real(0.5) ? real(1) : real(-1);
    real toward_b = pb.x < real(0.5) ? real(1) : real(-1);
    real sign_a = real(1);
    real sign_b = real(1);
    if (on_u_edge || on_v_edge) {
        if (pa.y == real(0)) {
            view = reversed_view(view, 0);
            pa = pa.yx;
            sign_a = real(-1);
        }
        int direction = edge_order(view);
        if (direction > 0 || (direction == 0 && pb.x > pb.y)) {
            view = reversed_view(view, 1);
            pb = pb.yx;
            sign_b = real(-1);
        }
    }
    real orientation = sign_a * sign_b * (transposed ? real(-1) : real(1));
    PatchPoint result;
    realvec3 s[CURVEPATCH_TABLE_SIZE][CURVEPATCH_TABLE_SIZE];
    int order = 1;
    while (true) {
        patch_view_table(view, pa, pb, order, s);
        if (order == 1) {
            realvec3 sa = s[1][0];
            realvec3 sb = s[0][1];
            result.position = s[0][0];
            result.du = transposed ? sign_b * sb : sign_a * sa;
            result.dv = transposed ? sign_a * sa : sign_b * sb;
            realvec3 c0 = cross(sa, sb);
            real length0 = length(c0);
            if (length0 > CURVEPATCH_DEGENERATE_RATIO * (dot(sa, sa) + dot(sb, sb))) {
                result.normal = orientation * (c0 / length0);
                return result;
            }
            order = 3;
        } else {
            result.normal = orientation * limit_normal(s, toward_a * sign_a, toward_b * sign_b);
            return result;
        }
    }
}

// evaluate_patch_pairs at (u, v) given alone (pairs (u, 1 - u), (v, 1 - v)).
PatchPoint evaluate_patch(int index, real u, real v) {
    return evaluate_patch_pairs(index, parameter_pair(u), parameter_pair(v));
}
