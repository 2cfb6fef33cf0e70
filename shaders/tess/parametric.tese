#version 430
// Tessellation evaluation for an expression curve (geometry.ParametricCurve)
// drawn as isolines: the curve's generated GLSL (parametric_position,
// parametric_derivative, parametric_domain) is the loader's prelude, and the
// levels come from tess/curve.tesc in uniform mode (u_level uniform segments
// in all, shared among u_subdivisions instances; the vertex k of them sits at
// s = k / u_level). Outputs as tess/curve.tese.
#include "lib/tess_uniforms.glsl"

layout(isolines, equal_spacing) in;

patch in int tc_primitive;
patch in int tc_subdomain;

out vec3 te_position_world;
out vec3 te_tangent_world;
out float te_t;
flat out int te_curve;

void main() {
    float s = float(uniform_index(tc_subdomain, gl_TessCoord.x)) / float(uniform_total());
    float t = mix(parametric_domain.x, parametric_domain.y, s);
    vec4 world = u_model * vec4(parametric_position(t), 1.0);
    te_position_world = world.xyz;
    te_tangent_world = mat3(u_model) * parametric_derivative(t);
    te_t = s;  // 0 and 1 at the curve's ends (render/stroke.geom caps them)
    te_curve = 0;
    gl_Position = u_projection * (u_view * world);
}
