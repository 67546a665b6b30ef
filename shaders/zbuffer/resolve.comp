#version 460
// Resolve stage (DESIGN §3.5): shade the winning triangle of every pixel. Perspective-correct
// barycentrics by 2D homogeneous rasterization from the scene triangle's clip vertices.
// CPU twin: imsynth_kernel::zbuffer::resolve.
#include "zbuffer.glsl"
#include "transform.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 0) readonly buffer Frame { SceneParams frame; };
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

// The course's model (IX.4-IX.6): I = Ka Ia + sum att Ip (Kd max(0, N.L) + Ks max(0, R.V)^n).
// The bound is read before the loop: GPU-assisted validation instruments buffer reads in a
// loop condition into a CFG that Mesa 22.3's SPIR-V parser rejects ("Invalid back or
// cross-edge in the CFG").
Lighting illuminate(GpuMaterial m, vec3 p, vec3 n, vec3 v) {
    Lighting out_l = ambient_term(m, frame.ambient.xyz);
    uint light_count = frame.light_count;
    for (uint k = 0u; k < light_count; ++k) {
        Lighting t = light_term(lights[k], m, p, n, v);
        out_l.diffuse += t.diffuse;
        out_l.specular += t.specular;
    }
    return out_l;
}

float det3(vec3 a, vec3 b, vec3 c) {
    precise float cx = b.y * c.z - b.z * c.y;
    precise float cy = b.z * c.x - b.x * c.z;
    precise float cz = b.x * c.y - b.y * c.x;
    precise float d = a.x * cx + a.y * cy + a.z * cz;
    return d;
}

vec3 barycentrics(vec4 c0, vec4 c1, vec4 c2, uint x, uint y) {
    precise float px = (float(x) + 0.5) * (2.0 / float(frame.width)) - 1.0;
    precise float py = (float(y) + 0.5) * (2.0 / float(frame.height)) - 1.0;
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

vec3 vec3_at(uint i) { return vec3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]); }
vec3 normal_at(uint i) { return vec3(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]); }
vec2 uv_at(uint i) { return vec2(uvs[2 * i], uvs[2 * i + 1]); }

void shade_hit(uint i, uvec2 pix, uint64_t v) {
    uint tri = uint(v & 0xffffffffUL);
    uvec3 idx = uvec3(indices[3 * tri], indices[3 * tri + 1], indices[3 * tri + 2]);
    vec3 b = barycentrics(clip[idx.x], clip[idx.y], clip[idx.z], pix.x, pix.y);
    vec3 pos0 = vec3_at(idx.x), pos1 = vec3_at(idx.y), pos2 = vec3_at(idx.z);
    vec3 n0 = normal_at(idx.x), n1 = normal_at(idx.y), n2 = normal_at(idx.z);
    TriInfo info = tris[tri];
    GpuMaterial material = materials[info.material];
    vec3 p = pos0 * b.x + pos1 * b.y + pos2 * b.z;
    vec3 face = info.face_normal.xyz;
    float s = dot(face, view_vector(frame.eye, p)) < 0.0 ? -1.0 : 1.0;
    vec3 smooth_n = normalize_or_zero(n0 * b.x + n1 * b.y + n2 * b.z);
    smooth_n = (smooth_n == vec3(0.0) ? face : smooth_n) * s;
    Lighting lit;
    vec3 normal;
    if (info.shading == 0u) {
        vec3 face_mid = (pos0 + pos1 + pos2) * (1.0 / 3.0);
        normal = face * s;
        lit = illuminate(material, face_mid, normal, view_vector(frame.eye, face_mid));
    } else if (info.shading == 1u) {
        Lighting l0 = illuminate(material, pos0, (n0 == vec3(0.0) ? face : n0) * s, view_vector(frame.eye, pos0));
        Lighting l1 = illuminate(material, pos1, (n1 == vec3(0.0) ? face : n1) * s, view_vector(frame.eye, pos1));
        Lighting l2 = illuminate(material, pos2, (n2 == vec3(0.0) ? face : n2) * s, view_vector(frame.eye, pos2));
        lit.diffuse = l0.diffuse * b.x + l1.diffuse * b.y + l2.diffuse * b.z;
        lit.specular = l0.specular * b.x + l1.specular * b.y + l2.specular * b.z;
        normal = smooth_n;
    } else {
        normal = smooth_n;
        lit = illuminate(material, p, normal, view_vector(frame.eye, p));
    }
    vec3 base = material.color.xyz;
    if (material.has_texture != 0u) {
        vec2 st = uv_at(idx.x) * b.x + uv_at(idx.y) * b.y + uv_at(idx.z) * b.z;
        base = sample_bilinear(material.tex_offset, material.tex_width, material.tex_height, st.x, st.y);
    }
    vec3 rgb = base * lit.diffuse + lit.specular;
    vec4 view_p = mat_mul(frame.view, vec4(p, 1.0));
    out_color[i] = vec4(rgb, 1.0);
    out_normal_depth[i] = vec4(normal, -view_p.z);
    out_ids[i] = uvec2(info.object + 1u, tri + 1u);
}

void main() {
    uvec2 pix = gl_GlobalInvocationID.xy;
    if (pix.x < frame.width && pix.y < frame.height) {
        uint i = pix.y * frame.width + pix.x;
        uint64_t v = vis[i];
        if (v == VIS_CLEAR) {
            out_color[i] = frame.background;
            out_normal_depth[i] = vec4(0.0, 0.0, 0.0, uintBitsToFloat(0x7f800000u));
            out_ids[i] = uvec2(0u);
        } else {
            shade_hit(i, pix, v);
        }
    }
}
