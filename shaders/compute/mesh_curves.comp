#version 430
// The "compute" pipeline's curve tessellator: one invocation per output
// vertex evaluates its Bezier piece (lib/curve.glsl) and writes the
// stroke vertex record (lib/stroke_mesh.glsl); each vertex but a segment's
// last writes the line (vertex, vertex + 1). The record's t is 0 and 1 only
// at the ends of a curve (where render/stroke.geom draws caps).
//
// Plan (lib/mesh.glsl): per segment (first_vertex, segments N, first_line,
// curve index); segment s owns N + 1 vertices at t = k / N.
#ifndef CURVEPATCH_MAX_POINTS
#define CURVEPATCH_MAX_POINTS 32
#endif
#define CURVEPATCH_MAX_ORDER 1
#include "lib/curve.glsl"
#include "lib/stroke_mesh.glsl"

uniform int u_piece_count;
uniform int u_vertex_count;

void main() {
    int vertex = grid_invocation();
    if (vertex >= u_vertex_count) return;
    int s = plan_owner(vertex, u_piece_count);
    ivec4 entry = plan[s];
    int k = vertex - entry.x;
    float t = float(k) / float(entry.y);
    realvec3 d[CURVEPATCH_MAX_ORDER + 1];
    evaluate_curve_piece(curve_piece(s), t, 1, d);
    bool first = k == 0 && (s == 0 || plan[s - 1].w != entry.w);
    bool last = k == entry.y && (s == u_piece_count - 1 || plan[s + 1].w != entry.w);
    write_stroke_vertex(vertex, vec3(d[0]), first ? 0.0 : (last ? 1.0 : 0.5), vec3(d[1]), entry.w);
    if (k < entry.y) {
        write_line(entry.z + k, vertex);
    }
}
