#version 460
// Pointwise image operations (course I.2.1.1 colour spaces, I.2.1.2-3 arithmetic and logic,
// I.2.1.5 thresholds, I.2.1.6 histogram mappings, noise): an interpreter of a short
// instruction list (pc.count instructions from word pc.p[0] of the program) run on each group
// of 4 pixels, so consecutive pointwise ops of a chain run
// in one pass and keep nothing in memory between them. Instructions are 16 words (opcode,
// then the arguments listed at each case); see imsynth_kernel::image::gpu::opcode. CPU twins:
// the per-pixel functions of imsynth_kernel::image::{colour, arith, segment, histogram,
// noise}, same formulas, same order of f32 operations (precise: nothing is contracted except
// the explicit fma() that OpenCV's x86-64 code fuses too).
#include "image.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Src { uint src[]; };
layout(std430, binding = 1) writeonly buffer Dst { uint dst[]; };
layout(std430, binding = 2) readonly buffer Operand { uint operand[]; };
layout(std430, binding = 3) readonly buffer Program { uint prog[]; };
layout(std430, binding = 4) readonly buffer Values { uint values[]; };
layout(std430, binding = 5) readonly buffer Gauss { float gauss_table[]; };

// The pixels being worked on. Not `precise` itself (glslang 11 then emits SPIR-V the optimiser
// rejects); every expression stored into it is computed in a `precise` local instead.
vec4 v[4];
uint nc;
bool u8;
uint row;
uint x0;

// Loads 4 pixels of `c` channels at group `g` of row `r` from binding 0 (`which` 0) or 2.
void load(uint which, uint format, uint c, out vec4 px[4]) {
    uint gx = x0 / 4u;
    for (uint i = 0u; i < 4u; ++i) {
        px[i] = vec4(0.0);
    }
    if (format == FORMAT_U8) {
        uint base = row * row_words(FORMAT_U8, c) + gx * c;
        for (uint b = 0u; b < 4u * c; ++b) {
            uint word = which == 0u ? src[base + (b >> 2)] : operand[base + (b >> 2)];
            px[b / c][b % c] = float((word >> (8u * (b & 3u))) & 255u);
        }
    } else {
        uint base = (row * pc.pitch + x0) * c;
        for (uint b = 0u; b < 4u * c; ++b) {
            uint word = which == 0u ? src[base + b] : operand[base + b];
            px[b / c][b % c] = uintBitsToFloat(word);
        }
    }
}

void store(uint format, uint c) {
    uint gx = x0 / 4u;
    if (format == FORMAT_U8) {
        uint base = row * row_words(FORMAT_U8, c) + gx * c;
        for (uint k = 0u; k < c; ++k) {
            uint word = 0u;
            for (uint j = 0u; j < 4u; ++j) {
                uint b = 4u * k + j;
                word |= uint(v[b / c][b % c]) << (8u * j);
            }
            dst[base + k] = word;
        }
    } else {
        uint base = (row * pc.pitch + x0) * c;
        for (uint b = 0u; b < 4u * c; ++b) {
            dst[base + b] = floatBitsToUint(v[b / c][b % c]);
        }
    }
}

// colour::div_round_even
int div_round_even(int n, int d) {
    int q = n / d;
    int r = n - q * d;
    return (2 * r > d || (2 * r == d && (q & 1) == 1)) ? q + 1 : q;
}

// colour::hsv_u8_px
vec3 hsv_u8(vec3 p) {
    int r = int(p.x), g = int(p.y), b = int(p.z);
    int vmax = max(max(r, g), b);
    int vmin = min(min(r, g), b);
    int diff = vmax - vmin;
    int sdiv = vmax == 0 ? 0 : div_round_even(255 << 12, vmax);
    int hdiv = diff == 0 ? 0 : div_round_even(180 << 12, 6 * diff);
    int s = (diff * sdiv + (1 << 11)) >> 12;
    int h = vmax == r ? g - b : (vmax == g ? b - r + 2 * diff : r - g + 4 * diff);
    h = (h * hdiv + (1 << 11)) >> 12;
    if (h < 0) {
        h += 180;
    }
    return vec3(float(saturate_u8_int(h)), float(s), float(vmax));
}

