// Segment counts from a chordal tolerance. The CPU mirror is
// geometry/tessellate.py net_segment_counts (tests/test_level_mirror.py runs
// both on the same nets).
//
// A grid of cells hu x hv on a patch has chordal error
//   E <= (1/8) (M_uu hu^2 + 2 M_uv hu hv + M_vv hv^2)
// with M >= sup |S_uu|, |S_uv|, |S_vv|. Polynomial patches (Wang's bound in
// two variables): M_uu = m (m-1) max |D_u^2 P| and so on. Rational patches
// (and every screen-space net, since perspective makes it rational):
// quotient-rule bounds with w_min = min w_ij (a lower bound of w(u, v) for
// positive weights) and R = max |P_ij - centre| (the hull's radius). A net
// with a weight <= 0 leaves its hull, and min w_ij bounds nothing: there
// the net is centred, rows a_ij = w_ij (P_ij - c) (no division, so a weight
// may be 0), w_min is a lower bound of |w(u, v)| uploaded with the net
// (lib/buffers.glsl DENOMINATORS, from subdividing w's Bernstein
// coefficients until they share a sign) and R = max |a_ij| / w_min, since
// |S - c| = |a(u, v)| / |w(u, v)| (level_net). Counts:
//   inner nu = ceil(sqrt((M_uu + M_uv) / (4 tol))),  nv likewise,
//   an edge curve alone: ceil(sqrt(M / (8 tol)))  (Wang's formula).
//
// Second differences are summed as (q[i+2] + q[i]) - 2 q[i+1], which is
// exactly symmetric under reversal: an edge shared by two patches that run
// it in opposite directions gets bit-identical bounds (crack-free levels).
//
// Nets are vec4 (x, y, z, w): Euclidean point and weight, or centred rows
// (a, w), row-major [i * (n + 1) + j], at most CURVEPATCH_TESS_NET_POINTS
// points.

#include "buffers.glsl"
#include "tess_uniforms.glsl"

#ifndef CURVEPATCH_TESS_NET_POINTS
#define CURVEPATCH_TESS_NET_POINTS 64
#endif
// Longest row or column of a net: a patch program's CURVEPATCH_BASIS_POINTS
// (degree + 1 per direction, 8 unless the program is built for lower
// degrees; lib/bernstein.glsl), a curve's points for curves.
#ifndef CURVEPATCH_TESS_SIDE
#ifdef CURVEPATCH_BASIS_POINTS
#define CURVEPATCH_TESS_SIDE CURVEPATCH_BASIS_POINTS
#else
#define CURVEPATCH_TESS_SIDE 8
#endif
#endif
// The bound loops run CURVEPATCH_TESS_ROWS x CURVEPATCH_TESS_COLUMNS guarded
// iterations (unrolled): a curve program sets COLUMNS to 1, since its nets
// are one row (n = 0), so that it does not pay for SIDE^2 guarded bodies.
#ifndef CURVEPATCH_TESS_ROWS
#define CURVEPATCH_TESS_ROWS CURVEPATCH_TESS_SIDE
#endif
#ifndef CURVEPATCH_TESS_COLUMNS
#define CURVEPATCH_TESS_COLUMNS CURVEPATCH_TESS_SIDE
#endif

struct BendBounds {
    float uu;
    float uv;
    float vv;
};

