#version 460
// One channel of a rendered image as 8-bit texels, one uint each (the first byte in the low
// bits): the colour sRGB-encoded (IEC 61966-2-1, alpha linear), the depth as grey (nearest
// finite depth 255, farthest 48, none 0; the range from depth_range.comp), the normal as
// n * 0.5 + 0.5, ids as id * ID_SPREAD mod 2^24 in 24-bit RGB. f32 CPU twin:
// imsynth_scene::view::channel::channel_rgba8 (with imsynth_scene::io::png::linear_to_srgb8).
#include "present.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 0) readonly buffer Color { vec4 color[]; };
layout(std430, binding = 1) readonly buffer NormalDepth { vec4 normal_depth[]; };
layout(std430, binding = 2) readonly buffer Ids { uvec2 ids[]; };
layout(std430, binding = 3) readonly buffer Range { uint range[]; };
layout(std430, binding = 4) writeonly buffer Texels { uint texels[]; };

// A value in [0, 1] scaled to 8 bits, rounded to nearest; NaN 0.
uint unit8(float v) {
    return isnan(v) ? 0u : uint(clamp(v, 0.0, 1.0) * 255.0 + 0.5);
}

float srgb_encode(float c) {
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

uint srgb8(float c) {
    return isnan(c) ? 0u : unit8(srgb_encode(clamp(c, 0.0, 1.0)));
}

uvec4 id_colour(uint id) {
    uint v = (id * pc.id_spread) & 0xFFFFFFu;
    return uvec4(v >> 16u, (v >> 8u) & 255u, v & 255u, 255u);
}

uvec4 texel(uint i) {
    if (pc.channel == CHANNEL_COLOUR) {
        vec4 c = color[i];
        return uvec4(srgb8(c.r), srgb8(c.g), srgb8(c.b), unit8(c.a));
    }
    if (pc.channel == CHANNEL_ID) {
        return id_colour(ids[i].x);
    }
    if (pc.channel == CHANNEL_PRIM) {
        return id_colour(ids[i].y);
    }
    vec4 nd = normal_depth[i];
    if (pc.channel == CHANNEL_NORMAL) {
        if (all(equal(nd.xyz, vec3(0.0)))) {
            return uvec4(0u, 0u, 0u, 255u);
        }
        vec3 n = clamp(nd.xyz, -1.0, 1.0) * 0.5 + 0.5;
        return uvec4(unit8(n.x), unit8(n.y), unit8(n.z), 255u);
    }
    // CHANNEL_DEPTH
    if (!finite(nd.w)) {
        return uvec4(0u, 0u, 0u, 255u);
    }
    float near = depth_unkey(range[0]);
    float span = depth_unkey(~range[1]) - near;
    float t = span > 0.0 ? (nd.w - near) / span : 0.0;
    uint g = uint(255.0 - 207.0 * t + 0.5);
    return uvec4(g, g, g, 255u);
}

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= pc.width || p.y >= pc.height) {
        return;
    }
    uint i = p.y * pc.width + p.x;
    uvec4 t = texel(i);
    if (pc.bgra != 0u) {
        t = t.bgra;
    }
    texels[i] = t.x | (t.y << 8u) | (t.z << 16u) | (t.w << 24u);
}
