#version 430
// The "compute" pipeline for an expression curve: its generated GLSL
// (parametric_position, parametric_derivative, parametric_domain) is the
// loader's prelude. Vertex k of u_segments + 1 sits at the uniform parameter
// t = lo + (hi - lo) k / N; records and lines as compute/mesh_curves.comp
// (one curve, no plan).
#include "lib/stroke_mesh.glsl"

uniform int u_segments;

void main() {
    int k = grid_invocation();
    if (k > u_segments) return;
    float s = float(k) / float(u_segments);
    float t = mix(parametric_domain.x, parametric_domain.y, s);
    write_stroke_vertex(k, parametric_position(t), s, parametric_derivative(t), 0);
    if (k < u_segments) {
        write_line(k, k);
    }
}
