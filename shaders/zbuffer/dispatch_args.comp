#version 460
// Workgroup counts of an indirect dispatch (vkCmdDispatchIndirect), from a counter written by an
// earlier stage. With `tiles_x` = 0: `ceil(count / per_group)` workgroups in a row (the clip
// stage's slow pass). Otherwise: the `tiles_x` x `tiles_y` tiles when the count is not zero,
// none when it is (the tile pass: a tile workgroup costs llvmpipe about 12 us even when it has
// nothing to do, 100 ms at 1920x1080, and a scene of small triangles has no large one). No CPU
// twin: it computes no image data.
#include "zbuffer.glsl"

layout(local_size_x = 1) in;

layout(std430, binding = 0) readonly buffer Counters { uint counters[]; };
layout(std430, binding = 1) writeonly buffer Args { uint args[]; };

layout(push_constant) uniform Push {
    uint counter;
    uint per_group;
    uint tiles_x;
    uint tiles_y;
} pc;

void main() {
    uint count = counters[pc.counter];
    if (pc.tiles_x == 0u) {
        args[0] = (count + pc.per_group - 1u) / pc.per_group;
        args[1] = 1u;
    } else {
        args[0] = count > 0u ? pc.tiles_x : 0u;
        args[1] = count > 0u ? pc.tiles_y : 0u;
    }
    args[2] = 1u;
}
