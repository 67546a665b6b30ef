#version 460
// Row pass of a separable filter (course I.2.1 smoothing; OpenCV's sepFilter2D row filter):
// H[y][s] = sum_k taps[k] src[y][s + (k - r) c] with the border rule on the pixel index. Each
// invocation writes 4 consecutive samples of a row. Modes: 0 integer taps on 8-bit samples,
// sums packed as u16 pairs (fixed-point Gaussian, box sums); 1 f32 taps on 8-bit samples
// (adaptive Gaussian mean); 2 f32 taps on f32 samples, f32 sums. pc.p[0] is the constant
// border sample (8-bit value or f32 bits). CPU twin:
// imsynth_kernel::image::filter::{separable_u8_int, sep_filter_f32} (taps summed in order).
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
    int w = int(pc.width);
    uint base = row * row_words(pc.src_format, c);
    uint isum[4];
    float fsum[4];
    for (uint j = 0u; j < 4u; ++j) {
        uint s = s0 + j;
        int x = int(s / c);
        uint ch = s % c;
        uint acc = 0u;
        precise float facc = 0.0;
        if (x < w) {
            for (int k = 0; k < int(pc.ksize); ++k) {
                int xx = border_index(x + k - r, w, pc.border);
                if (pc.mode == 0u) {
                    uint val = xx < 0 ? pc.p[0] : BYTE_AT(src, base, uint(xx) * c + ch);
                    acc += taps[k] * val;
                } else {
                    float val;
                    if (xx < 0) {
                        val = uintBitsToFloat(pc.p[0]);
                    } else if (pc.mode == 1u) {
                        val = float(BYTE_AT(src, base, uint(xx) * c + ch));
                    } else {
                        val = uintBitsToFloat(src[base + uint(xx) * c + ch]);
                    }
                    facc += uintBitsToFloat(taps[k]) * val;
                }
            }
        }
        isum[j] = acc;
        fsum[j] = facc;
    }
    if (pc.mode == 0u) {
        uint out_base = row * (pc.pitch * c / 2u) + s0 / 2u;
        dst[out_base] = isum[0] | (isum[1] << 16);
        dst[out_base + 1u] = isum[2] | (isum[3] << 16);
    } else {
        uint out_base = row * pc.pitch * c + s0;
        for (uint j = 0u; j < 4u; ++j) {
            dst[out_base + j] = floatBitsToUint(fsum[j]);
        }
    }
}
