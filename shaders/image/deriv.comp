#version 460
// Derivatives (course I.2.1.4 contours): Sobel 3x3 (mode 0; pc.p[0] output 0 dx, 1 dy,
// 2 magnitude, 3 direction; pc.p[1] norm 0 L1, 1 L2) and the Laplacian (mode 1; pc.p[2] 4 or 8
// neighbours), on 8-bit samples in integers or on f32 samples in f32, written as 8-bit
// saturate(|v|) or f32. pc.p[3] is the constant border sample. Each invocation writes 4
// consecutive samples. CPU twin: imsynth_kernel::image::contour::{sobel_i32, sobel_f32,
// sobel_u8_value, sobel_f32_value, laplacian_i32, laplacian_f32, isqrt_round, direction_deg}.
#include "image.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) writeonly buffer Dst { uint dst[]; };

float sample_at(int x, int y, uint ch, uint c) {
    int xx = border_index(x, int(pc.width), pc.border);
    int yy = border_index(y, int(pc.height), pc.border);
    if (xx < 0 || yy < 0) {
        return uintBitsToFloat(pc.p[3]);
    }
    uint base = uint(yy) * row_words(pc.src_format, c);
    uint s = uint(xx) * c + ch;
    return pc.src_format == FORMAT_U8 ? float(BYTE_AT(src, base, s)) : uintBitsToFloat(src[base + s]);
}

// contour::isqrt_round
uint isqrt_round(uint s) {
    uint r = uint(round(sqrt(float(s))));
    uint four = 4u * s;
    while (r > 0u && four < (2u * r - 1u) * (2u * r - 1u)) {
        r -= 1u;
    }
    while (four >= (2u * r + 1u) * (2u * r + 1u)) {
        r += 1u;
    }
    return r;
}

// contour::direction_deg
float direction_deg(float dx, float dy) {
    // On the axes the angle is exact (GLSL leaves atan(0, 0) undefined and may lose the sign
    // of a zero).
    if (dy == 0.0) {
        return dx < 0.0 ? 180.0 : 0.0;
    }
    if (dx == 0.0) {
        return dy > 0.0 ? 90.0 : 270.0;
    }
    precise float a = degrees(atan(dy, dx));
    return a < 0.0 ? a + 360.0 : a;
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
    bool ints = pc.src_format == FORMAT_U8;
    uint out_vals[4];
    for (uint j = 0u; j < 4u; ++j) {
        uint s = s0 + j;
        int x = int(s / c);
        uint ch = s % c;
        if (x >= int(pc.width)) {
            out_vals[j] = 0u;
            continue;
        }
        float n[3][3];
        for (int dy = 0; dy < 3; ++dy) {
            for (int dx = 0; dx < 3; ++dx) {
                n[dy][dx] = sample_at(x + dx - 1, row + dy - 1, ch, c);
            }
        }
        uint o;
        if (ints) {
            int p00 = int(n[0][0]), p01 = int(n[0][1]), p02 = int(n[0][2]);
            int p10 = int(n[1][0]), p11 = int(n[1][1]), p12 = int(n[1][2]);
            int p20 = int(n[2][0]), p21 = int(n[2][1]), p22 = int(n[2][2]);
            if (pc.mode == 0u) {
                int ddx = (p02 - p00) + 2 * (p12 - p10) + (p22 - p20);
                int ddy = (p20 - p00) + 2 * (p21 - p01) + (p22 - p02);
                if (pc.dst_format == FORMAT_U8) {
                    o = pc.p[0] == 0u ? saturate_u8_int(abs(ddx))
                      : pc.p[0] == 1u ? saturate_u8_int(abs(ddy))
                      : pc.p[1] == 0u ? saturate_u8_int(abs(ddx) + abs(ddy))
                      : min(isqrt_round(uint(ddx * ddx + ddy * ddy)), 255u);
                } else {
                    precise float fx = float(ddx);
                    precise float fy = float(ddy);
                    precise float f = pc.p[0] == 0u ? fx
                        : pc.p[0] == 1u ? fy
                        : pc.p[0] == 3u ? direction_deg(fx, fy)
                        : pc.p[1] == 0u ? abs(fx) + abs(fy)
                        : sqrt(fx * fx + fy * fy);
                    o = floatBitsToUint(f);
                }
            } else {
                int cross = p01 + p10 + p12 + p21;
                int lap = pc.p[2] == 4u ? cross - 4 * p11 : cross + p00 + p02 + p20 + p22 - 8 * p11;
                o = pc.dst_format == FORMAT_U8 ? saturate_u8_int(abs(lap)) : floatBitsToUint(float(lap));
            }
        } else {
            precise float f;
            if (pc.mode == 0u) {
                precise float fx = (n[0][2] - n[0][0]) + 2.0 * (n[1][2] - n[1][0]) + (n[2][2] - n[2][0]);
                precise float fy = (n[2][0] - n[0][0]) + 2.0 * (n[2][1] - n[0][1]) + (n[2][2] - n[0][2]);
                f = pc.p[0] == 0u ? fx
                  : pc.p[0] == 1u ? fy
                  : pc.p[0] == 3u ? direction_deg(fx, fy)
                  : pc.p[1] == 0u ? abs(fx) + abs(fy)
                  : sqrt(fx * fx + fy * fy);
            } else {
                precise float cross = n[0][1] + n[1][0] + n[1][2] + n[2][1];
                f = pc.p[2] == 4u ? cross - 4.0 * n[1][1]
                  : cross + n[0][0] + n[0][2] + n[2][0] + n[2][2] - 8.0 * n[1][1];
            }
            o = floatBitsToUint(f);
        }
        out_vals[j] = o;
    }
    if (pc.dst_format == FORMAT_U8) {
        dst[uint(row) * per_row + s0 / 4u] =
            out_vals[0] | (out_vals[1] << 8) | (out_vals[2] << 16) | (out_vals[3] << 24);
    } else {
        uint out_base = uint(row) * pc.pitch * c + s0;
        for (uint j = 0u; j < 4u; ++j) {
            dst[out_base + j] = out_vals[j];
        }
    }
}
