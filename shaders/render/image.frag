#version 430
// Composite a premultiplied RGBA image drawn on the CPU (the scene's legend) whose lower-left pixel
// sits at u_origin in this target's pixels; the draw is scissored to the image's box. Pixels outside
// the image (multisampled scissoring lets some samples of the row and column next to the box through)
// draw nothing.
uniform sampler2D u_image;
uniform ivec2 u_origin;

out vec4 frag_color;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy) - u_origin;
    ivec2 size = textureSize(u_image, 0);
    if (any(lessThan(texel, ivec2(0))) || any(greaterThanEqual(texel, size))) discard;
    vec4 color = texelFetch(u_image, texel, 0);
    if (color.a <= 0.0) discard;
    frag_color = color;
}
