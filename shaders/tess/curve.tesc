#version 430
// Tessellation control for Bezier curve segments drawn as isolines
// (GL_PATCHES, patch_vertices = 1, vertex stage tess/patch.vert).
// gl_TessLevelOuter[0] = 1 line, gl_TessLevelOuter[1] = segments along it:
// this sub-domain's share of u_level (fixed; lib/tess_uniforms.glsl fixed_count)
// or Wang's count for the tolerance (lib/tess_levels.glsl) divided among the
// S = u_subdivisions sub-domains (instances).
#ifndef CURVEPATCH_MAX_POINTS
#define CURVEPATCH_MAX_POINTS 32
#endif
#define CURVEPATCH_TESS_NET_POINTS CURVEPATCH_MAX_POINTS
#define CURVEPATCH_TESS_ROWS CURVEPATCH_MAX_POINTS
#define CURVEPATCH_TESS_COLUMNS 1
#include "lib/buffers.glsl"
#include "lib/tess_levels.glsl"
#include "lib/tess_uniforms.glsl"

layout(vertices = 1) out;

flat in int v_primitive[];
flat in int v_subdomain[];
patch out int tc_primitive;
patch out int tc_piece;

void main() {
    if (gl_InvocationID == 0) {
        tc_primitive = v_primitive[0];
        tc_piece = v_subdomain[0];
    }
    gl_out[gl_InvocationID].gl_Position = vec4(0.0);
    gl_TessLevelOuter[0] = 1.0;
    if (u_level_mode == CURVEPATCH_LEVELS_FIXED) {
        gl_TessLevelOuter[1] = clamp(fixed_count(v_subdomain[0]), 1.0, u_max_level);
        return;
    }
    CurveSegment segment = curve_segment(v_primitive[0]);
    bool visible = true;
    vec4 net[CURVEPATCH_TESS_NET_POINTS];
    for (int i = 0; i <= segment.degree; ++i) {
        net[i] = level_net_homogeneous(vec4(control_points[segment.first_point + i]), segment.rational, visible);
    }
    if (!visible) {
        gl_TessLevelOuter[1] = u_max_level;
        return;
    }
    bool rational = segment.rational || u_level_mode == CURVEPATCH_LEVELS_SCREEN;
    BendBounds bounds = second_derivative_bounds(net, segment.degree, 0, rational);
    gl_TessLevelOuter[1] = subdomain_level(segment_count(bounds.uu / 8.0, level_tolerance()));
}
