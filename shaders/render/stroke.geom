#version 430
// Screen-space stroke expansion: each line segment becomes a quad around the
// segment's capsule (half width r = w/2 plus 1 px for the anti-aliased rim).
// The fragment stage computes the distance to the segment, so the ends are
// round: consecutive segments overlap in round joins and the curve ends in
// round caps. Segments crossing the near plane are clipped in clip space.
//
// For depth-tested strokes (which cannot merge coverage in a MAX layer) the
// overlap of consecutive capsules would blend the anti-aliased rim twice.
// So each segment also gets, at each end that is not an end of the curve,
// the line through the end point perpendicular to the curve's screen-space
// tangent there: g_join0/g_join1 = (point, direction), direction zero at a
// curve end (keep the round cap). Both segments sharing a vertex compute the
// same line from the same inputs, so the fragment stage can give every
// pixel to exactly one of them. The screen tangent is the exact derivative
// of the projection: d(xy / w) = (c'.xy w - c.xy c'.w) / w^2 with
// c' = VP (T, 0).
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;

in vec3 te_position_world[];
in vec3 te_tangent_world[];
in float te_t[];
flat in int te_curve[];

#ifdef PIECE_CURVE_TABLE
// Tessellated curves number their Bezier pieces; strands are coloured per
// curve, so map piece -> curve (renderer/pipelines/control_buffers.py).
#include "lib/buffers.glsl"
layout(std430, binding = CURVEPATCH_BINDING_PIECE_CURVES) readonly buffer PieceCurves {
    int piece_curve[];
};
#define CURVE_OF(piece) piece_curve[piece]
#else
#define CURVE_OF(piece) (piece)
#endif

uniform mat4 u_view;
uniform mat4 u_projection;
uniform vec2 u_viewport;     // pixels of the render target (the tile)
uniform float u_width_px;

uniform int u_piece_count;   // tessellated curves: the number of Bezier pieces (curve ends)

flat out vec4 g_segment;     // segment end points in target pixels (x0, y0, x1, y1)
flat out vec4 g_join0;       // join line at end 0: (point, unit direction along the curve) or zero direction
flat out vec4 g_join1;
flat out int g_curve;
out vec3 g_position_world;
out vec3 g_tangent_world;
out float g_t;

const float NEAR_W = 1e-5;

vec2 to_pixels(vec4 clip) {
    return (clip.xy / clip.w * 0.5 + 0.5) * u_viewport;
}

void emit(vec2 pixel, vec4 clip, int end) {
    vec2 ndc = pixel / u_viewport * 2.0 - 1.0;
    gl_Position = vec4(ndc * clip.w, clip.z, clip.w);
    g_position_world = te_position_world[end];
    g_tangent_world = te_tangent_world[end];
    g_t = te_t[end];
    g_curve = CURVE_OF(te_curve[0]);
    EmitVertex();
}

vec2 screen_tangent(vec4 clip, vec3 tangent_world, mat4 view_projection) {
    vec4 dc = view_projection * vec4(tangent_world, 0.0);
    vec2 d = (dc.xy * clip.w - clip.xy * dc.w) * u_viewport;
    float len = length(d);
    return len > 1e-12 ? d / len : vec2(0.0);
}

// Is end `end` of this line an end of its curve (where the stroke gets a cap)?
bool curve_end(int end) {
#ifdef PIECE_CURVE_TABLE
    int piece = te_curve[0];
    if (end == 0) {
        return te_t[0] <= 0.0 && (piece == 0 || CURVE_OF(piece - 1) != CURVE_OF(piece));
    }
    return te_t[1] >= 1.0 && (piece == u_piece_count - 1 || CURVE_OF(piece + 1) != CURVE_OF(piece));
#else
    // Line lists (render/stroke.vert) carry t = 0 and t = 1 only at the ends of each curve.
    return end == 0 ? te_t[0] <= 0.0 : te_t[1] >= 1.0;
#endif
}

void main() {
    mat4 view_projection = u_projection * u_view;
    vec4 c0 = view_projection * vec4(te_position_world[0], 1.0);
    vec4 c1 = view_projection * vec4(te_position_world[1], 1.0);
    if (c0.w < NEAR_W && c1.w < NEAR_W) return;
    if (c0.w < NEAR_W) c0 = mix(c0, c1, (NEAR_W - c0.w) / (c1.w - c0.w));
    if (c1.w < NEAR_W) c1 = mix(c1, c0, (NEAR_W - c1.w) / (c0.w - c1.w));
    vec2 s0 = to_pixels(c0);
    vec2 s1 = to_pixels(c1);
    vec2 d = s1 - s0;
    float len = length(d);
    d = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    vec2 n = vec2(-d.y, d.x);
    float r = max(u_width_px, 1.0) * 0.5 + 1.0;
    g_segment = vec4(s0, s1);
    bool clipped0 = c0.w != (view_projection * vec4(te_position_world[0], 1.0)).w;
    bool clipped1 = c1.w != (view_projection * vec4(te_position_world[1], 1.0)).w;
    vec2 t0 = curve_end(0) || clipped0 ? vec2(0.0) : screen_tangent(c0, te_tangent_world[0], view_projection);
    vec2 t1 = curve_end(1) || clipped1 ? vec2(0.0) : screen_tangent(c1, te_tangent_world[1], view_projection);
    // Orient the join directions along this segment (a tangent may point either way).
    g_join0 = vec4(s0, dot(t0, d) < 0.0 ? -t0 : t0);
    g_join1 = vec4(s1, dot(t1, d) < 0.0 ? -t1 : t1);
    emit(s0 + (-d + n) * r, c0, 0);
    emit(s0 + (-d - n) * r, c0, 0);
    emit(s1 + (d + n) * r, c1, 1);
    emit(s1 + (d - n) * r, c1, 1);
    EndPrimitive();
}
