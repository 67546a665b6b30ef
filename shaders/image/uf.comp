#version 460
// Union-find over pixels (course I.2.2.1 labelling; Canny's hysteresis), one invocation per
// pixel: mode 0 init (L[p] = p on foreground, NONE elsewhere; the foreground is the non-zero
// samples of a 1-channel 8-bit, f32 or u32 image), mode 1 merge (unite p with its earlier
// neighbours: left and up, plus up-left and up-right for 8-connectivity, pc.p[0] = 4 or 8),
// mode 2 compress (L[p] = its root). Unions link the larger root to the smaller with
// atomicMin (Playne and Hawick 2018), so after the merge dispatch every component is one tree
// whose root is its smallest pixel index, that is its first pixel in raster order, whatever
// the order of execution. CPU twins: label::label (two-pass union-find) and
// contour::hysteresis (a flood); the partitions are the same.
#include "image.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) coherent buffer Labels { uint L[]; };

#define NONE 0xFFFFFFFFu

uint find(uint n) {
    uint next = L[n];
    while (next != n) {
        n = next;
        next = L[n];
    }
    return n;
}

void unite(uint a, uint b) {
    bool done = false;
    while (!done) {
        a = find(a);
        b = find(b);
        if (a < b) {
            uint old = atomicMin(L[b], a);
            done = old == b;
            b = old;
        } else if (b < a) {
            uint old = atomicMin(L[a], b);
            done = old == a;
            a = old;
        } else {
            done = true;
        }
    }
}

bool foreground(uint x, uint y) {
    if (pc.src_format == FORMAT_U8) {
        return BYTE_AT(src, y * (pc.pitch / 4u), x) != 0u;
    }
    uint v = src[y * pc.pitch + x];
    // f32: not equal to 0.0 (either zero); u32: not 0.
    return pc.src_format == FORMAT_F32 ? (v & 0x7FFFFFFFu) != 0u : v != 0u;
}

void main() {
    load_push();
    uint p = job_index();
    if (p >= pc.width * pc.height) {
        return;
    }
    uint x = p % pc.width;
    uint y = p / pc.width;
    if (pc.mode == 0u) {
        L[p] = foreground(x, y) ? p : NONE;
        return;
    }
    if (L[p] == NONE) {
        return;
    }
    if (pc.mode == 2u) {
        L[p] = find(p);
        return;
    }
    if (x > 0u && L[p - 1u] != NONE) {
        unite(p, p - 1u);
    }
    if (y > 0u) {
        uint up = p - pc.width;
        if (L[up] != NONE) {
            unite(p, up);
        }
        if (pc.p[0] == 8u) {
            if (x > 0u && L[up - 1u] != NONE) {
                unite(p, up - 1u);
            }
            if (x + 1u < pc.width && L[up + 1u] != NONE) {
                unite(p, up + 1u);
            }
        }
    }
}
