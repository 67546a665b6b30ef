#version 460
// Clip and setup stages, slow pass (DESIGN §3.2, §3.3): homogeneous Sutherland-Hodgman
// clipping, against the near and far planes and the guard band, of the triangles the fast pass
// listed, then a fan of sub-triangles, each set up. Launched indirectly with one invocation per
// listed triangle. CPU twin: imsynth_kernel::zbuffer::clip (same plane order, same intersection
// formula) then imsynth_kernel::zbuffer::setup.
#include "clip.glsl"
#include "setup.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 4) readonly buffer Slow { uint slow[]; };

const int MAX_POLYGON = 9;

vec4 lerp4(vec4 a, vec4 b, float t) {
    precise vec4 r = a + t * (b - a);
    return r;
}

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k >= counters[COUNTER_SLOW_CLIP]) {
        return;
    }
    uint t = slow[k];
    vec4 poly[MAX_POLYGON];
    vec4 next[MAX_POLYGON];
    poly[0] = clip[indices[3 * t]];
    poly[1] = clip[indices[3 * t + 1]];
    poly[2] = clip[indices[3 * t + 2]];
    int n = 3;
    for (int plane = 0; plane < 6; ++plane) {
        int m = 0;
        for (int i = 0; i < n; ++i) {
            vec4 a = poly[i];
            vec4 b = poly[(i + 1) % n];
            float da = plane_distance(a, plane, frame.guard);
            float db = plane_distance(b, plane, frame.guard);
            if (da >= 0.0) {
                next[m] = a;
                m += 1;
            }
            if (((da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0)) && m < MAX_POLYGON) {
                next[m] = da >= 0.0 ? lerp4(a, b, da / (da - db)) : lerp4(b, a, db / (db - da));
                m += 1;
            }
        }
        for (int i = 0; i < m; ++i) {
            poly[i] = next[i];
        }
        n = m;
        if (n < 3) {
            return;
        }
    }
    uint first = reserve(COUNTER_SUBS, uint(n - 2));
    for (int j = 1; j < n - 1; ++j) {
        vec4 fan[3] = vec4[3](poly[0], poly[j], poly[j + 1]);
        setup_triangle(first + uint(j - 1), fan, t);
    }
}
