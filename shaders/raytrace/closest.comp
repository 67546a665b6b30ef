#version 460
// Closest-hit ray queries: one invocation per ray. CPU twin:
// imsynth_kernel::raytrace::intersect::closest_hit.

layout(local_size_x = 64) in;

#define RT_NODES_BINDING 0
#define RT_TRIS_BINDING 1
#include "raytrace.glsl"

layout(std430, binding = 2) readonly buffer Rays { Ray rays[]; };
layout(std430, binding = 3) writeonly buffer Hits { Hit hits[]; };

layout(push_constant) uniform Push {
    uint ray_count;
    uint cull;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.ray_count) {
        return;
    }
    hits[i] = closest_hit(rays[i], pc.cull != 0u);
}
