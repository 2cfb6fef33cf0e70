#version 430
// Tessellation control for Bezier curve pieces drawn as isolines
// (GL_PATCHES, patch_vertices = 1, vertex stage tess/patch.vert).
// gl_TessLevelOuter[0] = 1 line, gl_TessLevelOuter[1] = segments along it:
// this sub-domain's share of u_level (uniform mode; lib/tess_uniforms.glsl uniform_count)
// or Wang's count for the tolerance (lib/tess_levels.glsl) divided among the
// S = u_subdivisions sub-domains (instances).
#include "lib/curve_levels.glsl"

layout(vertices = 1) out;

flat in int v_primitive[];
flat in int v_subdomain[];
patch out int tc_primitive;
patch out int tc_subdomain;

void main() {
    if (gl_InvocationID == 0) {
        tc_primitive = v_primitive[0];
        tc_subdomain = v_subdomain[0];
    }
    gl_out[gl_InvocationID].gl_Position = vec4(0.0);
    gl_TessLevelOuter[0] = 1.0;
    if (u_level_mode == CURVEPATCH_LEVELS_UNIFORM) {
        gl_TessLevelOuter[1] = clamp(uniform_count(v_subdomain[0]), 1.0, u_max_level);
        return;
    }
    bool bounded = true;
    float count = curve_segment_count(v_primitive[0], bounded);
    gl_TessLevelOuter[1] = bounded ? subdomain_level(count) : u_max_level;
}
