#version 460
// Deterministic numbering and statistics of connected components (course I.2.2.1) after
// uf.comp: mode 0 counts the roots (L[p] == p) of each chunk of 1024 pixels, scan.comp turns
// the counts into offsets, mode 1 gives each root its number offset + rank in the chunk + 1
// (stored as L[root] = number | 2^31), so components are numbered in raster order of their
// first pixel; mode 2 writes the label image and accumulates area, bounding box and
// coordinate sums per component with integer atomics, once per run of equal labels in a strip
// of 32 pixels. CPU twin: imsynth_kernel::image::label::{label, components_of,
// ComponentSums}.
#extension GL_EXT_shader_atomic_int64 : require
#include "image.glsl"

layout(local_size_x = 256) in;

layout(std430, binding = 0) buffer Labels { uint L[]; };
layout(std430, binding = 1) buffer Counts { uint counts[]; };
layout(std430, binding = 2) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 3) writeonly buffer Dst { uint dst[]; };
layout(std430, binding = 4) buffer Area { uint area[]; };
// (min x, min y, ~max x, ~max y), all by atomicMin into words filled with ones.
layout(std430, binding = 5) buffer Boxes { uint boxes[]; };
layout(std430, binding = 6) buffer Sums { uint64_t sums[]; };

#define NONE 0xFFFFFFFFu
#define NUMBERED 0x80000000u
#define STRIP 32u

shared uint scan_buf[256];

bool is_root(uint p, uint n) {
    return p < n && L[p] == p;
}

uint label_of(uint p) {
    uint v = L[p];
    if (v == NONE) {
        return 0u;
    }
    return (v & NUMBERED) != 0u ? v & ~NUMBERED : L[v] & ~NUMBERED;
}

void flush(uint label, uint x0, uint x1, uint y) {
    if (label == 0u) {
        return;
    }
    uint i = label - 1u;
    uint len = x1 - x0 + 1u;
    atomicAdd(area[i], len);
    atomicMin(boxes[4u * i], x0);
    atomicMin(boxes[4u * i + 1u], y);
    atomicMin(boxes[4u * i + 2u], ~x1);
    atomicMin(boxes[4u * i + 3u], ~y);
    uint64_t sx = uint64_t(x0 + x1) * uint64_t(len) / 2ul;
    atomicAdd(sums[2u * i], sx);
    atomicAdd(sums[2u * i + 1u], uint64_t(y) * uint64_t(len));
}

void main() {
    load_push();
    uint n = pc.width * pc.height;
    uint t = gl_LocalInvocationIndex;
    uint chunk = gl_WorkGroupID.y * pc.row_width + gl_WorkGroupID.x;
    if (pc.mode <= 1u) {
        uint base = chunk * 1024u + 4u * t;
        uint mine = 0u;
        for (uint j = 0u; j < 4u; ++j) {
            mine += is_root(base + j, n) ? 1u : 0u;
        }
        scan_buf[t] = mine;
        barrier();
        // Inclusive Hillis-Steele scan over the workgroup.
        for (uint d = 1u; d < 256u; d <<= 1) {
            uint add = t >= d ? scan_buf[t - d] : 0u;
            barrier();
            scan_buf[t] += add;
            barrier();
        }
        if (pc.mode == 0u) {
            if (t == 255u && chunk < pc.count) {
                counts[chunk] = scan_buf[255];
            }
            return;
        }
        if (chunk >= pc.count) {
            return;
        }
        uint number = offsets[chunk] + scan_buf[t] - mine;
        for (uint j = 0u; j < 4u; ++j) {
            if (is_root(base + j, n)) {
                number += 1u;
                L[base + j] = number | NUMBERED;
            }
        }
        return;
    }
    uint strips = (pc.pitch + STRIP - 1u) / STRIP;
    uint g = chunk * 256u + t;
    if (g >= strips * pc.height) {
        return;
    }
    uint y = g / strips;
    uint x0 = (g % strips) * STRIP;
    uint run_label = 0u;
    uint run_start = 0u;
    for (uint x = x0; x < min(x0 + STRIP, pc.pitch); ++x) {
        uint label = x < pc.width ? label_of(y * pc.width + x) : 0u;
        dst[y * pc.pitch + x] = label;
        if (label != run_label) {
            flush(run_label, run_start, x - 1u, y);
            run_label = label;
            run_start = x;
        }
    }
    flush(run_label, run_start, min(x0 + STRIP, pc.pitch) - 1u, y);
}
