// IEEE 754 binary64 arithmetic in 64-bit integers, for the few f64 computations of OpenCV that
// the image kernels reproduce bit for bit (Otsu's threshold, normalisation coefficients) on
// devices without shaderFloat64. Round to nearest, ties to even; finite normal values and
// zero (results below the normal range flush to zero, none occur in those uses; f32
// conversions handle subnormals). CPU twin: Rust's f64 (the tests compare every operation).
// Layout: the bits of an f64 in a uint64_t.
#ifndef IMSYNTH_SOFTDOUBLE_GLSL
#define IMSYNTH_SOFTDOUBLE_GLSL

#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

#define D_MANT_MASK 0x000FFFFFFFFFFFFFul
#define D_HIDDEN 0x0010000000000000ul

uint d_sign(uint64_t a) { return uint(a >> 63); }
int d_exp(uint64_t a) { return int((a >> 52) & 0x7FFul); }
uint64_t d_mant(uint64_t a) { return (a & D_MANT_MASK) | D_HIDDEN; }
bool d_is_zero(uint64_t a) { return d_exp(a) == 0; }

// Rounds sig (leading one at bit 62, ten guard bits, sticky folded into bit 0) with biased
// exponent e (the exponent of a value whose leading bit is sig's) and packs it.
uint64_t d_round_pack(uint sign, int e, uint64_t sig) {
    uint64_t low = sig & 0x3FFul;
    uint64_t m = sig >> 10;
    if (low > 0x200ul || (low == 0x200ul && (m & 1ul) == 1ul)) {
        m += 1ul;
    }
    if (m == (D_HIDDEN << 1)) {
        m >>= 1;
        e += 1;
    }
    uint64_t s = uint64_t(sign) << 63;
    if (e <= 0) {
        return s;
    }
    if (e >= 2047) {
        return s | 0x7FF0000000000000ul;
    }
    return s | (uint64_t(e) << 52) | (m & D_MANT_MASK);
}

// Shifts right by n with the shifted-out bits ORed into bit 0.
uint64_t d_shift_right_jam(uint64_t x, int n) {
    if (n <= 0) {
        return x;
    }
    if (n >= 64) {
        return x != 0ul ? 1ul : 0ul;
    }
    uint64_t lost = x & ((1ul << n) - 1ul);
    return (x >> n) | (lost != 0ul ? 1ul : 0ul);
}

// Normalises sig so that its leading one is at bit 62 (adjusting e) and rounds.
uint64_t d_normalize_round_pack(uint sign, int e, uint64_t sig) {
    if (sig == 0ul) {
        return 0ul;
    }
    uint hi = uint(sig >> 32);
    int lead = hi != 0u ? 32 + findMSB(hi) : findMSB(uint(sig));
    if (lead > 62) {
        sig = d_shift_right_jam(sig, lead - 62);
        e += lead - 62;
    } else if (lead < 62) {
        sig <<= (62 - lead);
        e -= 62 - lead;
    }
    return d_round_pack(sign, e, sig);
}

uint64_t d_from_u32(uint n) {
    if (n == 0u) {
        return 0ul;
    }
    int l = findMSB(n);
    uint64_t m = uint64_t(n) << (52 - l);
    return (uint64_t(1023 + l) << 52) | (m & D_MANT_MASK);
}

// An integer below 2^53, exactly.
uint64_t d_from_u53(uint64_t n) {
    if (n == 0ul) {
        return 0ul;
    }
    uint hi = uint(n >> 32);
    int l = hi != 0u ? 32 + findMSB(hi) : findMSB(uint(n));
    uint64_t m = n << (52 - l);
    return (uint64_t(1023 + l) << 52) | (m & D_MANT_MASK);
}

uint64_t d_from_f32(float f) {
    uint b = floatBitsToUint(f);
    uint sign = b >> 31;
    int e = int((b >> 23) & 0xFFu);
    uint m = b & 0x7FFFFFu;
    if (e == 0) {
        if (m == 0u) {
            return uint64_t(sign) << 63;
        }
        int l = findMSB(m);
        // value = m * 2^-149 = (m << (52 - l)) * 2^(l - 52 - 149).
        uint64_t mm = uint64_t(m) << (52 - l);
        return (uint64_t(sign) << 63) | (uint64_t(l - 149 + 1023) << 52) | (mm & D_MANT_MASK);
    }
    return (uint64_t(sign) << 63) | (uint64_t(e - 127 + 1023) << 52) | (uint64_t(m) << 29);
}

