#version 460
// The nearest and farthest finite view depth of a rendered image, for the viewer's depth
// channel (channel.comp). CPU twin: the range fold of
// imsynth_scene::view::channel::channel_rgba8.
#include "present.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 0) readonly buffer NormalDepth { vec4 normal_depth[]; };
layout(std430, binding = 1) buffer Range { uint range[]; };

shared uint local_min;
shared uint local_max;

void main() {
    if (gl_LocalInvocationIndex == 0u) {
        local_min = 0xFFFFFFFFu;
        local_max = 0xFFFFFFFFu;
    }
    barrier();
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x < pc.width && p.y < pc.height) {
        float d = normal_depth[p.y * pc.width + p.x].w;
        if (finite(d)) {
            atomicMin(local_min, depth_key(d));
            atomicMin(local_max, ~depth_key(d));
        }
    }
    barrier();
    if (gl_LocalInvocationIndex == 0u) {
        if (local_min != 0xFFFFFFFFu) {
            atomicMin(range[0], local_min);
        }
        if (local_max != 0xFFFFFFFFu) {
            atomicMin(range[1], local_max);
        }
    }
}
