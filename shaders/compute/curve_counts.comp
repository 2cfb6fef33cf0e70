#version 430
// The "compute" pipeline's curve plan on the GPU: for each Bezier piece k
// < u_piece_count of the bound primitives, the screen-space count the
// tessellation pipeline's control stage computes (lib/curve_levels.glsl,
// u_level_mode = screen, same uniforms), written at the output binding, or
// -1 where it has no bound (a control point behind the eye, a piece that is
// not wholly in front of it, a denominator that may vanish: the CPU then
// uses the object-space bound). The host sums them into the
// plan that compute/mesh_curves.comp fills.
#include "lib/curve_levels.glsl"
#include "lib/grid.glsl"

layout(std430, binding = CURVEPATCH_BINDING_OUTPUT) writeonly buffer Counts { float counts[]; };

uniform int u_piece_count;

void main() {
    int k = grid_invocation();
    if (k >= u_piece_count) return;
    bool bounded = true;
    float count = curve_segment_count(k, bounded);
    counts[k] = bounded ? count : -1.0;
}
