#version 460
// Canny's detector (course I.2.1.4) around the union-find of uf.comp, 1-channel 8-bit
// (bit-equal to OpenCV) or f32 input: mode 0 gradient (Sobel with replicated borders, the
// magnitude |dx| + |dy| or dx^2 + dy^2 as u32 for 8-bit input or f32 bits, and the
// suppression sector), mode 1 suppression (class 0 none, 1 weak, 2 strong against the
// thresholds pc.p[0], pc.p[1]: integers or f32 bits; magnitudes outside the image are 0),
// then uf.comp labels the weak and strong pixels 8-connected, mode 2 marks the roots of
// components holding a strong pixel, mode 3 writes 255 on pixels of marked components
// (hysteresis to convergence in a fixed number of dispatches). One invocation per pixel,
// except mode 3 (4 pixels, one 8-bit word). CPU twin: imsynth_kernel::image::contour::{sobel_i32,
// sobel_f32, canny_magnitude_i32, canny_magnitude_f32, canny_sector_i32, canny_sector_f32,
// canny_class, sector_offsets, hysteresis}.
#include "image.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) buffer Mag { uint mag[]; };
layout(std430, binding = 2) buffer Sector { uint sector[]; };
layout(std430, binding = 3) buffer Class { uint cls[]; };
layout(std430, binding = 4) readonly buffer Labels { uint L[]; };
layout(std430, binding = 5) buffer Flags { uint flags[]; };
layout(std430, binding = 6) writeonly buffer Dst { uint dst[]; };

#define NONE 0xFFFFFFFFu

float sample_at(int x, int y) {
    uint xx = uint(clamp(x, 0, int(pc.width) - 1));
    uint yy = uint(clamp(y, 0, int(pc.height) - 1));
    if (pc.src_format == FORMAT_U8) {
        return float(BYTE_AT(src, yy * (pc.pitch / 4u), xx));
    }
    return uintBitsToFloat(src[yy * pc.pitch + xx]);
}

void gradient(uint p) {
    int x = int(p % pc.width);
    int y = int(p / pc.width);
    float n[3][3];
    for (int dy = 0; dy < 3; ++dy) {
        for (int dx = 0; dx < 3; ++dx) {
            n[dy][dx] = sample_at(x + dx - 1, y + dy - 1);
        }
    }
    bool l2 = pc.p[2] == 1u;
    if (pc.src_format == FORMAT_U8) {
        int ddx = (int(n[0][2]) - int(n[0][0])) + 2 * (int(n[1][2]) - int(n[1][0]))
            + (int(n[2][2]) - int(n[2][0]));
        int ddy = (int(n[2][0]) - int(n[0][0])) + 2 * (int(n[2][1]) - int(n[0][1]))
            + (int(n[2][2]) - int(n[0][2]));
        mag[p] = uint(l2 ? ddx * ddx + ddy * ddy : abs(ddx) + abs(ddy));
        int ax = abs(ddx);
        int ay = abs(ddy) << 15;
        int tg22x = ax * 13573;
        sector[p] = ay < tg22x ? 0u : (ay > tg22x + (ax << 16) ? 1u : ((ddx ^ ddy) < 0 ? 3u : 2u));
    } else {
        precise float fx = (n[0][2] - n[0][0]) + 2.0 * (n[1][2] - n[1][0]) + (n[2][2] - n[2][0]);
        precise float fy = (n[2][0] - n[0][0]) + 2.0 * (n[2][1] - n[0][1]) + (n[2][2] - n[0][2]);
        precise float m = l2 ? fx * fx + fy * fy : abs(fx) + abs(fy);
        mag[p] = floatBitsToUint(m);
        float ax = abs(fx);
        float ay = abs(fy);
        precise float tg22x = ax * (13573.0 / 32768.0);
        precise float tg67x = ax * (2.0 + 13573.0 / 32768.0);
        bool diag_neg = (fx < 0.0) != (fy < 0.0) && fx != 0.0 && fy != 0.0;
        sector[p] = ay < tg22x ? 0u : (ay > tg67x ? 1u : (diag_neg ? 3u : 2u));
    }
}

// The magnitude at (x, y) as f32 (integers below 2^24 are exact), 0 outside.
float mag_at(int x, int y) {
    if (x < 0 || y < 0 || x >= int(pc.width) || y >= int(pc.height)) {
        return 0.0;
    }
    uint m = mag[uint(y) * pc.width + uint(x)];
    return pc.src_format == FORMAT_U8 ? float(m) : uintBitsToFloat(m);
}

void suppression(uint p) {
    int x = int(p % pc.width);
    int y = int(p / pc.width);
    uint s = sector[p];
    ivec2 before = s == 0u ? ivec2(-1, 0) : s == 1u ? ivec2(0, -1) : s == 2u ? ivec2(-1, -1) : ivec2(1, -1);
    float m = mag_at(x, y);
    float b = mag_at(x + before.x, y + before.y);
    float a = mag_at(x - before.x, y - before.y);
    bool ints = pc.src_format == FORMAT_U8;
    float low = ints ? float(int(pc.p[0])) : uintBitsToFloat(pc.p[0]);
    float high = ints ? float(int(pc.p[1])) : uintBitsToFloat(pc.p[1]);
    uint c = 0u;
    if (m > low) {
        bool keep = s < 2u ? (m > b && m >= a) : (m > b && m > a);
        c = keep ? (m > high ? 2u : 1u) : 0u;
    }
    cls[p] = c;
}

void main() {
    load_push();
    uint i = job_index();
    uint n = pc.width * pc.height;
    if (pc.mode == 3u) {
        uint groups = pc.pitch / 4u;
        if (i >= groups * pc.height) {
            return;
        }
        uint y = i / groups;
        uint x0 = (i % groups) * 4u;
        uint word = 0u;
        for (uint j = 0u; j < 4u; ++j) {
            uint x = x0 + j;
            if (x < pc.width) {
                uint root = L[y * pc.width + x];
                if (root != NONE && flags[root] != 0u) {
                    word |= 255u << (8u * j);
                }
            }
        }
        dst[i] = word;
        return;
    }
    if (i >= n) {
        return;
    }
    if (pc.mode == 0u) {
        gradient(i);
    } else if (pc.mode == 1u) {
        suppression(i);
    } else if (cls[i] == 2u) {
        flags[L[i]] = 1u;
    }
}
