#version 460
// Smallest and largest sample of an image over all channels (min-max normalisation, course
// I.2.1.6), non-finite f32 samples left out, with integer atomics on order-preserving keys:
// out[0] = min key, out[1] = ~max key, both by atomicMin into words filled with ones. Keys:
// 8-bit values as they are; f32 bits b as b | 2^31 for b >= 0 and ~b for negatives. CPU twin:
// imsynth_kernel::image::histogram::finite_range (and the 8-bit fold of normalize_u8).
#include "image.glsl"

layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) buffer Out { uint minmax[]; };

shared uint local_min;
shared uint local_max;

uint key(float f) {
    uint b = floatBitsToUint(f);
    return (b & 0x80000000u) != 0u ? ~b : b | 0x80000000u;
}

void main() {
    load_push();
    if (gl_LocalInvocationIndex == 0u) {
        local_min = 0xFFFFFFFFu;
        local_max = 0xFFFFFFFFu;
    }
    barrier();
    uint c = pc.channels;
    uint g = job_index();
    uint lo = 0xFFFFFFFFu;
    uint hi = 0xFFFFFFFFu;
    if (pc.src_format == FORMAT_U8) {
        uint words = row_words(FORMAT_U8, c);
        if (g < words * pc.height) {
            uint w = g % words;
            uint word = src[g];
            for (uint j = 0u; j < 4u; ++j) {
                if ((4u * w + j) / c < pc.width) {
                    uint v = (word >> (8u * j)) & 255u;
                    lo = min(lo, v);
                    hi = min(hi, ~v);
                }
            }
        }
    } else {
        uint per_row = pc.pitch * c;
        if (g < per_row * pc.height) {
            float f = uintBitsToFloat(src[g]);
            if ((g % per_row) / c < pc.width && !isnan(f) && !isinf(f)) {
                lo = key(f);
                hi = ~key(f);
            }
        }
    }
    if (lo != 0xFFFFFFFFu) {
        atomicMin(local_min, lo);
    }
    if (hi != 0xFFFFFFFFu) {
        atomicMin(local_max, hi);
    }
    barrier();
    if (gl_LocalInvocationIndex == 0u) {
        if (local_min != 0xFFFFFFFFu) {
            atomicMin(minmax[0], local_min);
        }
        if (local_max != 0xFFFFFFFFu) {
            atomicMin(minmax[1], local_max);
        }
    }
}
