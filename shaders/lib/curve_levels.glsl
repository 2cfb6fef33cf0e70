// The segment count of one whole Bezier curve piece (before any split into
// sub-domains) for the level mode in force: Wang's bound on the piece's
// net, projected to pixels in screen mode (lib/tess_levels.glsl,
// lib/tess_uniforms.glsl). Shared by the tessellation pipeline's control
// stage (tess/curve.tesc) and the compute pipeline's count kernel
// (compute/curve_counts.comp), so both plan the same counts from the same
// float32 arithmetic. A piece with a weight <= 0 takes its uploaded lower
// bound of |w| (lib/buffers.glsl DENOMINATORS; lib/tess_levels.glsl
// level_net). `bounded` turns false where no bound exists: a control point
// behind the eye (screen mode, weights > 0), a piece whose denominator may
// vanish, or one with a weight <= 0 not wholly in front of the eye.
//
// Included first, it sizes the level nets (lib/tess_levels.glsl) for curve
// pieces of up to CURVEPATCH_MAX_POINTS points (default 32; the program
// sizes of renderer/gpu/packing.py curve_program_defines), unless the
// program sets those sizes itself.

#ifndef CURVEPATCH_MAX_POINTS
#define CURVEPATCH_MAX_POINTS 32
#endif
#ifndef CURVEPATCH_TESS_NET_POINTS
#define CURVEPATCH_TESS_NET_POINTS CURVEPATCH_MAX_POINTS
#endif
#ifndef CURVEPATCH_TESS_ROWS
#define CURVEPATCH_TESS_ROWS CURVEPATCH_MAX_POINTS
#endif
#ifndef CURVEPATCH_TESS_COLUMNS
#define CURVEPATCH_TESS_COLUMNS 1
#endif
#include "tess_levels.glsl"

float curve_segment_count(int primitive, inout bool bounded) {
    CurvePiece piece = curve_piece(primitive);
    vec4 net[CURVEPATCH_TESS_NET_POINTS];
    float denominator = level_net(piece.first_point, 1, piece.degree + 1, piece.rational,
                                  denominator_bounds[primitive], net, bounded);
    if (!bounded) {
        return 0.0;
    }
    bool rational = piece.rational || u_level_mode == CURVEPATCH_LEVELS_SCREEN;
    BendBounds bounds = second_derivative_bounds(net, piece.degree, 0, rational, denominator);
    return segment_count(bounds.uu / 8.0, level_tolerance());
}
