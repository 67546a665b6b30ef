#version 460
// Test only (tests/tests/shader_layout.rs): reads one of each struct shared with Rust (the GPU
// scene, the z-buffer's stages, the ray tracer, the deformation records) and writes every
// field, in declaration order, as raw 32-bit words. If a Rust #[repr(C)] struct and its GLSL
// twin disagree on any offset, the words come back in the wrong places.
#include "../zbuffer/zbuffer.glsl"
#define RT_NODES_BINDING 7
#define RT_TRIS_BINDING 8
#include "../raytrace/raytrace.glsl"
#define DEFORM_RECORDS_BINDING 13
#define DEFORM_DATA_BINDING 14
#include "../deform/deform.glsl"

layout(local_size_x = 1) in;

layout(std430, binding = 0) readonly buffer Frames { SceneParams frames[]; };
layout(std430, binding = 1) readonly buffer Tris { TriInfo tris[]; };
layout(std430, binding = 2) readonly buffer Materials { GpuMaterial materials[]; };
layout(std430, binding = 3) readonly buffer Lights { GpuLight lights[]; };
layout(std430, binding = 4) readonly buffer Subs { SubTri subs[]; };
layout(std430, binding = 5) readonly buffer Setups { SetupTri setups[]; };
layout(std430, binding = 6) writeonly buffer Words { uint words[]; };
layout(std430, binding = 9) readonly buffer RtMaterials { RtMaterial rt_materials[]; };
layout(std430, binding = 10) readonly buffer Params { TraceParams trace_params[]; };
layout(std430, binding = 11) readonly buffer Rays { Ray rays[]; };
layout(std430, binding = 12) readonly buffer Hits { Hit hits[]; };

uint n = 0u;
void put(uint w) { words[n] = w; n += 1u; }
void putf(float f) { put(floatBitsToUint(f)); }
void put3(vec3 v) { putf(v.x); putf(v.y); putf(v.z); }
void put4(vec4 v) { putf(v.x); putf(v.y); putf(v.z); putf(v.w); }
void putm(mat4 m) { put4(m[0]); put4(m[1]); put4(m[2]); put4(m[3]); }
void put_function(GpuFunction f) {
    put4(f.params); putf(f.domain.x); putf(f.domain.y); put(f.kind); put(f.extension);
    put(f.offset); put(f.count); put(f.order); put(f.pad);
}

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
    BvhNode b = nodes[0];
    put3(b.left_min); put(b.left); put3(b.left_max); put(b.right);
    put3(b.right_min); put(b.pad0); put3(b.right_max); put(b.pad1);
    RtTriangle r = rt_tris[0];
    put3(r.v0); put(r.tri); put3(r.v1); put(r.pad0); put3(r.v2); put(r.pad1);
    RtMaterial rm = rt_materials[0];
    putf(rm.reflectivity); putf(rm.transparency); putf(rm.ior); put(rm.pad);
    TraceParams tp = trace_params[0];
    put4(tp.ray_origin); put4(tp.origin_dx); put4(tp.origin_dy);
    put4(tp.ray_dir); put4(tp.dir_dx); put4(tp.dir_dy);
    put4(tp.near_a); put4(tp.near_b); put4(tp.far_a); put4(tp.far_b);
    put(tp.max_depth); put(tp.shadows); put(tp.node_count);
    put(tp.triangle_count);
    Ray ray = rays[0];
    put3(ray.origin); putf(ray.t_min); put3(ray.dir); putf(ray.t_max);
    Hit h = hits[0];
    putf(h.t); putf(h.u); putf(h.v); put(h.tri);
    GpuRecord rec = records[0];
    put(rec.kind); put(rec.selection); put(rec.application); put(rec.flags);
    put(rec.ints.x); put(rec.ints.y); put(rec.ints.z); put(rec.ints.w);
    for (int k = 0; k < 8; ++k) put4(rec.v[k]);
    put_function(rec.f); put_function(rec.g);
}
