// Bezier curve pieces from the storage buffers (lib/buffers.glsl):
// position and derivatives of one piece at its local parameter t in [0, 1].

#include "buffers.glsl"
#include "rational.glsl"

// d[k] = d^k C / dt^k at t for k = 0..order (order <= CURVEPATCH_MAX_ORDER).
void evaluate_curve_piece(CurvePiece piece, real t, int order, out realvec3 d[CURVEPATCH_MAX_ORDER + 1]) {
    realvec4 points[CURVEPATCH_MAX_POINTS];
    for (int i = 0; i <= piece.degree; ++i) {
        points[i] = control_points[piece.first_point + i];
    }
    realvec4 h[CURVEPATCH_MAX_ORDER + 1];
    de_casteljau_derivatives(points, piece.degree, t, order, h);
    if (piece.rational) {
        project_curve_derivatives(h, order, d);
    } else {
        // w = 1 exactly: skip the division (de Casteljau of ones is not exactly 1 in floating point).
        for (int k = 0; k <= CURVEPATCH_MAX_ORDER; ++k) {
            d[k] = h[k].xyz;
        }
    }
}

realvec3 curve_piece_position(CurvePiece piece, real t) {
    realvec3 d[CURVEPATCH_MAX_ORDER + 1];
    evaluate_curve_piece(piece, t, 0, d);
    return d[0];
}
