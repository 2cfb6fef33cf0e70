// Line meshes of the "compute" pipeline (compute/mesh_curves.comp,
// compute/mesh_parametric.comp): the stroke vertex records that
// render/stroke.vert reads, written at the output binding, and line lists.

#include "mesh.glsl"

struct StrokeVertex {
    vec4 position_t;       // xyz, t: 0 at the curve's start, 1 at its end (render/stroke.geom caps there)
    vec4 tangent_curve;    // tangent, curve index as float bits
};

layout(std430, binding = CURVEPATCH_BINDING_OUTPUT) writeonly buffer StrokeVertices { StrokeVertex vertices[]; };

void write_stroke_vertex(int vertex, vec3 position, float t, vec3 tangent, int curve) {
    vertices[vertex].position_t = vec4(position, t);
    vertices[vertex].tangent_curve = vec4(tangent, intBitsToFloat(curve));
}

// Line number line of the list joins vertex and vertex + 1.
void write_line(int line, int vertex) {
    indices[2 * line] = uint(vertex);
    indices[2 * line + 1] = uint(vertex + 1);
}
