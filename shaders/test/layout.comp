#version 460
// Test only (tests/tests/shader_layout.rs): reads one of each shared struct and writes every
// field, in declaration order, as raw 32-bit words. If a Rust #[repr(C)] struct and its GLSL
// twin disagree on any offset, the words come back in the wrong places.
#include "../zbuffer/zbuffer.glsl"

layout(local_size_x = 1) in;

layout(std430, binding = 0) readonly buffer Frames { SceneParams frames[]; };
layout(std430, binding = 1) readonly buffer Tris { TriInfo tris[]; };
layout(std430, binding = 2) readonly buffer Materials { GpuMaterial materials[]; };
layout(std430, binding = 3) readonly buffer Lights { GpuLight lights[]; };
layout(std430, binding = 4) readonly buffer Subs { SubTri subs[]; };
layout(std430, binding = 5) readonly buffer Setups { SetupTri setups[]; };
layout(std430, binding = 6) writeonly buffer Words { uint words[]; };

uint n = 0u;
void put(uint w) { words[n] = w; n += 1u; }
void putf(float f) { put(floatBitsToUint(f)); }
void put4(vec4 v) { putf(v.x); putf(v.y); putf(v.z); putf(v.w); }
void putm(mat4 m) { put4(m[0]); put4(m[1]); put4(m[2]); put4(m[3]); }

void main() {
    SceneParams f = frames[0];
    putm(f.view_proj); putm(f.view); put4(f.eye); put4(f.ambient); put4(f.background);
    put(f.width); put(f.height); put(f.vertex_count); put(f.triangle_count);
    put(f.light_count); put(f.cull_backfaces); put(f.sub_capacity); putf(f.guard);
    TriInfo t = tris[0];
    put4(t.face_normal); put(t.material); put(t.object); put(t.shading); put(t.pad);
    GpuMaterial m = materials[0];
    put4(m.color); putf(m.ka); putf(m.kd); putf(m.ks); putf(m.shininess);
    put(m.has_texture); put(m.tex_offset); put(m.tex_width); put(m.tex_height);
    GpuLight l = lights[0];
    put4(l.position); put4(l.direction); put4(l.color); put4(l.attenuation_cutoff);
    putf(l.exponent); put(l.kind); put(l.pad0); put(l.pad1);
    SubTri s = subs[0];
    put4(s.v[0]); put4(s.v[1]); put4(s.v[2]); put(s.tri); put(s.pad0); put(s.pad1); put(s.pad2);
    SetupTri u = setups[0];
    for (int k = 0; k < 3; ++k) put(uint(u.x[k]));
    for (int k = 0; k < 3; ++k) put(uint(u.y[k]));
    for (int k = 0; k < 4; ++k) put(uint(u.bbox[k]));
    putf(u.z0); putf(u.dz1); putf(u.dz2); putf(u.inv_area); put(u.tri); put(u.kind);
}
