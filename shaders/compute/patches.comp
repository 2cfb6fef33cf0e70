#version 430
// Bezier patches at per-sample parameters (renderer/gpu/patches.py): for
// sample i < u_sample_count of patch sample_primitive_of(i) at
// sample_parameter[sample_parameter_index(i)] = (u, v), the records
//   r = 0: S,  1: dS/du,  2: dS/dv,  3: unit normal (3D patches: u_normals = 1, else 0)
// numbered u_first_record .. u_first_record + u_record_count - 1, written to
//   outputs[u_record_count * i + (r - u_first_record)]
// (positions alone: 1 record per sample, a quarter of the writes and of the
// read-back of all four). Dispatch: lib/samples.glsl.
#define CURVEPATCH_MAX_POINTS 8
#include "lib/patch.glsl"
#include "lib/samples.glsl"

layout(std430, binding = CURVEPATCH_BINDING_SAMPLE_PARAMETERS) readonly buffer SampleParameters {
    realvec2 sample_parameter[];
};

uniform int u_normals;
uniform int u_first_record;
uniform int u_record_count;

void write_record(int i, int r, realvec3 value) {
    if (r >= u_first_record && r < u_first_record + u_record_count) {
        outputs[u_record_count * i + (r - u_first_record)] = realvec4(value, 0);
    }
}

void main() {
    int i = sample_index();
    if (i < 0) {
        return;
    }
    realvec2 uv = sample_parameter[sample_parameter_index(i)];
    PatchPoint point = evaluate_patch(sample_primitive_of(i), uv.x, uv.y);
    write_record(i, 0, point.position);
    write_record(i, 1, point.du);
    write_record(i, 2, point.dv);
    write_record(i, 3, u_normals != 0 ? point.normal : realvec3(0));
}
