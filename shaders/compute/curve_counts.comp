#version 430
// The "compute" pipeline's curve plan on the GPU: for each Bezier piece k
// < u_piece_count of the bound primitives, the screen-space count the
// tessellation pipeline's control stage computes (lib/curve_levels.glsl,
// u_level_mode = screen, same uniforms), written at the output binding, or
// -1 where it has no bound (a control point behind the eye, a weight <= 0:
// the CPU then uses the object-space bound). The host sums them into the
// plan that compute/mesh_curves.comp fills.
#ifndef CURVEPATCH_MAX_POINTS
#define CURVEPATCH_MAX_POINTS 32
#endif
#define CURVEPATCH_TESS_NET_POINTS CURVEPATCH_MAX_POINTS
#define CURVEPATCH_TESS_ROWS CURVEPATCH_MAX_POINTS
#define CURVEPATCH_TESS_COLUMNS 1
#include "lib/buffers.glsl"
#include "lib/grid.glsl"
#include "lib/tess_levels.glsl"
#include "lib/tess_uniforms.glsl"
#include "lib/curve_levels.glsl"

layout(std430, binding = CURVEPATCH_BINDING_OUTPUT) writeonly buffer Counts { float counts[]; };

uniform int u_piece_count;

void main() {
    int k = grid_invocation();
    if (k >= u_piece_count) return;
    bool bounded = true;
    float count = curve_segment_count(k, bounded);
    counts[k] = bounded ? count : -1.0;
}
