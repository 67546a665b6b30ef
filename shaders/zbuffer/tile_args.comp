#version 460
// Workgroup counts of the tile pass (DESIGN §3.4), read by vkCmdDispatchIndirect: every 16x16
// tile when the setup stage found large triangles, none otherwise. A tile workgroup costs
// llvmpipe about 12 us even when it has nothing to do (8160 of them at 1920x1080: 100 ms),
// and a scene of small triangles has no large one. No CPU twin: it computes no image data.
#include "zbuffer.glsl"

layout(local_size_x = 1) in;

layout(std430, binding = 0) readonly buffer Frame { FrameParams frame; };
layout(std430, binding = 1) readonly buffer Counters { uint counters[]; };
layout(std430, binding = 2) writeonly buffer Args { uint args[]; };

void main() {
    bool any = counters[COUNTER_LARGE] > 0u;
    args[0] = any ? (frame.width + 15u) / 16u : 0u;
    args[1] = any ? (frame.height + 15u) / 16u : 0u;
    args[2] = 1u;
}
