// Shared by the "compute" pipeline's mesh kernels (compute/mesh_*.comp): one
// invocation per output vertex on the dispatch grid (lib/grid.glsl, 64 per
// group as renderer/pipelines/compute.py WORK_GROUP); the index buffer they
// write and the plan they read (lib/buffers.glsl MESH_INDICES, MESH_PLAN).
//
// Plan: one ivec4 per primitive from the CPU, x its first vertex (the rest
// as each kernel documents); a primitive's vertices are consecutive.

#include "buffers.glsl"
#include "grid.glsl"

layout(std430, binding = CURVEPATCH_BINDING_MESH_INDICES) writeonly buffer MeshIndices { uint indices[]; };
layout(std430, binding = CURVEPATCH_BINDING_MESH_PLAN) readonly buffer MeshPlan { ivec4 plan[]; };

// The primitive among 0 .. count - 1 that owns vertex: the last one whose
// first vertex plan[k].x is <= vertex (binary search).
int plan_owner(int vertex, int count) {
    int lo = 0, hi = count - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (plan[mid].x <= vertex) lo = mid; else hi = mid - 1;
    }
    return lo;
}
