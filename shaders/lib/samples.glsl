// Per-sample evaluation kernels (compute/curves.comp, patches.comp,
// parametric.comp; renderer/gpu/dispatch.py): one invocation per sample
// i < u_sample_count on the dispatch grid (lib/grid.glsl), reading the
// sample's primitive index (SAMPLE_PRIMITIVES) and writing realvec4 outputs
// (OUTPUT); each kernel declares its own SAMPLE_PARAMETERS buffer, whose
// type differs.
// Shared parameters (u_shared_parameters = K > 0): the samples form rows of
// K; sample i is column i % K of row i / K, its primitive
// sample_primitive[i / K] and its parameter entry i % K, one parameter array
// for every row. K = 0: one primitive and one parameter entry per sample.

#include "buffers.glsl"
#include "grid.glsl"

layout(std430, binding = CURVEPATCH_BINDING_SAMPLE_PRIMITIVES) readonly buffer SamplePrimitives {
    int sample_primitive[];
};
layout(std430, binding = CURVEPATCH_BINDING_OUTPUT) writeonly buffer Outputs {
    realvec4 outputs[];
};

uniform int u_sample_count;
uniform int u_shared_parameters;

// This invocation's sample, or -1 past the last one.
int sample_index() {
    int i = grid_invocation();
    return i < u_sample_count ? i : -1;
}

// The primitive of sample i (see u_shared_parameters).
int sample_primitive_of(int i) {
    return sample_primitive[u_shared_parameters > 0 ? i / u_shared_parameters : i];
}

// The parameter-buffer entry of sample i (see u_shared_parameters).
int sample_parameter_index(int i) {
    return u_shared_parameters > 0 ? i % u_shared_parameters : i;
}
