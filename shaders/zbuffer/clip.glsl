// Shared by the two clip passes (DESIGN §3.2): plane distances and the reservation of setup
// slots. CPU twin: imsynth_kernel::zbuffer::clip (same plane order, same intersection formula).
// Declares the buffers at bindings 0 (frame), 1 (clip-space vertices), 2 (indices) and
// 3 (counters); each pass declares binding 4 (the triangles left to the slow pass), and
// setup.glsl bindings 5 and 6.
#ifndef IMSYNTH_CLIP_GLSL
#define IMSYNTH_CLIP_GLSL

#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
#include "zbuffer.glsl"

layout(std430, binding = 0) readonly buffer Frame { SceneParams frame; };
layout(std430, binding = 1) readonly buffer Clip { vec4 clip[]; };
layout(std430, binding = 2) readonly buffer Indices { uint indices[]; };
layout(std430, binding = 3) buffer Counters { uint counters[]; };

float plane_distance(vec4 v, int plane, float guard) {
    precise float d;
    if (plane == 0) d = v.z;
    else if (plane == 1) d = v.w - v.z;
    else if (plane == 2) d = guard * v.w + v.x;
    else if (plane == 3) d = guard * v.w - v.x;
    else if (plane == 4) d = guard * v.w + v.y;
    else d = guard * v.w - v.y;
    return d;
}

// Reserves `n` consecutive slots of counter `counter` with one atomic per subgroup (the
// subgroup's counts summed, each invocation at its exclusive prefix): a million triangles would
// otherwise contend on a single counter. Slot order varies run to run; the visibility buffer
// does not depend on it (minimum of keys).
uint reserve(uint counter, uint n) {
    uint total = subgroupAdd(n);
    uint offset = subgroupExclusiveAdd(n);
    uint first = 0u;
    if (subgroupElect()) {
        first = atomicAdd(counters[counter], total);
    }
    return subgroupBroadcastFirst(first) + offset;
}

#endif