// colour::hsv_f32_px
vec3 hsv_f32(vec3 p) {
    precise float r = p.x, g = p.y, b = p.z;
    precise float vmax = r;
    precise float vmin = r;
    if (vmax < g) vmax = g;
    if (vmax < b) vmax = b;
    if (vmin > g) vmin = g;
    if (vmin > b) vmin = b;
    precise float diff = vmax - vmin;
    const float eps = uintBitsToFloat(0x34000000u);
    precise float s = diff / (abs(vmax) + eps);
    precise float k = 60.0 / (diff + eps);
    precise float h;
    if (vmax == r) {
        h = (g - b) * k;
    } else if (vmax == g) {
        h = (b - r) * k + 120.0;
    } else {
        h = (r - g) * k + 240.0;
    }
    if (h < 0.0) {
        h += 360.0;
    }
    return vec3(h, s, vmax);
}

// colour::rgb_from_hsv_unit
vec3 rgb_from_hsv_unit(float hin, float s, float vv, float hscale) {
    precise float h = hin * hscale;
    precise float pre = trunc(h);
    h = h - pre;
    precise float tab0 = vv;
    precise float tab1 = vv * (1.0 - s);
    precise float tab2 = vv * fma(-s, h, 1.0);
    precise float tab3 = vv * fma(-s, 1.0 - h, 1.0);
    precise float sector = pre - trunc(pre * (1.0 / 6.0)) * 6.0;
    float b = sector < 2.0 ? tab1 : (sector == 2.0 ? tab3 : (sector <= 4.0 ? tab0 : tab2));
    float g = sector < 1.0 ? tab3 : (sector <= 2.0 ? tab0 : (sector == 3.0 ? tab2 : tab1));
    float r = sector < 1.0 ? tab0
        : (sector == 1.0 ? tab2 : (sector <= 3.0 ? tab1 : (sector == 4.0 ? tab3 : tab0)));
    return vec3(r, g, b);
}

// colour::yuv_u8_px
vec3 yuv_u8(vec3 p) {
    int r = int(p.x), g = int(p.y), b = int(p.z);
    int y = (r * 4899 + g * 9617 + b * 1868 + (1 << 13)) >> 14;
    int delta = 128 << 14;
    int u = ((b - y) * 8061 + delta + (1 << 13)) >> 14;
    int w = ((r - y) * 14369 + delta + (1 << 13)) >> 14;
    return vec3(float(saturate_u8_int(y)), float(saturate_u8_int(u)), float(saturate_u8_int(w)));
}

// colour::rgb_from_yuv_u8_px
vec3 rgb_from_yuv_u8(vec3 p) {
    int y = int(p.x), u = int(p.y) - 128, w = int(p.z) - 128;
    int b = y + ((u * 33292 + (1 << 13)) >> 14);
    int g = y + ((u * -6472 + w * -9519 + (1 << 13)) >> 14);
    int r = y + ((w * 18678 + (1 << 13)) >> 14);
    return vec3(float(saturate_u8_int(r)), float(saturate_u8_int(g)), float(saturate_u8_int(b)));
}

// colour::yuv_f32_px
vec3 yuv_f32(vec3 p) {
    precise float y = p.x * 0.299 + p.y * 0.587 + p.z * 0.114;
    precise float u = (p.z - y) * 0.492 + 0.5;
    precise float w = (p.x - y) * 0.877 + 0.5;
    return vec3(y, u, w);
}

// colour::rgb_from_yuv_f32_px
vec3 rgb_from_yuv_f32(vec3 p) {
    precise float u = p.y - 0.5;
    precise float w = p.z - 0.5;
    precise float b = p.x + u * 2.032;
    precise float g = p.x + u * -0.395 + w * -0.581;
    precise float r = p.x + w * 1.140;
    return vec3(r, g, b);
}

// arith::ArithU8::apply and arith::arith_f32 (kind 0 add, 1 sub, 2 mul, 3 div).
float arith(uint kind, bool scalar, float a, float b, float scale, vec3 w) {
    precise float r;
    if (kind == 0u) {
        r = scalar ? a + b : fma(a, w.x, fma(b, w.y, w.z));
    } else if (kind == 1u) {
        r = a - b;
    } else if (kind == 2u) {
        r = scale * a * b;
    } else {
        r = b == 0.0 ? 0.0 : a * scale / b;
    }
    return r;
}

