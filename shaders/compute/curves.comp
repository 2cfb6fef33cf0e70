#version 430
// Bezier curve pieces at per-sample parameters (renderer/gpu/curves.py):
//   outputs[i] = (d^u_order C / dt^u_order)(sample_parameter[k]) of segment sample_primitive_of(i),
//   k = sample_parameter_index(i)
// for i < u_sample_count (dispatch: lib/samples.glsl).
#include "lib/curve.glsl"
#include "lib/samples.glsl"

layout(std430, binding = CURVEPATCH_BINDING_SAMPLE_PARAMETERS) readonly buffer SampleParameters {
    real sample_parameter[];
};

uniform int u_order;

void main() {
    int i = sample_index();
    if (i < 0) {
        return;
    }
    realvec3 d[CURVEPATCH_MAX_ORDER + 1];
    evaluate_curve_piece(curve_piece(sample_primitive_of(i)), sample_parameter[sample_parameter_index(i)], u_order, d);
    outputs[i] = realvec4(d[u_order], 0);
}
