#version 460
// 256-bin histograms of an 8-bit image, one per channel (course I.2.1.6), with integer
// atomics: per workgroup in shared memory, then one global atomicAdd per non-empty bin, so the
// counts are exact and independent of scheduling. CPU twin:
// imsynth_kernel::image::histogram::histogram_u8. Each invocation reads one word (4 samples).
#include "image.glsl"

layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) buffer Hist { uint hist[]; };

shared uint local_hist[4 * 256];

void main() {
    load_push();
    uint c = pc.channels;
    for (uint i = gl_LocalInvocationIndex; i < c * 256u; i += 256u) {
        local_hist[i] = 0u;
    }
    barrier();
    uint g = job_index();
    uint words = row_words(FORMAT_U8, c);
    if (g < words * pc.height) {
        uint row = g / words;
        uint w = g % words;
        uint word = src[g];
        for (uint j = 0u; j < 4u; ++j) {
            uint s = 4u * w + j;
            if (s / c < pc.width) {
                atomicAdd(local_hist[(s % c) * 256u + ((word >> (8u * j)) & 255u)], 1u);
            }
        }
    }
    barrier();
    for (uint i = gl_LocalInvocationIndex; i < c * 256u; i += 256u) {
        uint n = local_hist[i];
        if (n != 0u) {
            atomicAdd(hist[i], n);
        }
    }
}