// noise::lowbias32
uint lowbias32(uint x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

void main() {
    load_push();
    uint g = job_index();
    uint groups = pc.pitch / 4u;
    if (g >= groups * pc.height) {
        return;
    }
    row = g / groups;
    x0 = (g % groups) * 4u;
    nc = pc.channels;
    u8 = pc.src_format == FORMAT_U8;
    load(0u, pc.src_format, nc, v);
    for (uint k = 0u; k < pc.count; ++k) {
        uint base = pc.p[0] + k * 16u;
        uint op = prog[base];
        uint a1 = prog[base + 1u];
        uint a2 = prog[base + 2u];
        uint a3 = prog[base + 3u];
        if (op == 1u) {
            // GRAY: 3 or 4 channels to 1.
            for (uint i = 0u; i < 4u; ++i) {
                if (u8) {
                    uint y = (uint(v[i].x) * 9798u + uint(v[i].y) * 19235u + uint(v[i].z) * 3735u
                        + (1u << 14)) >> 15;
                    v[i].x = float(y);
                } else {
                    precise float y = v[i].x * 0.299 + v[i].y * 0.587 + v[i].z * 0.114;
                    v[i].x = y;
                }
            }
            nc = 1u;
        } else if (op == 2u) {
            // HSV.
            for (uint i = 0u; i < 4u; ++i) {
                v[i].xyz = u8 ? hsv_u8(v[i].xyz) : hsv_f32(v[i].xyz);
            }
            nc = 3u;
        } else if (op == 3u) {
            // YUV.
            for (uint i = 0u; i < 4u; ++i) {
                v[i].xyz = u8 ? yuv_u8(v[i].xyz) : yuv_f32(v[i].xyz);
            }
            nc = 3u;
        } else if (op == 4u) {
            // RGB_FROM_HSV.
            for (uint i = 0u; i < 4u; ++i) {
                if (u8) {
                    vec3 rgb = rgb_from_hsv_unit(v[i].x, v[i].y * (1.0 / 255.0),
                        v[i].z * (1.0 / 255.0), 6.0 / 180.0);
                    v[i].xyz = clamp(trunc(rgb * 255.0), 0.0, 255.0);
                } else {
                    v[i].xyz = rgb_from_hsv_unit(v[i].x, v[i].y, v[i].z, 6.0 / 360.0);
                }
            }
            nc = 3u;
        } else if (op == 5u) {
            // RGB_FROM_YUV.
            for (uint i = 0u; i < 4u; ++i) {
                v[i].xyz = u8 ? rgb_from_yuv_u8(v[i].xyz) : rgb_from_yuv_f32(v[i].xyz);
            }
            nc = 3u;
        } else if (op == 6u) {
            // RGB_FROM_GRAY.
            for (uint i = 0u; i < 4u; ++i) {
                v[i] = vec4(v[i].x, v[i].x, v[i].x, 0.0);
            }
            nc = 3u;
        } else if (op == 7u || op == 8u || op == 15u) {
            // ARITH: a1 kind, a2 operand (0 scalar, 1 image), a3 scalar (f32 bits; add and sub
            // scalars already rounded for 8-bit), [4] scale, [5..7] alpha, beta, gamma.
            // LOGIC: a1 kind (0 and, 1 or, 2 xor), a2 operand, a3 scalar (8-bit value or f32).
            // ADAPTIVE: a1 delta (int), a2 maxval, a3 invert; operand = the local mean.
            vec4 b[4];
            bool image = op == 15u || a2 == 1u;
            if (image) {
                load(2u, u8 ? FORMAT_U8 : FORMAT_F32, nc, b);
            }
            float scale = uintBitsToFloat(prog[base + 4u]);
            vec3 w = vec3(uintBitsToFloat(prog[base + 5u]), uintBitsToFloat(prog[base + 6u]),
                uintBitsToFloat(prog[base + 7u]));
            for (uint i = 0u; i < 4u; ++i) {
                for (uint ch = 0u; ch < nc; ++ch) {
                    float a = v[i][ch];
                    float bv = image ? b[i][ch] : (op == 8u && u8 ? float(a3) : uintBitsToFloat(a3));
                    float r;
                    if (op == 7u) {
                        r = arith(a1, !image, a, bv, scale, w);
                        r = u8 ? float(saturate_u8(r)) : r;
                    } else if (op == 8u) {
                        if (u8) {
                            uint x = uint(a), y = uint(bv);
                            r = float(a1 == 0u ? (x & y) : (a1 == 1u ? (x | y) : (x ^ y)));
                        } else {
                            bool x = a != 0.0, y = bv != 0.0;
                            bool t = a1 == 0u ? (x && y) : (a1 == 1u ? (x || y) : (x != y));
                            r = t ? 1.0 : 0.0;
                        }
                    } else {
                        int d = int(a) - int(bv);
                        int delta = int(a1);
                        bool on = a3 == 1u ? d <= -delta : d > -delta;
                        r = on ? float(a2) : 0.0;
                    }
                    v[i][ch] = r;
                }
            }
        } else if (op == 9u) {
            // NOT.
            for (uint i = 0u; i < 4u; ++i) {
                for (uint ch = 0u; ch < nc; ++ch) {
                    v[i][ch] = u8 ? 255.0 - v[i][ch] : (v[i][ch] == 0.0 ? 1.0 : 0.0);
                }
            }
        } else if (op == 10u) {
            // THRESHOLD: a1 kind (0 binary, 1 inverse, 2 trunc, 3 to-zero, 4 to-zero inverse),
            // a2 threshold (int for 8-bit, f32 bits), a3 maximum (8-bit value or f32 bits).
            for (uint i = 0u; i < 4u; ++i) {
                for (uint ch = 0u; ch < nc; ++ch) {
                    float a = v[i][ch];
                    bool above = u8 ? int(a) > int(a2) : a > uintBitsToFloat(a2);
                    float t = u8 ? float(clamp(int(a2), 0, 255)) : uintBitsToFloat(a2);
                    float m = u8 ? float(a3) : uintBitsToFloat(a3);
                    float r = a1 == 0u ? (above ? m : 0.0)
                        : a1 == 1u ? (above ? 0.0 : m)
                        : a1 == 2u ? (above ? t : a)
                        : a1 == 3u ? (above ? a : 0.0)
                        : (above ? 0.0 : a);
                    v[i][ch] = r;
                }
            }
        } else if (op == 11u) {
            // MULTI: a1 threshold count n, a2 offset in the values buffer of n thresholds (int
            // for 8-bit, f32 bits) then n + 1 levels. Output 8-bit.
            for (uint i = 0u; i < 4u; ++i) {
                for (uint ch = 0u; ch < nc; ++ch) {
                    float a = v[i][ch];
                    uint cls = 0u;
                    for (uint t = 0u; t < a1; ++t) {
                        uint tw = values[a2 + t];
                        cls += (u8 ? int(a) > int(tw) : a > uintBitsToFloat(tw)) ? 1u : 0u;
                    }
                    v[i][ch] = float(values[a2 + a1 + cls]);
                }
            }
            u8 = true;
        } else if (op == 12u) {
            // LUT: a1 offset of nc tables of 256 entries in the values buffer.
            for (uint i = 0u; i < 4u; ++i) {
                for (uint ch = 0u; ch < nc; ++ch) {
                    v[i][ch] = float(values[a1 + ch * 256u + uint(v[i][ch])]);
                }
            }
        } else if (op == 13u) {
            // OTSU: a1 offset of the threshold in the values buffer, a2 maximum, a3 invert.
            uint t = values[a1];
            for (uint i = 0u; i < 4u; ++i) {
                bool above = uint(v[i].x) > t;
                v[i].x = (above != (a3 == 1u)) ? float(a2) : 0.0;
            }
        } else if (op == 14u) {
            // NORMALIZE: a1 offset of (scale, shift) f32 in the values buffer, a2 8-bit output.
            float scale = uintBitsToFloat(values[a1]);
            float shift = uintBitsToFloat(values[a1 + 1u]);
            for (uint i = 0u; i < 4u; ++i) {
                for (uint ch = 0u; ch < nc; ++ch) {
                    precise float r = fma(v[i][ch], scale, shift);
                    v[i][ch] = a2 == 1u ? float(saturate_u8(r)) : r;
                }
            }
            u8 = a2 == 1u;
        } else if (op == 16u) {
            // NOISE_GAUSS: a1 key, a2 mean, a3 sigma (f32 bits).
            float mean = uintBitsToFloat(a2);
            float sigma = uintBitsToFloat(a3);
            for (uint i = 0u; i < 4u; ++i) {
                for (uint ch = 0u; ch < nc; ++ch) {
                    uint index = (row * pc.width + x0 + i) * nc + ch;
                    float z = gauss_table[lowbias32(index ^ a1) >> 16];
                    precise float n = mean + sigma * z;
                    precise float r = v[i][ch] + n;
                    v[i][ch] = u8 ? float(saturate_u8(r)) : r;
                }
            }
        } else if (op == 17u) {
            // NOISE_SP: a1 key, a2/a3 pepper threshold (low, high word), [4]/[5] salt threshold.
            uint64_t pepper = (uint64_t(a3) << 32) | uint64_t(a2);
            uint64_t salt = (uint64_t(prog[base + 5u]) << 32) | uint64_t(prog[base + 4u]);
            float high = u8 ? 255.0 : 1.0;
            for (uint i = 0u; i < 4u; ++i) {
                uint64_t u = uint64_t(lowbias32((row * pc.width + x0 + i) ^ a1));
                if (u < pepper) {
                    v[i] = vec4(0.0);
                } else if (u < salt) {
                    v[i] = vec4(high);
                }
            }
        }
    }
    store(pc.dst_format, pc.dst_channels);
}
