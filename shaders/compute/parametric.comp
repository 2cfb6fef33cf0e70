#version 430
// An expression curve (geometry.ParametricCurve) at per-sample parameters
// (renderer/gpu/curves.py). The curve's generated GLSL,
// ParametricCurve.glsl() (parametric_position, parametric_derivative,
// parametric_second_derivative), is the loader's prelude (shaders.load(...,
// prelude=)). Float32 only: GLSL has no double sin/cos.
//
//   outputs[i] = f(sample_parameter[i]),  f = position / derivative / second
//   derivative for u_function = 0 / 1 / 2, for i < u_sample_count
//   (dispatch: lib/samples.glsl; the kernel reads no control points).
#include "lib/samples.glsl"

layout(std430, binding = CURVEPATCH_BINDING_SAMPLE_PARAMETERS) readonly buffer SampleParameters {
    float sample_parameter[];
};

uniform int u_function;

void main() {
    int i = sample_index();
    if (i < 0) {
        return;
    }
    float t = sample_parameter[i];
    vec3 value = u_function == 0 ? parametric_position(t)
               : u_function == 1 ? parametric_derivative(t)
                                 : parametric_second_derivative(t);
    outputs[i] = vec4(value, 0.0);
}
