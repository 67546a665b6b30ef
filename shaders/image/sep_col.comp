#version 460
// Column pass of a separable filter: V[y][s] = sum_k taps[k] H[y + k - r][s] with the border
// rule on the row (rows outside read pc.p[0], the row pass of a constant row), then: mode 0
// 8-bit Gaussian (V + 2^15) >> 16; mode 1 8-bit box (V + (area - 1)/2) / area with area =
// pc.p[1]; mode 2 f32 sum; mode 3 f32 sum rounded to 8 bits (adaptive Gaussian mean); mode 4
// f32 sum times pc.p[1] (f32 box). Modes 0-1 read u16 pairs, 2-4 f32. Each invocation writes 4
// consecutive samples. CPU twin: imsynth_kernel::image::filter::{separable_u8_int,
// sep_filter_f32, box_f32}, segment::adaptive_mean.
#include "image.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) readonly buffer Taps { uint taps[]; };
layout(std430, binding = 2) writeonly buffer Dst { uint dst[]; };

void main() {
    load_push();
    uint c = pc.channels;
    uint per_row = pc.pitch * c / 4u;
    uint g = job_index();
    if (g >= per_row * pc.height) {
        return;
    }
    uint row = g / per_row;
    uint s0 = (g % per_row) * 4u;
    int r = int(pc.ksize / 2u);
    int h = int(pc.height);
    bool ints = pc.mode <= 1u;
    uint out_vals[4];
    for (uint j = 0u; j < 4u; ++j) {
        uint s = s0 + j;
        uint acc = 0u;
        precise float facc = 0.0;
        if (s / c < pc.width) {
            for (int k = 0; k < int(pc.ksize); ++k) {
                int yy = border_index(int(row) + k - r, h, pc.border);
                if (ints) {
                    uint val;
                    if (yy < 0) {
                        val = pc.p[0];
                    } else {
                        uint word = src[uint(yy) * (pc.pitch * c / 2u) + s / 2u];
                        val = (s & 1u) == 0u ? word & 0xFFFFu : word >> 16;
                    }
                    acc += taps[k] * val;
                } else {
                    float val = yy < 0 ? uintBitsToFloat(pc.p[0])
                                       : uintBitsToFloat(src[uint(yy) * pc.pitch * c + s]);
                    facc += uintBitsToFloat(taps[k]) * val;
                }
            }
        }
        uint o;
        if (pc.mode == 0u) {
            o = min((acc + 32768u) >> 16, 255u);
        } else if (pc.mode == 1u) {
            o = (acc + (pc.p[1] - 1u) / 2u) / pc.p[1];
        } else if (pc.mode == 2u) {
            o = floatBitsToUint(facc);
        } else if (pc.mode == 3u) {
            o = saturate_u8(facc);
        } else {
            precise float scaled = facc * uintBitsToFloat(pc.p[1]);
            o = floatBitsToUint(scaled);
        }
        out_vals[j] = s / c < pc.width ? o : 0u;
    }
    if (pc.dst_format == FORMAT_U8) {
        dst[row * (pc.pitch * c / 4u) + s0 / 4u] =
            out_vals[0] | (out_vals[1] << 8) | (out_vals[2] << 16) | (out_vals[3] << 24);
    } else {
        uint out_base = row * pc.pitch * c + s0;
        for (uint j = 0u; j < 4u; ++j) {
            dst[out_base + j] = out_vals[j];
        }
    }
}
