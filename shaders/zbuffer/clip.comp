#version 460
// Clip stage, fast pass (DESIGN §3.2): one invocation per triangle. A triangle outside one
// plane of the view volume is dropped; one inside the guard band on every plane is passed on
// as it is; the others (few in most scenes) are listed for `clip_slow.comp`, which clips them.
// The split keeps the Sutherland-Hodgman arrays out of this shader: on llvmpipe their mere
// presence cost about 40% of the pass. CPU twin: imsynth_kernel::raster::clip.
#include "clip.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 5) writeonly buffer Slow { uint slow[]; };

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
        emit(reserve(COUNTER_SUBS, 1u), v[0], v[1], v[2], t);
    }
}