// Round to nearest even f32 (subnormal results rounded, overflow to infinity).
float d_to_f32(uint64_t a) {
    uint sign = d_sign(a) << 31;
    if (d_is_zero(a)) {
        return uintBitsToFloat(sign);
    }
    int e = d_exp(a) - 1023 + 127;
    uint64_t m = d_mant(a);
    int shift = 29;
    if (e < 1) {
        shift += 1 - e;
        e = 0;
    }
    if (shift > 62) {
        return uintBitsToFloat(sign);
    }
    uint64_t halfway = 1ul << (shift - 1);
    uint64_t low = m & ((1ul << shift) - 1ul);
    uint64_t r = m >> shift;
    if (low > halfway || (low == halfway && (r & 1ul) == 1ul)) {
        r += 1ul;
    }
    // A carry out of the 24-bit mantissa (or into the normal range) bumps the exponent.
    uint bits;
    if (e == 0) {
        bits = uint(r);
    } else {
        if (r == (1ul << 24)) {
            r >>= 1;
            e += 1;
        }
        if (e >= 255) {
            return uintBitsToFloat(sign | 0x7F800000u);
        }
        bits = (uint(e) << 23) | (uint(r) & 0x7FFFFFu);
    }
    return uintBitsToFloat(sign | bits);
}

uint64_t d_neg(uint64_t a) {
    return a ^ 0x8000000000000000ul;
}

uint64_t d_add(uint64_t a, uint64_t b) {
    if (d_is_zero(a)) {
        return d_is_zero(b) ? (a & b) : b;
    }
    if (d_is_zero(b)) {
        return a;
    }
    uint sa = d_sign(a), sb = d_sign(b);
    int ea = d_exp(a), eb = d_exp(b);
    uint64_t ma = d_mant(a) << 10, mb = d_mant(b) << 10;
    // Order by magnitude: a is the larger.
    if (eb > ea || (eb == ea && mb > ma)) {
        uint ts = sa; sa = sb; sb = ts;
        int te = ea; ea = eb; eb = te;
        uint64_t tm = ma; ma = mb; mb = tm;
    }
    mb = d_shift_right_jam(mb, ea - eb);
    if (sa == sb) {
        uint64_t sum = ma + mb;
        return d_normalize_round_pack(sa, ea, sum);
    }
    uint64_t diff = ma - mb;
    if (diff == 0ul) {
        return 0ul;
    }
    return d_normalize_round_pack(sa, ea, diff);
}

uint64_t d_sub(uint64_t a, uint64_t b) {
    return d_add(a, d_neg(b));
}

uint64_t d_mul(uint64_t a, uint64_t b) {
    uint sign = d_sign(a) ^ d_sign(b);
    if (d_is_zero(a) || d_is_zero(b)) {
        return uint64_t(sign) << 63;
    }
    uint64_t ma = d_mant(a), mb = d_mant(b);
    // 106-bit product from 32-bit halves (the high halves have 21 bits).
    uint64_t ah = ma >> 32, al = ma & 0xFFFFFFFFul;
    uint64_t bh = mb >> 32, bl = mb & 0xFFFFFFFFul;
    uint64_t ll = al * bl;
    uint64_t mid = ah * bl + al * bh;
    uint64_t hh = ah * bh;
    uint64_t lo = ll + (mid << 32);
    uint64_t carry = lo < ll ? 1ul : 0ul;
    uint64_t hi = hh + (mid >> 32) + carry;
    // Leading one at bit 104 or 105 of hi:lo; bring it to bit 62 of sig.
    int s = (hi >> 41) != 0ul ? 43 : 42;
    uint64_t sig = (hi << (64 - s)) | (lo >> s);
    uint64_t lost = lo & ((1ul << s) - 1ul);
    sig |= lost != 0ul ? 1ul : 0ul;
    int e = s + d_exp(a) + d_exp(b) - 1065;
    return d_round_pack(sign, e, sig);
}

uint64_t d_div(uint64_t a, uint64_t b) {
    uint sign = d_sign(a) ^ d_sign(b);
    if (d_is_zero(a)) {
        return uint64_t(sign) << 63;
    }
    uint64_t ma = d_mant(a), mb = d_mant(b);
    uint64_t r = ma;
    uint64_t q = 0ul;
    for (int i = 0; i < 64; ++i) {
        q <<= 1;
        if (r >= mb) {
            r -= mb;
            q |= 1ul;
        }
        r <<= 1;
    }
    int e;
    if ((q >> 63) != 0ul) {
        q = d_shift_right_jam(q, 1);
        e = d_exp(a) - d_exp(b) + 1023;
    } else {
        e = d_exp(a) - d_exp(b) + 1022;
    }
    q |= r != 0ul ? 1ul : 0ul;
    return d_round_pack(sign, e, q);
}

// a < b for finite values (-0 == +0).
bool d_lt(uint64_t a, uint64_t b) {
    if (d_is_zero(a) && d_is_zero(b)) {
        return false;
    }
    bool na = d_sign(a) == 1u, nb = d_sign(b) == 1u;
    if (na != nb) {
        return na;
    }
    uint64_t ma = a & 0x7FFFFFFFFFFFFFFFul, mb = b & 0x7FFFFFFFFFFFFFFFul;
    return na ? ma > mb : ma < mb;
}

#endif
