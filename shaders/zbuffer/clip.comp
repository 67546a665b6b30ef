#version 460
// Clip stage (DESIGN §3.2). CPU twin: imsynth_kernel::raster::clip (same plane order, same
// intersection formula). Sub-triangles are appended with an atomic counter: their order
// varies, but the visibility buffer does not depend on it (minimum of keys).
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
#include "zbuffer.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Frame { FrameParams frame; };
layout(std430, binding = 1) readonly buffer Clip { vec4 clip[]; };
layout(std430, binding = 2) readonly buffer Indices { uint indices[]; };
layout(std430, binding = 3) writeonly buffer Subs { SubTri subs[]; };
layout(std430, binding = 4) buffer Counters { uint counters[]; };

const int MAX_POLYGON = 9;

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

vec4 lerp4(vec4 a, vec4 b, float t) {
    precise vec4 r = a + t * (b - a);
    return r;
}

// Reserves `n` consecutive sub-triangle slots with one atomic per subgroup (the subgroup's
// counts summed, each invocation at its exclusive prefix): a million triangles would
// otherwise contend on a single counter. Slot order varies run to run; the visibility buffer
// does not depend on it.
uint reserve(uint n) {
    uint total = subgroupAdd(n);
    uint offset = subgroupExclusiveAdd(n);
    uint first = 0u;
    if (subgroupElect()) {
        first = atomicAdd(counters[COUNTER_SUBS], total);
    }
    return subgroupBroadcastFirst(first) + offset;
}

void emit(uint slot, vec4 a, vec4 b, vec4 c, uint tri) {
    if (slot < frame.sub_capacity) {
        SubTri s;
        s.v[0] = a;
        s.v[1] = b;
        s.v[2] = c;
        s.tri = tri;
        s.pad0 = 0u;
        s.pad1 = 0u;
        s.pad2 = 0u;
        subs[slot] = s;
    }
}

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
    if (!needs) {
        emit(reserve(1u), v[0], v[1], v[2], t);
        return;
    }
    vec4 poly[MAX_POLYGON];
    vec4 next[MAX_POLYGON];
    poly[0] = v[0];
    poly[1] = v[1];
    poly[2] = v[2];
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
    uint first = reserve(uint(n - 2));
    for (int k = 1; k < n - 1; ++k) {
        emit(first + uint(k - 1), poly[0], poly[k], poly[k + 1], t);
    }
}
