#version 460
// Raster stage, small triangles (DESIGN §3.4): one invocation per triangle over its bounding
// box. CPU twin: imsynth_kernel::zbuffer::coverage.
#extension GL_EXT_shader_atomic_int64 : require
#include "coverage.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Frame { SceneParams frame; };
layout(std430, binding = 1) readonly buffer Counters { uint counters[]; };
layout(std430, binding = 2) readonly buffer Setup { SetupTri setup[]; };
layout(std430, binding = 3) buffer Vis { uint64_t vis[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint count = min(counters[COUNTER_SUBS], frame.sub_capacity);
    if (i >= count) {
        return;
    }
    SetupTri t = setup[i];
    if (t.kind != KIND_SMALL) {
        return;
    }
    for (int py = t.bbox[1]; py <= t.bbox[3]; ++py) {
        for (int px = t.bbox[0]; px <= t.bbox[2]; ++px) {
            uint64_t v = cover(t, px, py);
            uint p = uint(py) * frame.width + uint(px);
            if (v < vis[p]) {
                atomicMin(vis[p], v);
            }
        }
    }
}
