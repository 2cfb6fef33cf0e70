#version 430
// Tessellation control for Bezier patches: chooses per-edge and inner levels
// (lib/tess_uniforms.glsl) and passes the patch and its sub-domain cell on.
// gl_TessLevelOuter[0..3] belong to the edges u = 0, v = 0, u = 1, v = 1
// (gl_TessCoord.xy = (u, v) in tess/patch.tese); inner[0] runs along u.
// Sub-domain cells on the patch boundary take the edge's own count, inner
// cell borders the patch's inner count: both sides of every border agree.
#include "lib/buffers.glsl"
#include "lib/tess_levels.glsl"
#include "lib/tess_uniforms.glsl"

layout(vertices = 1) out;

flat in int v_primitive[];
flat in int v_subdomain[];
patch out int tc_primitive;
patch out ivec2 tc_cell;

void set_levels(float u0, float v0, float u1, float v1, float inner_u, float inner_v) {
    gl_TessLevelOuter[0] = u0;
    gl_TessLevelOuter[1] = v0;
    gl_TessLevelOuter[2] = u1;
    gl_TessLevelOuter[3] = v1;
    gl_TessLevelInner[0] = inner_u;
    gl_TessLevelInner[1] = inner_v;
}

// Count for one edge curve: net entries q[first + k * stride], k = 0..degree.
float edge_count(in vec4 net[CURVEPATCH_TESS_NET_POINTS], int first, int stride, int degree, bool rational, float tolerance) {
    vec4 edge[CURVEPATCH_TESS_NET_POINTS];
    for (int k = 0; k <= degree; ++k) {
        edge[k] = net[first + k * stride];
    }
    BendBounds bounds = second_derivative_bounds(edge, degree, 0, rational);
    return segment_count(bounds.uu / 8.0, tolerance);
}

void main() {
    int subdivisions = max(u_subdivisions, 1);
    ivec2 cell = ivec2(v_subdomain[0] % subdivisions, v_subdomain[0] / subdivisions);
    if (gl_InvocationID == 0) {
        tc_primitive = v_primitive[0];
        tc_cell = cell;
    }
    gl_out[gl_InvocationID].gl_Position = vec4(0.0);
    if (u_level_mode == CURVEPATCH_LEVELS_FIXED) {
        // This cell's shares of the N = u_level segments along u and v (lib/tess_uniforms.glsl).
        float along_u = clamp(fixed_count(cell.x), 1.0, u_max_level);
        float along_v = clamp(fixed_count(cell.y), 1.0, u_max_level);
        set_levels(along_v, along_u, along_v, along_u, along_u, along_v);
        return;
    }
    PatchRecord p = patch_record(v_primitive[0]);
    int m = p.degree_u;
    int n = p.degree_v;
    bool bounded = true;
    vec4 net[CURVEPATCH_TESS_NET_POINTS];
    for (int i = 0; i <= m; ++i) {
        for (int j = 0; j <= n; ++j) {
            net[i * (n + 1) + j] = level_net_homogeneous(vec4(patch_control_point(p, i, j)), p.rational, bounded);
        }
    }
    if (!bounded) {
        set_levels(u_max_level, u_max_level, u_max_level, u_max_level, u_max_level, u_max_level);
        return;
    }
    bool rational = p.rational || u_level_mode == CURVEPATCH_LEVELS_SCREEN;
    float tolerance = level_tolerance();
    BendBounds bounds = second_derivative_bounds(net, m, n, rational);
    float inner_u = segment_count((bounds.uu + bounds.uv) / 4.0, tolerance);
    float inner_v = segment_count((bounds.vv + bounds.uv) / 4.0, tolerance);
    float edge_u0 = inner_v, edge_v0 = inner_u, edge_u1 = inner_v, edge_v1 = inner_u;
    // The patch edges this cell lies on, as bits in gl_TessLevelOuter order (u0, v0, u1, v1). A loop
    // over them, whose trip count the compiler cannot know, keeps one copy of the bound code instead
    // of four (a quarter second less JIT on llvmpipe).
    int edges = (cell.x == 0 ? 1 : 0) | (cell.y == 0 ? 2 : 0) | (cell.x == subdivisions - 1 ? 4 : 0)
              | (cell.y == subdivisions - 1 ? 8 : 0);
    while (edges != 0) {
        int e = findLSB(edges);
        edges &= edges - 1;
        bool u_edge = e == 0 || e == 2;
        bool far = e >= 2;
        int first = u_edge ? (far ? m * (n + 1) : 0) : (far ? n : 0);
        float count = edge_count(net, first, u_edge ? 1 : n + 1, u_edge ? n : m, rational, tolerance);
        if (e == 0) edge_u0 = count;
        if (e == 1) edge_v0 = count;
        if (e == 2) edge_u1 = count;
        if (e == 3) edge_v1 = count;
    }
    set_levels(subdomain_level(edge_u0), subdomain_level(edge_v0), subdomain_level(edge_u1), subdomain_level(edge_v1),
               subdomain_level(inner_u), subdomain_level(inner_v));
}
