#version 430
// Tessellation evaluation for Bezier curve pieces as isolines (after
// tess/curve.tesc). Evaluates the segment with lib/curve.glsl at
// t = (subdomain + gl_TessCoord.x) / S, or in uniform mode at t = k / N, the vertex's
// number among the N = u_level segments (lib/tess_uniforms.glsl uniform_index);
// the isoline sits at gl_TessCoord.y = 0.
//
// Outputs: te_position_world = (u_model * C(t)).xyz,
//          te_tangent_world  = mat3(u_model) * dC/dt (not normalized),
//          te_t = t (the segment's own parameter in [0, 1]), te_curve = segment index,
//          gl_Position = u_projection * u_view * world position.
// Defines: CAPTURE, CURVEPATCH_POINT_MODE, CURVEPATCH_FLOAT64 as in tess/patch.tese.
#ifndef CURVEPATCH_MAX_POINTS
#define CURVEPATCH_MAX_POINTS 32
#endif
#ifndef CURVEPATCH_MAX_ORDER
#define CURVEPATCH_MAX_ORDER 1
#endif
#include "lib/curve.glsl"
#include "lib/tess_uniforms.glsl"
#ifdef CAPTURE
#include "lib/capture.glsl"
#endif

#ifdef CURVEPATCH_POINT_MODE
layout(isolines, equal_spacing, point_mode) in;
#else
layout(isolines, equal_spacing) in;
#endif

patch in int tc_primitive;
patch in int tc_subdomain;

precise out vec3 te_position_world;
out vec3 te_tangent_world;
out float te_t;
flat out int te_curve;
precise gl_Position;

void main() {
    precise real t = u_level_mode == CURVEPATCH_LEVELS_UNIFORM
        ? real(uniform_index(tc_subdomain, gl_TessCoord.x)) / real(uniform_total())
        : (real(tc_subdomain) + real(gl_TessCoord.x)) / real(max(u_subdivisions, 1));
    realvec3 d[CURVEPATCH_MAX_ORDER + 1];
    evaluate_curve_piece(curve_piece(tc_primitive), t, 1, d);
#ifdef CAPTURE
    capture_vertex(d[0], d[1], realvec4(real(gl_TessCoord.x), real(gl_TessCoord.y), t, real(0)), tc_primitive,
                   tc_subdomain);
#endif
    vec4 world = u_model * vec4(vec3(d[0]), 1.0);
    te_position_world = world.xyz;
    te_tangent_world = mat3(u_model) * vec3(d[1]);
    te_t = float(t);
    te_curve = tc_primitive;
    gl_Position = u_projection * (u_view * world);
}
