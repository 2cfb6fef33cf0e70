// Storage-buffer layout shared by every evaluator and render pipeline (std430).
// Every storage-buffer binding of every shader is one of the constants below,
// each with one meaning; the host reads them from this file
// (curvepatch.shaders.binding("OUTPUT")). renderer/gpu/packing.py packs the
// control data exactly as described here.
//
// PRIMITIVES (0)         primitive table, one ivec4 per Bezier curve piece or patch:
//                          curve piece:   (first_point, degree, dimension, rational)
//                          patch:         (first_point, degree_u, degree_v, rational)
// CONTROL_POINTS (1)     control points, homogeneous realvec4 (w*x, w*y, w*z, w): a
//                        piece's degree + 1 points in order; a patch's
//                        (degree_u + 1) * (degree_v + 1) points row-major, index
//                        first_point + i * (degree_v + 1) + j for the coefficient of
//                        b_i(u) b_j(v). 2D data has z = 0; polynomial data has w = 1.
// OUTPUT (2)             what a kernel or a CAPTURE evaluation stage writes, one
//                        record per item: evaluator samples (lib/samples.glsl),
//                        captured vertices (lib/capture.glsl), curve counts
//                        (compute/curve_counts.comp), mesh vertex records
//                        (compute/mesh_*.comp).
// SAMPLE_PRIMITIVES (3)  evaluator input: the primitive index of each sample.
// SAMPLE_PARAMETERS (4)  evaluator input: the parameters of each sample (the
//                        kernel declares the type).
// PIECE_CURVES (5)       the curve index of each Bezier piece (render/stroke.geom).
// MESH_INDICES (6)       the index buffer a mesh kernel writes (compute/mesh_*.comp).
// MESH_PLAN (7)          a mesh kernel's plan, one ivec4 per primitive: where its
//                        vertices and indices go and how many (compute/mesh_*.comp).
// DENOMINATORS (8)       the level bound's lower bounds of |w| on a primitive's domain
//                        (renderer/gpu/packing.py, lib/tess_levels.glsl level_net):
//                        one float per curve piece; five per patch, at 5 * index +
//                        0 for the whole patch and 1 + e for edge e in gl_TessLevelOuter
//                        order (u = 0, v = 0, u = 1, v = 1). 0 where w may vanish; read
//                        only for nets with a weight <= 0.
//
// In float64 programs (CURVEPATCH_FLOAT64) the control points are dvec4.

#define CURVEPATCH_BINDING_PRIMITIVES 0
#define CURVEPATCH_BINDING_CONTROL_POINTS 1
#define CURVEPATCH_BINDING_OUTPUT 2
#define CURVEPATCH_BINDING_SAMPLE_PRIMITIVES 3
#define CURVEPATCH_BINDING_SAMPLE_PARAMETERS 4
#define CURVEPATCH_BINDING_PIECE_CURVES 5
#define CURVEPATCH_BINDING_MESH_INDICES 6
#define CURVEPATCH_BINDING_MESH_PLAN 7
#define CURVEPATCH_BINDING_DENOMINATORS 8

#include "precision.glsl"

layout(std430, binding = CURVEPATCH_BINDING_PRIMITIVES) readonly buffer CurvepatchPrimitives {
    ivec4 primitive_table[];
};

layout(std430, binding = CURVEPATCH_BINDING_CONTROL_POINTS) readonly buffer CurvepatchControlPoints {
    realvec4 control_points[];
};

layout(std430, binding = CURVEPATCH_BINDING_DENOMINATORS) readonly buffer CurvepatchDenominators {
    float denominator_bounds[];
};

struct CurvePiece {
    int first_point;
    int degree;
    int dimension;
    bool rational;
};

struct PatchRecord {
    int first_point;
    int degree_u;
    int degree_v;
    bool rational;
};

CurvePiece curve_piece(int index) {
    ivec4 r = primitive_table[index];
    return CurvePiece(r.x, r.y, r.z, r.w != 0);
}

PatchRecord patch_record(int index) {
    ivec4 r = primitive_table[index];
    return PatchRecord(r.x, r.y, r.z, r.w != 0);
}

realvec4 patch_control_point(PatchRecord p, int i, int j) {
    return control_points[p.first_point + i * (p.degree_v + 1) + j];
}
