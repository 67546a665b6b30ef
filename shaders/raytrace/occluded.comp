#version 460
// Any-hit (shadow) ray queries: one invocation per ray, 1 when something cuts the ray.
// CPU twin: imsynth_kernel::raytrace::intersect::occluded.

layout(local_size_x = 64) in;

#define RT_NODES_BINDING 0
#define RT_TRIS_BINDING 1
#include "raytrace.glsl"

layout(std430, binding = 2) readonly buffer Rays { Ray rays[]; };
layout(std430, binding = 3) writeonly buffer Occluded { uint occluded_out[]; };

layout(push_constant) uniform Push {
    uint ray_count;
    uint pad;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.ray_count) {
        return;
    }
    occluded_out[i] = occluded(rays[i]) ? 1u : 0u;
}
