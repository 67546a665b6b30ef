#version 460
// Median filter (course I.2.1 denoising; OpenCV's medianBlur): the median of the 3x3 or 5x5
// window with replicated borders, per channel, on 8-bit or f32 samples. 3x3 by the 19
// compare-exchanges of Paeth's median-of-9 network, 5x5 by odd-even transposition sort of the
// 25 values. Each invocation writes 4 consecutive samples. CPU twin:
// imsynth_kernel::image::filter::median_generic (a sort; the same order statistic).
#include "image.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) writeonly buffer Dst { uint dst[]; };

float p[25];

void sort2(uint a, uint b) {
    float lo = min(p[a], p[b]);
    float hi = max(p[a], p[b]);
    p[a] = lo;
    p[b] = hi;
}

float median9() {
    sort2(1u, 2u); sort2(4u, 5u); sort2(7u, 8u);
    sort2(0u, 1u); sort2(3u, 4u); sort2(6u, 7u);
    sort2(1u, 2u); sort2(4u, 5u); sort2(7u, 8u);
    sort2(0u, 3u); sort2(5u, 8u); sort2(4u, 7u);
    sort2(3u, 6u); sort2(1u, 4u); sort2(2u, 5u);
    sort2(4u, 7u); sort2(4u, 2u); sort2(6u, 4u);
    sort2(4u, 2u);
    return p[4];
}

float median25() {
    for (uint round_ = 0u; round_ < 25u; ++round_) {
        for (uint i = round_ & 1u; i + 1u < 25u; i += 2u) {
            sort2(i, i + 1u);
        }
    }
    return p[12];
}

void main() {
    load_push();
    uint c = pc.channels;
    uint per_row = pc.pitch * c / 4u;
    uint g = job_index();
    if (g >= per_row * pc.height) {
        return;
    }
    int row = int(g / per_row);
    uint s0 = (g % per_row) * 4u;
    int k = int(pc.ksize);
    int r = k / 2;
    uint out_vals[4];
    for (uint j = 0u; j < 4u; ++j) {
        uint s = s0 + j;
        int x = int(s / c);
        uint ch = s % c;
        if (x >= int(pc.width)) {
            out_vals[j] = 0u;
            continue;
        }
        for (int dy = 0; dy < k; ++dy) {
            int yy = border_index(row + dy - r, int(pc.height), BORDER_REPLICATE);
            uint base = uint(yy) * row_words(pc.src_format, c);
            for (int dx = 0; dx < k; ++dx) {
                int xx = border_index(x + dx - r, int(pc.width), BORDER_REPLICATE);
                uint si = uint(xx) * c + ch;
                p[dy * k + dx] = pc.src_format == FORMAT_U8 ? float(BYTE_AT(src, base, si))
                                                            : uintBitsToFloat(src[base + si]);
            }
        }
        float m = k == 3 ? median9() : median25();
        out_vals[j] = pc.src_format == FORMAT_U8 ? uint(m) : floatBitsToUint(m);
    }
    if (pc.src_format == FORMAT_U8) {
        dst[uint(row) * per_row + s0 / 4u] =
            out_vals[0] | (out_vals[1] << 8) | (out_vals[2] << 16) | (out_vals[3] << 24);
    } else {
        uint out_base = uint(row) * pc.pitch * c + s0;
        for (uint j = 0u; j < 4u; ++j) {
            dst[out_base + j] = out_vals[j];
        }
    }
}
