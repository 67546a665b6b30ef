#version 460
// Resolve stage (DESIGN §3.5): shade the winning triangle of every pixel. Perspective-correct
// barycentrics by 2D homogeneous rasterization from the scene triangle's clip vertices.
// The shading is shade_surface (shaders/common/shade.glsl). CPU twin:
// imsynth_kernel::zbuffer::resolve.
#include "zbuffer.glsl"
#include "transform.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 0) readonly buffer Scene { SceneParams scene; };
layout(std430, binding = 1) readonly buffer Vis { uint64_t vis[]; };
layout(std430, binding = 2) readonly buffer Clip { vec4 clip[]; };
layout(std430, binding = 3) readonly buffer Positions { float positions[]; };
layout(std430, binding = 4) readonly buffer Normals { float normals[]; };
layout(std430, binding = 5) readonly buffer Uvs { float uvs[]; };
layout(std430, binding = 6) readonly buffer Indices { uint indices[]; };
layout(std430, binding = 7) readonly buffer Tris { TriInfo tris[]; };
layout(std430, binding = 8) readonly buffer Materials { GpuMaterial materials[]; };
layout(std430, binding = 9) readonly buffer Lights { GpuLight lights[]; };
layout(std430, binding = 10) readonly buffer Texels { vec4 texels[]; };
layout(std430, binding = 11) writeonly buffer OutColor { vec4 out_color[]; };
layout(std430, binding = 12) writeonly buffer OutNormalDepth { vec4 out_normal_depth[]; };
layout(std430, binding = 13) writeonly buffer OutIds { uvec2 out_ids[]; };

#include "shade.glsl"

// The z-buffer shades what it sees: every light reaches every point.
bool light_reaches(GpuLight light, vec3 p, vec3 face) { return true; }

float det3(vec3 a, vec3 b, vec3 c) {
    precise float cx = b.y * c.z - b.z * c.y;
    precise float cy = b.z * c.x - b.x * c.z;
    precise float cz = b.x * c.y - b.y * c.x;
    precise float d = a.x * cx + a.y * cy + a.z * cz;
    return d;
}

vec3 barycentrics(vec4 c0, vec4 c1, vec4 c2, uint x, uint y) {
    precise float px = (float(x) + 0.5) * (2.0 / float(scene.width)) - 1.0;
    precise float py = (float(y) + 0.5) * (2.0 / float(scene.height)) - 1.0;
    vec3 p = vec3(px, py, 1.0);
    vec3 h0 = c0.xyw;
    vec3 h1 = c1.xyw;
    vec3 h2 = c2.xyw;
    float l0 = det3(p, h1, h2);
    float l1 = det3(p, h2, h0);
    float l2 = det3(p, h0, h1);
    precise float sum = l0 + l1 + l2;
    if (sum == 0.0 || isinf(sum) || isnan(sum)) {
        return vec3(1.0 / 3.0);
    }
    return vec3(l0 / sum, l1 / sum, l2 / sum);
}

void shade_hit(uint i, uvec2 pix, uint64_t v) {
    uint tri = uint(v & 0xffffffffUL);
    uvec3 idx = uvec3(indices[3 * tri], indices[3 * tri + 1], indices[3 * tri + 2]);
    vec3 b = barycentrics(clip[idx.x], clip[idx.y], clip[idx.z], pix.x, pix.y);
    Shaded s = shade_surface(tri, b, true, vec3(0.0));
    vec4 view_p = mat_mul(scene.view, vec4(s.p, 1.0));
    out_color[i] = vec4(s.color, 1.0);
    out_normal_depth[i] = vec4(s.normal, -view_p.z);
    out_ids[i] = uvec2(tris[tri].object + 1u, tri + 1u);
}

void main() {
    uvec2 pix = gl_GlobalInvocationID.xy;
    if (pix.x < scene.width && pix.y < scene.height) {
        uint i = pix.y * scene.width + pix.x;
        uint64_t v = vis[i];
        if (v == VIS_CLEAR) {
            out_color[i] = scene.background;
            out_normal_depth[i] = vec4(0.0, 0.0, 0.0, uintBitsToFloat(0x7f800000u));
            out_ids[i] = uvec2(0u);
        } else {
            shade_hit(i, pix, v);
        }
    }
}
