#version 430
// Surface shading, the same for every pipeline.
//
// Two-sided: the side is decided geometrically (the screen-space face normal
// cross(dFdx p, dFdy p) always faces the viewer; the shading normal facing
// away from it means we see the back), so patch winding does not matter.
// The back side is lit with the flipped normal and the back colour.
//
// u_mode 0 Blinn-Phong: hemisphere ambient + sum over lights of
//          kd max(n.l, 0) + ks (s + 8) / (8 pi) max(n.h, 0)^s max(n.l, 0)
//          (the energy-conserving normalization: the highlight's total
//          energy stays constant across shininess s), in linear light.
// u_mode 1 zebra: stripes of the reflected view vector's elevation angle,
//          the class-A surface check (kinks in stripes = G1/G2 breaks).
// u_mode 2 curvature: mean or Gaussian curvature on a diverging ramp.
// u_mode 3 normals: the world normal as colour.
// Overlays in the same pass: isoparametric lines from uv, wireframe from the
// geometry stage's edge distances, both anti-aliased by pixel distance.
#include "render/common.glsl"

in vec3 g_position_world;
in vec3 g_normal_world;
in vec2 g_uv;
flat in int g_patch;
noperspective in vec3 g_edge_distance;

uniform mat4 u_view;
uniform vec3 u_eye_world;
uniform vec3 u_view_axis_world;    // toward the camera (orthographic view vector)
uniform int u_orthographic;
uniform vec4 u_color;              // sRGB front colour, alpha = opacity
uniform vec3 u_back_color;         // sRGB
uniform vec4 u_material;           // ambient, diffuse, specular, shininess
uniform int u_mode;
uniform float u_zebra_stripes;
uniform int u_light_count;
uniform vec3 u_light_direction[3]; // view space, toward the light
uniform vec3 u_light_color[3];     // linear, intensity folded in
uniform vec3 u_sky;                // linear ambient from above (view space +y)
uniform vec3 u_ground;             // linear ambient from below
uniform ivec2 u_iso_count;         // 0 = off
uniform float u_iso_width;
uniform vec4 u_iso_color;          // sRGB + opacity
uniform float u_wire_width;        // 0 = off
uniform vec4 u_wire_color;         // sRGB + opacity
uniform vec2 u_tile_offset;        // this tile's lower-left corner in the image, pixels (dither)

#ifdef CURVATURE
#include "render/curvature.glsl"
#endif

out vec4 frag_color;

vec3 blinn_phong(vec3 n_view, vec3 v_view, vec3 base) {
    float hemi = 0.5 + 0.5 * n_view.y;
    vec3 color = u_material.x * base * mix(u_ground, u_sky, hemi);
    float s = u_material.w;
    for (int i = 0; i < u_light_count; ++i) {
        vec3 l = u_light_direction[i];
        float nl = max(dot(n_view, l), 0.0);
        vec3 h = normalize(l + v_view);
        float spec = u_material.z * (s + 8.0) / (8.0 * 3.14159265) * pow(max(dot(n_view, h), 0.0), s) * nl;
        color += u_light_color[i] * (u_material.y * nl * base + spec);
    }
    return color;
}

vec3 zebra(vec3 n_view, vec3 v_view) {
    vec3 r = reflect(-v_view, n_view);
    float angle = asin(clamp(r.y, -1.0, 1.0)) / 3.14159265 + 0.5;   // 0..1
    float x = angle * u_zebra_stripes;
    float w = max(fwidth(x), 1e-4);
    float stripe = smoothstep(-w, w, sin(6.2831853 * x) / 6.2831853);
    float shade = 0.55 + 0.45 * max(n_view.z, 0.0);
    return mix(vec3(0.02), vec3(0.92), stripe) * shade;
}

float line_coverage(vec2 x, float width) {
    // Pixel distance to the nearest integer line of x, per component.
    vec2 d = abs(fract(x - 0.5) - 0.5) / max(fwidth(x), vec2(1e-6));
    float dist = min(d.x, d.y);
    return clamp(width * 0.5 + 0.5 - dist, 0.0, 1.0);
}

void main() {
    vec3 face = cross(dFdx(g_position_world), dFdy(g_position_world));
    vec3 n = g_normal_world;
    float n_len = length(n);
    n = n_len > 0.0 ? n / n_len : normalize(face);
    bool back = dot(n, face) < 0.0;
    if (back) n = -n;
    vec3 v_world = u_orthographic == 1 ? u_view_axis_world : normalize(u_eye_world - g_position_world);
    vec3 n_view = normalize(mat3(u_view) * n);
    vec3 v_view = normalize(mat3(u_view) * v_world);
    vec3 base = srgb_to_linear(back ? u_back_color : u_color.rgb);

    vec3 linear;
    if (u_mode == 1) {
        linear = zebra(n_view, v_view);
    } else if (u_mode == 3) {
        linear = srgb_to_linear(n * 0.5 + 0.5);
#ifdef CURVATURE
    } else if (u_mode == 2) {
        linear = curvature_color(g_patch, g_uv) * (0.6 + 0.4 * max(n_view.z, 0.0));
#endif
    } else {
        linear = blinn_phong(n_view, v_view, base);
    }
    vec3 color = linear_to_srgb(linear);

    if (u_iso_count.x > 0) {
        float c = line_coverage(g_uv * vec2(u_iso_count), u_iso_width) * u_iso_color.a;
        color = mix(color, u_iso_color.rgb, c);
    }
    if (u_wire_width > 0.0) {
        float d = min(g_edge_distance.x, min(g_edge_distance.y, g_edge_distance.z));
        float c = clamp(u_wire_width * 0.5 + 0.5 - d, 0.0, 1.0) * u_wire_color.a;
        color = mix(color, u_wire_color.rgb, c);
    }
    color += dither(gl_FragCoord.xy + u_tile_offset);
    frag_color = vec4(color * u_color.a, u_color.a);
}
