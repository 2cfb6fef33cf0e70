#version 430
// The "compute" pipeline's curve plan on the GPU: for each Bezier segment k
// < u_segment_count of the bound primitives, the screen-space count the
// tessellation pipeline's control stage computes (lib/curve_levels.glsl,
// u_level_mode = screen, same uniforms), or -1 where it has no bound (a
// control point behind the eye, a weight <= 0: the CPU then uses the
// object-space bound). The host sums
// them into the plan that render/mesh_curves.comp fills.
#ifndef CURVEPATCH_MAX_POINTS
#define CURVEPATCH_MAX_POINTS 32
#endif
#define CURVEPATCH_TESS_NET_POINTS CURVEPATCH_MAX_POINTS
#define CURVEPATCH_TESS_ROWS CURVEPATCH_MAX_POINTS
#define CURVEPATCH_TESS_COLUMNS 1
#include "lib/buffers.glsl"
#include "lib/tess_levels.glsl"
#include "lib/tess_uniforms.glsl"
#include "lib/curve_levels.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 4) writeonly buffer Counts { float counts[]; };

uniform int u_segment_count;

void main() {
    int width = int(gl_NumWorkGroups.x * gl_WorkGroupSize.x);
    int k = int(gl_GlobalInvocationID.y) * width + int(gl_GlobalInvocationID.x);
    if (k >= u_segment_count) return;
    bool bounded = true;
    float count = curve_segment_count(k, bounded);
    counts[k] = bounded ? count : -1.0;
}
