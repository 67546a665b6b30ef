#version 460
// One invocation turns reduced data into the parameters of a later pass (course I.2.1.5-6):
// mode 0 the equalisation tables of pc.channels histograms (histogram::equalize_lut), mode 1
// Otsu's threshold of histogram 0 (segment::otsu_from_histogram, in OpenCV's f64 order with
// softdouble.glsl), mode 2 the normalisation coefficients from min-max keys
// (histogram::normalize_coefficients, f64 then rounded to f32), mode 3 the exclusive prefix
// sums of pc.count chunk counts with the total after them (label numbering). Results go to
// out[pc.p[0] ...].
#include "image.glsl"
#include "softdouble.glsl"

layout(local_size_x = 1) in;

layout(std430, binding = 0) readonly buffer In { uint data[]; };
layout(std430, binding = 1) buffer Out { uint out_words[]; };

void equalize() {
    for (uint ch = 0u; ch < pc.channels; ++ch) {
        uint base = ch * 256u;
        uint dst = pc.p[0] + ch * 256u;
        uint total = 0u;
        uint first = 256u;
        for (uint j = 0u; j < 256u; ++j) {
            total += data[base + j];
            if (first == 256u && data[base + j] != 0u) {
                first = j;
            }
        }
        for (uint j = 0u; j < 256u; ++j) {
            out_words[dst + j] = 0u;
        }
        if (first == 256u) {
            continue;
        }
        if (data[base + first] == total) {
            for (uint j = 0u; j < 256u; ++j) {
                out_words[dst + j] = first;
            }
            continue;
        }
        precise float scale = 255.0 / float(total - data[base + first]);
        uint sum = 0u;
        for (uint j = first + 1u; j < 256u; ++j) {
            sum += data[base + j];
            precise float v = float(sum) * scale;
            out_words[dst + j] = saturate_u8(v);
        }
    }
}

void otsu() {
    uint64_t total = 0ul;
    uint64_t weighted = 0ul;
    for (uint i = 0u; i < 256u; ++i) {
        total += uint64_t(data[i]);
        weighted += uint64_t(i) * uint64_t(data[i]);
    }
    if (total == 0ul) {
        out_words[pc.p[0]] = 0u;
        return;
    }
    // Sums of integers below 2^53 are exact in f64, as OpenCV's running sum is.
    uint64_t scale = d_div(d_from_u32(1u), d_from_u32(uint(total)));
    uint64_t mu = d_mul(d_from_u53(weighted), scale);
    uint64_t mu1 = 0ul, q1 = 0ul;
    uint64_t max_sigma = 0ul;
    uint max_val = 0u;
    uint64_t eps = d_from_f32(1.1920928955078125e-7);
    uint64_t one = d_from_u32(1u);
    uint64_t one_minus_eps = d_sub(one, eps);
    for (uint i = 0u; i < 256u; ++i) {
        uint64_t fi = d_from_u32(i);
        uint64_t p_i = d_mul(d_from_u32(data[i]), scale);
        mu1 = d_mul(mu1, q1);
        q1 = d_add(q1, p_i);
        uint64_t q2 = d_sub(one, q1);
        uint64_t qmin = d_lt(q2, q1) ? q2 : q1;
        uint64_t qmax = d_lt(q1, q2) ? q2 : q1;
        if (d_lt(qmin, eps) || d_lt(one_minus_eps, qmax)) {
            continue;
        }
        mu1 = d_div(d_add(mu1, d_mul(fi, p_i)), q1);
        uint64_t mu2 = d_div(d_sub(mu, d_mul(q1, mu1)), q2);
        uint64_t dm = d_sub(mu1, mu2);
        uint64_t sigma = d_mul(d_mul(d_mul(q1, q2), dm), dm);
        if (d_lt(max_sigma, sigma)) {
            max_sigma = sigma;
            max_val = i;
        }
    }
    out_words[pc.p[0]] = max_val;
}

// The sample value of a min-max key (see minmax.comp), as f64.
uint64_t key_value(uint k) {
    if (pc.src_format == FORMAT_U8) {
        return d_from_u32(k);
    }
    uint b = (k & 0x80000000u) != 0u ? k & 0x7FFFFFFFu : ~k;
    return d_from_f32(uintBitsToFloat(b));
}

void normalize_coefficients() {
    uint kmin = data[0];
    uint kmax = ~data[1];
    uint64_t lo = 0ul, hi = 0ul;
    if (kmin != 0xFFFFFFFFu) {
        lo = key_value(kmin);
        hi = key_value(kmax);
    }
    uint64_t alpha = (uint64_t(pc.p[2]) << 32) | uint64_t(pc.p[1]);
    uint64_t beta = (uint64_t(pc.p[4]) << 32) | uint64_t(pc.p[3]);
    uint64_t range = d_sub(hi, lo);
    // DBL_EPSILON = 2^-52.
    uint64_t dbl_eps = 0x3CB0000000000000ul;
    uint64_t inv = d_lt(dbl_eps, range) ? d_div(d_from_u32(1u), range) : 0ul;
    uint64_t scale = d_mul(d_sub(beta, alpha), inv);
    uint64_t shift = d_sub(alpha, d_mul(lo, scale));
    out_words[pc.p[0]] = floatBitsToUint(d_to_f32(scale));
    out_words[pc.p[0] + 1u] = floatBitsToUint(d_to_f32(shift));
}

void prefix_sums() {
    uint sum = 0u;
    for (uint i = 0u; i < pc.count; ++i) {
        uint n = data[i];
        out_words[pc.p[0] + i] = sum;
        sum += n;
    }
    out_words[pc.p[0] + pc.count] = sum;
}

void main() {
    load_push();
    if (pc.mode == 0u) {
        equalize();
    } else if (pc.mode == 1u) {
        otsu();
    } else if (pc.mode == 2u) {
        normalize_coefficients();
    } else {
        prefix_sums();
    }
}
