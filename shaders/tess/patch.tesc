#version 430
// Tessellation control for Bezier patches: chooses per-edge and inner levels
// (lib/tess_uniforms.glsl) and passes the patch and its sub-domain on.
// gl_TessLevelOuter[0..3] belong to the edges u = 0, v = 0, u = 1, v = 1
// (gl_TessCoord.xy = (u, v) in tess/patch.tese); inner[0] runs along u.
// Sub-domains on the patch boundary take the edge's own count, inner
// sub-domain borders the patch's inner count: both sides of every border agree.
#include "lib/tess_levels.glsl"

layout(vertices = 1) out;

flat in int v_primitive[];
flat in int v_subdomain[];
patch out int tc_primitive;
patch out ivec2 tc_subdomain;

void set_levels(float u0, float v0, float u1, float v1, float inner_u, float inner_v) {
    gl_TessLevelOuter[0] = u0;
    gl_TessLevelOuter[1] = v0;
    gl_TessLevelOuter[2] = u1;
    gl_TessLevelOuter[3] = v1;
    gl_TessLevelInner[0] = inner_u;
    gl_TessLevelInner[1] = inner_v;
}

void main() {
    int subdivisions = max(u_subdivisions, 1);
    ivec2 subdomain = ivec2(v_subdomain[0] % subdivisions, v_subdomain[0] / subdivisions);
    if (gl_InvocationID == 0) {
        tc_primitive = v_primitive[0];
        tc_subdomain = subdomain;
    }
    gl_out[gl_InvocationID].gl_Position = vec4(0.0);
    if (u_level_mode == CURVEPATCH_LEVELS_UNIFORM) {
        // This sub-domain's shares of the N = u_level segments along u and v (lib/tess_uniforms.glsl).
        float along_u = clamp(uniform_count(subdomain.x), 1.0, u_max_level);
        float along_v = clamp(uniform_count(subdomain.y), 1.0, u_max_level);
        set_levels(along_v, along_u, along_v, along_u, along_u, along_v);
        return;
    }
    PatchRecord p = patch_record(v_primitive[0]);
    int m = p.degree_u;
    int n = p.degree_v;
    bool bounded = true;
    vec4 net[CURVEPATCH_TESS_NET_POINTS];
    float denominator = level_net(p.first_point, 1, (m + 1) * (n + 1), p.rational,
                                  denominator_bounds[5 * v_primitive[0]], net, bounded);
    if (!bounded) {
        set_levels(u_max_level, u_max_level, u_max_level, u_max_level, u_max_level, u_max_level);
        return;
    }
    bool rational = p.rational || u_level_mode == CURVEPATCH_LEVELS_SCREEN;
    float tolerance = level_tolerance();
    BendBounds bounds = second_derivative_bounds(net, m, n, rational, denominator);
    vec2 inner = patch_inner_counts(bounds, tolerance);
    float inner_u = inner.x;
    float inner_v = inner.y;
    float edge_u0 = inner_v, edge_v0 = inner_u, edge_u1 = inner_v, edge_v1 = inner_u;
    // The patch edges this sub-domain lies on, as bits in gl_TessLevelOuter order (u0, v0, u1, v1). A loop
    // over them, whose trip count the compiler cannot know, keeps one copy of the bound code instead
    // of four (less code to JIT, docs/gpu.md).
    int edges = (subdomain.x == 0 ? 1 : 0) | (subdomain.y == 0 ? 2 : 0) | (subdomain.x == subdivisions - 1 ? 4 : 0)
              | (subdomain.y == subdivisions - 1 ? 8 : 0);
    while (edges != 0) {
        int e = findLSB(edges);
        edges &= edges - 1;
        // A net with a weight <= 0 is centred on its own corners: each edge is gathered on its own.
        float count = denominator > 0.0
            ? patch_edge_level_count(p, e, denominator_bounds[5 * v_primitive[0] + 1 + e], tolerance)
            : patch_edge_count(net, m, n, e, rational, tolerance);
        if (e == 0) edge_u0 = count;
        if (e == 1) edge_v0 = count;
        if (e == 2) edge_u1 = count;
        if (e == 3) edge_v1 = count;
    }
    set_levels(subdomain_level(edge_u0), subdomain_level(edge_v0), subdomain_level(edge_u1), subdomain_level(edge_v1),
               subdomain_level(inner_u), subdomain_level(inner_v));
}
