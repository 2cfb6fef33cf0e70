#version 430
// Tessellation evaluation for Bezier patches (after tess/patch.tesc).
// Evaluates the patch at (u, v) = (subdomain + gl_TessCoord.xy) / S, the sub-domain's
// sub-rectangle of [0, 1]^2 (S = u_subdivisions), or in uniform mode at the
// grid parameters (k / N, l / N) of the vertex's numbers among the N = u_level
// segments per edge (lib/tess_uniforms.glsl uniform_index: the compute
// pipeline's uniform grid, bit for bit), with lib/patch.glsl, from the
// parameter pairs (u, 1 - u), (v, 1 - v) of subdomain_pair / grid_pair:
// vertices on an edge shared with another patch, or on a border between two
// sub-domains, get bit-identical positions from both sides.
//
// Outputs: te_position_world = (u_model * S(u, v)).xyz,
//          te_normal_world   = unit normal through the inverse transpose of u_model,
//          te_uv             = (u, v),  te_patch = primitive index,
//          gl_Position       = u_projection * u_view * world position.
// Defines: CAPTURE             also append every vertex to the capture buffer
//                              (lib/capture.glsl; object-space position and normal)
//          CURVEPATCH_POINT_MODE  emit points instead of triangles (capture draws)
//          CURVEPATCH_FLOAT64     evaluate in double precision (capture)
//          CURVEPATCH_BASIS_POINTS  4 for data of degree <= 3 per direction (faster JIT and
//                              evaluation, same bits), default 8 (any degree up to 7);
//                              renderer/gpu/packing.py patch_program_defines picks it, and it
//                              sizes tess/patch.tesc's nets too
#ifndef CURVEPATCH_MAX_POINTS
#define CURVEPATCH_MAX_POINTS 8
#endif
#include "lib/patch.glsl"
#include "lib/tess_uniforms.glsl"
#ifdef CAPTURE
#include "lib/capture.glsl"
#endif

#ifdef CURVEPATCH_POINT_MODE
layout(quads, equal_spacing, ccw, point_mode) in;
#else
layout(quads, equal_spacing, ccw) in;
#endif

patch in int tc_primitive;
patch in ivec2 tc_subdomain;

precise out vec3 te_position_world;
out vec3 te_normal_world;
out vec2 te_uv;
flat out int te_patch;
precise gl_Position;

void main() {
    int subdivisions = max(u_subdivisions, 1);
    bool uniform_levels = u_level_mode == CURVEPATCH_LEVELS_UNIFORM;
    precise realvec2 pu = uniform_levels ? grid_pair(uniform_index(tc_subdomain.x, gl_TessCoord.x), uniform_total())
                                : subdomain_pair(tc_subdomain.x, subdivisions, gl_TessCoord.x);
    precise realvec2 pv = uniform_levels ? grid_pair(uniform_index(tc_subdomain.y, gl_TessCoord.y), uniform_total())
                                : subdomain_pair(tc_subdomain.y, subdivisions, gl_TessCoord.y);
    PatchPoint point = evaluate_patch_pairs(tc_primitive, pu, pv);
#ifdef CAPTURE
    capture_vertex(point.position, point.normal, realvec4(real(gl_TessCoord.x), real(gl_TessCoord.y), pu.x, pv.x),
                   tc_primitive, tc_subdomain.y * u_subdivisions + tc_subdomain.x);
#endif
    vec4 world = u_model * vec4(vec3(point.position), 1.0);
    te_position_world = world.xyz;
    te_normal_world = normalize(transpose(inverse(mat3(u_model))) * vec3(point.normal));
    te_uv = vec2(pu.x, pv.x);
    te_patch = tc_primitive;
    gl_Position = u_projection * (u_view * world);
}
