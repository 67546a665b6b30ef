// The z-buffer's own stage structures. Each matches the #[repr(C)] struct of the same name in
// kernel/src/zbuffer/layout.rs under std430 rules (tests/tests/shader_layout.rs checks them).
#ifndef IMSYNTH_ZBUFFER_GLSL
#define IMSYNTH_ZBUFFER_GLSL

#include "gpu_scene.glsl"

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