// (M_uu, M_uv, M_vv) of the (m + 1) x (n + 1) net q (n = 0 for a curve).
// denominator 0: rows (P, w), all weights > 0 (or polynomial); denominator
// > 0: centred rows (a, w) of a rational net and that lower bound of |w|.
BendBounds second_derivative_bounds(in vec4 q[CURVEPATCH_TESS_NET_POINTS], int m, int n, bool rational,
                                    float denominator) {
    bool centred = denominator > 0.0;
    bool scaled = rational && !centred;
    int columns = n + 1;
    vec3 lo = q[0].xyz;
    vec3 hi = q[0].xyz;
    float w_min = q[0].w;
    for (int k = 0; k < CURVEPATCH_TESS_NET_POINTS; ++k) {
        if (k < (m + 1) * columns) {
            lo = min(lo, q[k].xyz);
            hi = max(hi, q[k].xyz);
            w_min = min(w_min, q[k].w);
        }
    }
    // Polynomial nets use the points themselves (centre 0, weights 1).
    vec3 centre = scaled ? 0.5 * (lo + hi) : vec3(0.0);
    float radius = 0.0;
    float a_max = 0.0;
    float a_u = 0.0, a_v = 0.0, a_uu = 0.0, a_vv = 0.0, a_uv = 0.0;
    float w_u = 0.0, w_v = 0.0, w_uu = 0.0, w_vv = 0.0, w_uv = 0.0;
    // Constant trip counts with guards (unrolled; constant indices): llvmpipe
    // mis-evaluates the run-time-indexed form of these loops.
    for (int i = 0; i < CURVEPATCH_TESS_ROWS; ++i) {
        for (int j = 0; j < CURVEPATCH_TESS_COLUMNS; ++j) {
            if (i > m || j > n) {
                continue;
            }
            vec4 p = q[i * columns + j];
            radius = max(radius, length(p.xyz - centre));
            // a = w (P - centre), w: first and second differences along u, v and mixed.
            #define CP_A(I, J) (scaled ? q[(I) * columns + (J)].w * (q[(I) * columns + (J)].xyz - centre) : q[(I) * columns + (J)].xyz)
            #define CP_W(I, J) (q[(I) * columns + (J)].w)
            a_max = max(a_max, length(CP_A(i, j)));
            if (i + 1 <= m) {
                a_u = max(a_u, length(CP_A(i + 1, j) - CP_A(i, j)));
                w_u = max(w_u, abs(CP_W(i + 1, j) - CP_W(i, j)));
            }
            if (j + 1 <= n) {
                a_v = max(a_v, length(CP_A(i, j + 1) - CP_A(i, j)));
                w_v = max(w_v, abs(CP_W(i, j + 1) - CP_W(i, j)));
            }
            if (i + 2 <= m) {
                a_uu = max(a_uu, length((CP_A(i + 2, j) + CP_A(i, j)) - 2.0 * CP_A(i + 1, j)));
                w_uu = max(w_uu, abs((CP_W(i + 2, j) + CP_W(i, j)) - 2.0 * CP_W(i + 1, j)));
            }
            if (j + 2 <= n) {
                a_vv = max(a_vv, length((CP_A(i, j + 2) + CP_A(i, j)) - 2.0 * CP_A(i, j + 1)));
                w_vv = max(w_vv, abs((CP_W(i, j + 2) + CP_W(i, j)) - 2.0 * CP_W(i, j + 1)));
            }
            if (i + 1 <= m && j + 1 <= n) {
                a_uv = max(a_uv, length(CP_A(i + 1, j + 1) - CP_A(i + 1, j) - CP_A(i, j + 1) + CP_A(i, j)));
                w_uv = max(w_uv, abs(CP_W(i + 1, j + 1) - CP_W(i + 1, j) - CP_W(i, j + 1) + CP_W(i, j)));
            }
            #undef CP_A
            #undef CP_W
        }
    }
    float fm = float(m);
    float fn = float(n);
    a_u *= fm; w_u *= fm;
    a_v *= fn; w_v *= fn;
    a_uu *= fm * (fm - 1.0); w_uu *= fm * (fm - 1.0);
    a_vv *= fn * (fn - 1.0); w_vv *= fn * (fn - 1.0);
    a_uv *= fm * fn; w_uv *= fm * fn;
    if (!rational) {
        return BendBounds(a_uu, a_uv, a_vv);
    }
    if (centred) {
        w_min = denominator;
        radius = a_max / denominator;
    }
    float g_u = (a_u + w_u * radius) / w_min;
    float g_v = (a_v + w_v * radius) / w_min;
    return BendBounds(
        (a_uu + 2.0 * w_u * g_u + w_uu * radius) / w_min,
        (a_uv + w_u * g_v + w_v * g_u + w_uv * radius) / w_min,
        (a_vv + 2.0 * w_v * g_v + w_vv * radius) / w_min);
}

// max(1, ceil(sqrt(numerator / tolerance))) as a float level.
float segment_count(float numerator, float tolerance) {
    return max(1.0, ceil(sqrt(numerator / tolerance)));
}

// A patch's inner counts (along u, along v) from its net's bounds.
vec2 patch_inner_counts(BendBounds bounds, float tolerance) {
    return vec2(segment_count((bounds.uu + bounds.uv) / 4.0, tolerance),
                segment_count((bounds.vv + bounds.uv) / 4.0, tolerance));
}

// The count of patch edge `edge` (0..3: u = 0, v = 0, u = 1, v = 1, the
// gl_TessLevelOuter order) of the (m + 1) x (n + 1) net q: Wang's count of
// that edge curve's own control points, so two patches sharing the edge
// agree. The edge u = 0 is row i = 0 and runs along v. For nets of rows
// (P, w) (level_net's denominator 0); see patch_edge_level_count.
float patch_edge_count(in vec4 q[CURVEPATCH_TESS_NET_POINTS], int m, int n, int edge, bool rational, float tolerance) {
    bool u_edge = edge == 0 || edge == 2;
    bool far = edge >= 2;
    int first = u_edge ? (far ? m * (n + 1) : 0) : (far ? n : 0);
    int stride = u_edge ? 1 : n + 1;
    int degree = u_edge ? n : m;
    vec4 curve[CURVEPATCH_TESS_NET_POINTS];
    for (int k = 0; k <= degree; ++k) {
        curve[k] = q[first + k * stride];
    }
    BendBounds bounds = second_derivative_bounds(curve, degree, 0, rational, 0.0);
    return segment_count(bounds.uu / 8.0, tolerance);
}

