#version 430
// Fills the output buffer with NaN before a per-sample kernel runs
// (renderer/gpu/dispatch.py): every bit set, 0xFFFFFFFF, is a NaN as a float
// and, in pairs, as a double, so an output that a kernel fails to write stays
// NaN. One invocation per 16-byte vec4 slot i < u_slot_count on the dispatch
// grid (lib/grid.glsl), 256 per group (renderer/gpu/dispatch.py POISON_GROUP_SIZE).
#define CURVEPATCH_WORK_GROUP_SIZE 256
#include "lib/buffers.glsl"
#include "lib/grid.glsl"

layout(std430, binding = CURVEPATCH_BINDING_OUTPUT) writeonly buffer Outputs {
    uvec4 slots[];
};

uniform int u_slot_count;

void main() {
    int i = grid_invocation();
    if (i < u_slot_count) {
        slots[i] = uvec4(0xFFFFFFFFu);
    }
}
