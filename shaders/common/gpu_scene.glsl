// The GPU scene both renderers read. Each struct matches the #[repr(C)] struct of the same
// name in kernel/src/gpu_scene/layout.rs under std430 rules (tests/tests/shader_layout.rs
// checks them).
#ifndef IMSYNTH_GPU_SCENE_GLSL
#define IMSYNTH_GPU_SCENE_GLSL

#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

struct SceneParams {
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

#endif