// The level net of `count` homogeneous control points control_points[first
// + k * stride] (a curve piece, a patch's net, a patch edge) in the level
// space, and the denominator its bound takes (second_derivative_bounds).
// Every weight > 0 (or polynomial): rows level_net_homogeneous (P, w),
// denominator 0. Otherwise `object_bound` (DENOMINATORS, a lower bound of
// |w| on the domain, 0 where w may vanish) centres the rows on c, the
// midpoint of the first and last points (both ends have |w| >= object_bound
// > 0): object space (w (P - c), w) with denominator object_bound; screen
// space the clip image h' = MVP h of each row h = (w P, w), as
// (h'_pixel - h'.w pixel(c), 0, h'.w): its denominator h'.w(t) = w(t) W(C(t)),
// W the clip w, is at least object_bound W(c) - |grad W| max |w (P - c)|
// (|C(t) - c| <= max |w (P - c)| / object_bound), where that is positive (the
// whole primitive lies in front of the eye). `bounded` turns false where no
// bound exists.
float level_net(int first, int stride, int count, bool rational, float object_bound,
                out vec4 net[CURVEPATCH_TESS_NET_POINTS], inout bool bounded) {
    bool positive = true;
    for (int k = 0; k < count; ++k) {
        positive = positive && (!rational || control_points[first + k * stride].w > 0.0);
    }
    if (positive) {
        for (int k = 0; k < count; ++k) {
            net[k] = level_net_homogeneous(vec4(control_points[first + k * stride]), rational, bounded);
        }
        return 0.0;
    }
    if (!(object_bound > 0.0)) {
        bounded = false;
        return 0.0;
    }
    vec4 h0 = vec4(control_points[first]);
    vec4 h1 = vec4(control_points[first + (count - 1) * stride]);
    vec3 centre = 0.5 * (h0.xyz / h0.w + h1.xyz / h1.w);
    bool screen = u_level_mode == CURVEPATCH_LEVELS_SCREEN;
    vec4 centre_clip = u_projection * (u_view * (u_model * vec4(centre, 1.0)));
    vec2 centre_pixel = (centre_clip.xy / centre_clip.w * 0.5 + 0.5) * u_viewport;
    float a_max = 0.0;
    for (int k = 0; k < count; ++k) {
        vec4 h = vec4(control_points[first + k * stride]);
        vec3 a = h.xyz - h.w * centre;
        a_max = max(a_max, length(a));
        vec4 clip = u_projection * (u_view * (u_model * h));
        vec2 scaled_pixel = (clip.xy * 0.5 + 0.5 * clip.w) * u_viewport;
        net[k] = screen ? vec4(scaled_pixel - clip.w * centre_pixel, 0.0, clip.w) : vec4(a, h.w);
    }
    if (!screen) {
        return object_bound;
    }
    mat4 mvp = u_projection * u_view * u_model;
    vec3 gradient = vec3(mvp[0][3], mvp[1][3], mvp[2][3]);
    float front = object_bound * centre_clip.w - length(gradient) * a_max;
    if (!(front > 1e-6 * object_bound * max(1.0, length(centre_clip.xyz)))) {
        bounded = false;
        return 0.0;
    }
    return front;
}

// The count of patch edge `edge` (as patch_edge_count) from that edge's own
// control points and lower bound `object_bound` of |w| along it: a net with
// a weight <= 0 gathers each edge on its own (level_net), so two patches
// sharing the edge agree. gl_TessLevelOuter's cap where it has no bound.
float patch_edge_level_count(PatchRecord p, int edge, float object_bound, float tolerance) {
    int m = p.degree_u;
    int n = p.degree_v;
    bool u_edge = edge == 0 || edge == 2;
    bool far = edge >= 2;
    int first = p.first_point + (u_edge ? (far ? m * (n + 1) : 0) : (far ? n : 0));
    int degree = u_edge ? n : m;
    vec4 curve[CURVEPATCH_TESS_NET_POINTS];
    bool bounded = true;
    float denominator = level_net(first, u_edge ? 1 : n + 1, degree + 1, p.rational, object_bound, curve, bounded);
    if (!bounded) {
        return u_max_level * float(max(u_subdivisions, 1));
    }
    bool rational = p.rational || u_level_mode == CURVEPATCH_LEVELS_SCREEN;
    BendBounds bounds = second_derivative_bounds(curve, degree, 0, rational, denominator);
    return segment_count(bounds.uu / 8.0, tolerance);
}
