// Structures shared with Rust: each matches the #[repr(C)] struct of the same name in
// kernel/src/raster/layout.rs under std430 rules (tests/tests/gpu_layout.rs checks them).
#ifndef IMSYNTH_ZBUFFER_GLSL
#define IMSYNTH_ZBUFFER_GLSL

#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

struct FrameParams {
    mat4 view_proj;
    mat4 view;
    vec4 eye;
    vec4 ambient;
    vec4 background;
    uint width;
    uint height;
    uint vertex_count;
    uint triangle_count;
    uint light_count;
    uint cull_backfaces;
    uint sub_capacity;
    float guard;
};

struct TriInfo {
    vec4 face_normal;
    uint material;
    uint object;
    uint shading;
    uint pad;
};

struct GpuMaterial {
    vec4 color;
    float ka;
    float kd;
    float ks;
    float shininess;
    uint has_texture;
    uint tex_offset;
    uint tex_width;
    uint tex_height;
};

const uint LIGHT_DIRECTIONAL = 0u;
const uint LIGHT_POINT = 1u;
const uint LIGHT_SPOT = 2u;

struct GpuLight {
    vec4 position;
    vec4 direction;
    vec4 color;
    vec4 attenuation_cutoff;
    float exponent;
    uint kind;
    uint pad0;
    uint pad1;
};

struct SubTri {
    vec4 v[3];
    uint tri;
    uint pad0;
    uint pad1;
    uint pad2;
};

const uint KIND_DROPPED = 0u;
const uint KIND_SMALL = 1u;
const uint KIND_LARGE = 2u;

struct SetupTri {
    int x[3];
    int y[3];
    int bbox[4]; // min x, min y, max x, max y (scalar array: 4-byte aligned as in Rust)
    float z0;
    float dz1;
    float dz2;
    float inv_area;
    uint tri;
    uint kind;
};

// Counters written by the clip and setup stages.
const uint COUNTER_SUBS = 0u;
const uint COUNTER_LARGE = 1u;
// Triangles the clip stage's fast pass leaves to the slow pass.
const uint COUNTER_SLOW_CLIP = 2u;

const uint64_t VIS_CLEAR = 0xffffffffffffffffUL;

#endif
