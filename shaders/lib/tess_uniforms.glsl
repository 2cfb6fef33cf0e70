// Uniforms of the tessellation stages (tess/*.tesc, tess/*.tese), set by the
// pipeline that draws them (or by renderer/gpu/capture.py):
//
//   mat4  u_model, u_view, u_projection   object -> world -> eye -> clip
//   vec2  u_viewport                      viewport size in pixels
//   int   u_level_mode                    how levels are chosen:
//           CURVEPATCH_LEVELS_UNIFORM    every level = u_level
//           CURVEPATCH_LEVELS_OBJECT     chordal tolerance u_tolerance (object units)
//           CURVEPATCH_LEVELS_SCREEN     chordal tolerance u_tolerance_px (pixels)
//   float u_level, u_tolerance, u_tolerance_px
//           (uniform mode: u_level = N segments per curve piece / patch edge in
//           all, shared exactly among the S sub-domains: see uniform_first)
//   float u_max_level                     cap (renderer/gpu/levels.py safe_level:
//                                         32 on llvmpipe, whose output is wrong above ~40)
//   int   u_subdivisions                  S >= 1: each patch is drawn as S x S sub-domains
//                                         (instances = S * S), each curve piece as S
//                                         sub-domains (instances = S); levels are divided by S
//
// Levels computed from a tolerance are full-edge counts divided by S and
// clamped to [1, u_max_level]; an edge's count depends on that edge's
// control points alone, so patches sharing an edge agree (crack-free).

#define CURVEPATCH_LEVELS_UNIFORM 0
#define CURVEPATCH_LEVELS_OBJECT 1
#define CURVEPATCH_LEVELS_SCREEN 2

uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_projection;
uniform vec2 u_viewport;
uniform int u_level_mode;
uniform float u_level;
uniform float u_tolerance;
uniform float u_tolerance_px;
uniform float u_max_level;
uniform int u_subdivisions;

// Uniform mode: sub-domain `subdomain` of S takes segments uniform_first(subdomain) ..
// uniform_first(subdomain + 1) - 1 of the N = u_level, so every vertex lies at a
// multiple k / N of the piece's (or edge's) parameter and the counts differ
// by at most one (the host picks S = ceil(N / cap): each is <= the cap).
int uniform_total() {
    return int(u_level + 0.5);
}
int uniform_first(int subdomain) {
    return (subdomain * uniform_total()) / max(u_subdivisions, 1);
}
float uniform_count(int subdomain) {
    return float(uniform_first(subdomain + 1) - uniform_first(subdomain));
}
// The vertex number k in 0..N of tessellation coordinate `coordinate` (a multiple of
// 1 / uniform_count(subdomain) from the tessellator) in sub-domain `subdomain`.
int uniform_index(int subdomain, float coordinate) {
    return uniform_first(subdomain) + int(round(coordinate * uniform_count(subdomain)));
}

// Full-primitive segment count -> the level of one of S sub-domains.
float subdomain_level(float count) {
    return clamp(ceil(count / float(max(u_subdivisions, 1))), 1.0, u_max_level);
}

// A control point (Euclidean P, weight w) as a net entry for the level bound:
// object space (P, w), or pixels with weight w * clip.w (perspective makes
// the projected net rational). `bounded` turns false behind the eye: the
// net has no bound there, and the caller uses its cap (or a fallback).
vec4 level_net_point(vec3 p, float w, inout bool bounded) {
    if (u_level_mode != CURVEPATCH_LEVELS_SCREEN) {
        return vec4(p, w);
    }
    vec4 clip = u_projection * (u_view * (u_model * vec4(p, 1.0)));
    if (clip.w <= 1e-6 * max(1.0, length(clip.xyz))) {
        bounded = false;
        return vec4(0.0, 0.0, 0.0, 1.0);
    }
    vec2 pixel = (clip.xy / clip.w * 0.5 + 0.5) * u_viewport;
    return vec4(pixel, 0.0, w * clip.w);
}

// level_net_point of a homogeneous control point h = (w P, w) (lib/buffers.glsl;
// its weight is 1 unless the primitive is rational). A weight <= 0 voids the
// hull's quotient-rule bound: `bounded` turns false there too (as the CPU
// mirror, geometry/tessellate.py level_nets, gives NaN); lib/tess_levels.glsl
// level_net gathers such nets centred instead.
vec4 level_net_homogeneous(vec4 h, bool rational, inout bool bounded) {
    float w = rational ? h.w : 1.0;
    if (w <= 0.0) {
        bounded = false;
        return vec4(0.0, 0.0, 0.0, 1.0);
    }
    return level_net_point(h.xyz / w, w, bounded);
}

float level_tolerance() {
    return u_level_mode == CURVEPATCH_LEVELS_SCREEN ? u_tolerance_px : u_tolerance;
}
