#version 430
// The "compute" pipeline's patch tessellator: one invocation per output
// vertex writes the vertex record read by render/surface.vert, and every
// vertex that starts a grid quad writes that quad's two triangles.
//
// Plan (lib/mesh.glsl; from the CPU, crack-free counts of geometry.PatchSet):
// per patch (first_vertex, nu, nv, first_quad); patch k owns the vertices
// first_vertex .. first_vertex + (nu + 1)(nv + 1) - 1, vertex
// i * (nv + 1) + j at (u, v) = (i / nu, j / nv). Neighbours with equal
// edge counts evaluate the same parameters from bit-identical boundary
// control points; the parameter pairs of lib/patch.glsl grid_pair let the
// library evaluate a shared edge in one canonical direction from both
// sides, so shared edges coincide bit for bit.
#define CURVEPATCH_MAX_POINTS 8
#include "lib/patch.glsl"
#include "lib/mesh.glsl"

struct MeshVertex {
    vec4 position_patch;   // xyz, patch index as float bits
    vec4 normal;
    vec4 uv;
};

layout(std430, binding = CURVEPATCH_BINDING_OUTPUT) writeonly buffer MeshVertices { MeshVertex vertices[]; };

uniform int u_patch_count;
uniform int u_vertex_count;

void main() {
    int vertex = grid_invocation();
    if (vertex >= u_vertex_count) return;
    int k = plan_owner(vertex, u_patch_count);
    ivec4 entry = plan[k];
    int local = vertex - entry.x;
    int nu = entry.y, nv = entry.z;
    int i = local / (nv + 1), j = local % (nv + 1);
    float u = float(i) / float(nu);
    float v = float(j) / float(nv);
    PatchPoint point = evaluate_patch_pairs(k, grid_pair(i, nu), grid_pair(j, nv));
    vertices[vertex].position_patch = vec4(vec3(point.position), intBitsToFloat(k));
    vertices[vertex].normal = vec4(vec3(point.normal), 0.0);
    vertices[vertex].uv = vec4(u, v, 0.0, 0.0);
    if (i < nu && j < nv) {
        uint a = uint(vertex), b = a + uint(nv + 1), c = b + 1u, d = a + 1u;
        int q = 6 * (entry.w + i * nv + j);
        indices[q] = a; indices[q + 1] = b; indices[q + 2] = c;
        indices[q + 3] = a; indices[q + 4] = c; indices[q + 5] = d;
    }
}
