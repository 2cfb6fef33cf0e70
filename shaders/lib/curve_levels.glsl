// The full-segment count of one Bezier curve segment (before any split into
// sub-domains) for the level mode in force: Wang's bound on the segment's
// net, projected to pixels in screen mode (lib/tess_levels.glsl,
// lib/tess_uniforms.glsl). Shared by the tessellation pipeline's control
// stage (tess/curve.tesc) and the compute pipeline's count kernel
// (render/curve_counts.comp), so both plan the same counts from the same
// float32 arithmetic. `bounded` turns false where no bound exists: a control
// point behind the eye (screen mode), or a weight <= 0.
//
// Needs lib/buffers.glsl, lib/tess_levels.glsl and lib/tess_uniforms.glsl
// first, with CURVEPATCH_TESS_NET_POINTS >= the segment's points.

float curve_segment_count(int primitive, inout bool bounded) {
    CurveSegment segment = curve_segment(primitive);
    vec4 net[CURVEPATCH_TESS_NET_POINTS];
    for (int i = 0; i <= segment.degree; ++i) {
        net[i] = level_net_homogeneous(vec4(control_points[segment.first_point + i]), segment.rational, bounded);
    }
    if (!bounded) {
        return 0.0;
    }
    bool rational = segment.rational || u_level_mode == CURVEPATCH_LEVELS_SCREEN;
    BendBounds bounds = second_derivative_bounds(net, segment.degree, 0, rational);
    return segment_count(bounds.uu / 8.0, level_tolerance());
}
