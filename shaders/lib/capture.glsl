// Capture buffer for the tessellation evaluation stages built with
// #define CAPTURE (the output binding of lib/buffers.glsl, std430), read by
// renderer/gpu/capture.py:
//
//   uint capture_count      atomically incremented per evaluated vertex
//   uint capture_capacity   records that fit; vertices beyond it are counted, not written
//   CaptureRecord capture_records[]
//
// Each record: position (xyz), vector (patch: unit normal; curve: dC/dt of
// the segment's own parameter), parameters (gl_TessCoord.x, gl_TessCoord.y,
// then the primitive parameters actually evaluated: patch (u, v), curve
// (t, 0)), ids (primitive index, sub-domain index, 0, 0). The evaluation
// stage may run more than once per vertex: duplicates are allowed.

#include "buffers.glsl"

struct CaptureRecord {
    realvec4 position;
    realvec4 vector;
    realvec4 parameters;
    ivec4 ids;
};

layout(std430, binding = CURVEPATCH_BINDING_OUTPUT) buffer CurvepatchCapture {
    uint capture_count;
    uint capture_capacity;
    uint capture_reserved0;
    uint capture_reserved1;
    CaptureRecord capture_records[];
};

void capture_vertex(realvec3 position, realvec3 vector, realvec4 parameters, int primitive, int subdomain) {
    uint slot = atomicAdd(capture_count, 1u);
    if (slot < capture_capacity) {
        capture_records[slot] = CaptureRecord(realvec4(position, 0), realvec4(vector, 0), parameters,
                                              ivec4(primitive, subdomain, 0, 0));
    }
}
