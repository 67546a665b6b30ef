#version 460
// Clip and setup stages, fast pass (DESIGN §3.2, §3.3): one invocation per triangle. A
// triangle outside one plane of the view volume is dropped; one inside the guard band on every
// plane is set up at once; the others (few in most scenes) are listed for `clip_slow.comp`,
// which clips and sets them up. The split keeps the Sutherland-Hodgman arrays out of this
// shader (on llvmpipe their mere presence cost about 40% of the pass), and setting up here
// saves writing and reading back a 64-byte sub-triangle per triangle. CPU twin:
// imsynth_kernel::zbuffer::clip then imsynth_kernel::zbuffer::setup.
#include "clip.glsl"
#include "setup.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 4) writeonly buffer Slow { uint slow[]; };

void main() {
    uint t = gl_GlobalInvocationID.x;
    if (t >= frame.triangle_count) {
        return;
    }
    vec4 v[3] = vec4[3](clip[indices[3 * t]], clip[indices[3 * t + 1]], clip[indices[3 * t + 2]]);
    bool needs = false;
    for (int plane = 0; plane < 6; ++plane) {
        bool all_out = true;
        for (int i = 0; i < 3; ++i) {
            all_out = all_out && plane_distance(v[i], plane, 1.0) < 0.0;
            needs = needs || plane_distance(v[i], plane, frame.guard) < 0.0;
        }
        if (all_out) {
            return;
        }
    }
    if (needs) {
        slow[reserve(COUNTER_SLOW_CLIP, 1u)] = t;
    } else {
        setup_triangle(reserve(COUNTER_SUBS, 1u), v, t);
    }
}
