#version 460
// Erosion (mode 0, minimum) and dilation (mode 1, maximum) over a structuring element (course
// I.2.2 analysis: cleaning masks before labelling), pixels outside the image ignored (OpenCV's
// default morphology border), per channel, on 8-bit or f32 samples. The element: eh = pc.p[0]
// rows, ew = pc.p[1] columns centred on the pixel, row i spanning the columns
// spans[i] & 0xFFFF ..= spans[i] >> 16 (0xFFFFFFFF: empty). A rectangle runs as a row element
// then a column element. Each invocation writes 4 consecutive samples. CPU twin:
// imsynth_kernel::image::morphology::extremum.
#include "image.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) readonly buffer Spans { uint spans[]; };
layout(std430, binding = 2) writeonly buffer Dst { uint dst[]; };

float sample_at(uint x, uint y, uint ch, uint c) {
    uint base = y * row_words(pc.src_format, c);
    uint s = x * c + ch;
    return pc.src_format == FORMAT_U8 ? float(BYTE_AT(src, base, s)) : uintBitsToFloat(src[base + s]);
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
    int eh = int(pc.p[0]);
    int ew = int(pc.p[1]);
    int ry = eh / 2;
    int rx = ew / 2;
    bool erode = pc.mode == 0u;
    uint out_vals[4];
    for (uint j = 0u; j < 4u; ++j) {
        uint s = s0 + j;
        int x = int(s / c);
        uint ch = s % c;
        if (x >= int(pc.width)) {
            out_vals[j] = 0u;
            continue;
        }
        float best = sample_at(uint(x), uint(row), ch, c);
        for (int i = 0; i < eh; ++i) {
            int yy = row + i - ry;
            uint span = spans[i];
            if (yy < 0 || yy >= int(pc.height) || span == 0xFFFFFFFFu) {
                continue;
            }
            int first = int(span & 0xFFFFu);
            int last = int(span >> 16);
            for (int col = first; col <= last; ++col) {
                int xx = x + col - rx;
                if (xx < 0 || xx >= int(pc.width)) {
                    continue;
                }
                float v = sample_at(uint(xx), uint(yy), ch, c);
                best = erode ? min(best, v) : max(best, v);
            }
        }
        out_vals[j] = pc.src_format == FORMAT_U8 ? uint(best) : floatBitsToUint(best);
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
