//! Deterministic `f32` functions for the line drawings' classification (thesis 3.2.1, the
//! cosines and reflections of Definitions 2, 3 and 9): f32 CPU twin of
//! `shaders/line_drawing/detmath.glsl`.
//!
//! Vulkan guarantees correctly rounded `+`, `-` and `*` only; its `sqrt`, `inversesqrt`,
//! division, `log2` and `exp2` may differ from the CPU's by a few ulps, and a classification
//! that compares a cosine with a threshold must come out the same on both. So these functions
//! are built from correctly rounded operations and bit manipulation alone, in the same order
//! on both sides (no fused multiply-add: the shader marks them `precise`):
//!
//! - `rsqrt(x) = 1/sqrt(x)`: the bit-level first guess `0x5f375a86 - (bits(x) >> 1)`
//!   (relative error < 3.5e-3), then three Newton steps `y <- y (1.5 - (x/2) y y)`
//!   (each squares the error: < 1e-7 after three, the rounding floor).
//! - `log2(x)` for `x > 0`: `x = m 2^e` with `m` in `[1, 2)` from the bits, and `log2(m)` as a
//!   Chebyshev series of degree 10 on `[1, 2)` (error 2e-8) summed by Clenshaw's recurrence.
//! - `exp2(y)`: `y = k + f`, `k = floor(y)`, `2^f` as a Chebyshev series of degree 7 on
//!   `[0, 1)` (error 3e-8), times `2^k` built in the exponent bits (0 below `2^-126`).
//! - `signed_pow(x, n) = sign(x) |x|^n = sign(x) exp2(n log2 |x|)`, the specular model's
//!   `cos^n` extended to negative cosines (Definition 3 says `I` lies in `[-1, 1]`).
//!
//! The Chebyshev coefficients were computed in `f64` from 64 Chebyshev nodes and rounded to
//! `f32`. Inputs are meant to be normal numbers (magnitudes between about `1e-30` and `1e30`):
//! Vulkan lets a device flush subnormal results to zero, so values smaller than
//! `f32::MIN_POSITIVE` are treated as zero before they reach the arithmetic.

/// Chebyshev coefficients of `log2(m)` on `[1, 2)`, argument `t = 2 m - 3`.
const LOG2_SERIES: [f32; 11] = [
    5.431066e-1,
    4.950_546_6e-1,
    -4.246_897_6e-2,
    4.857683e-3,
    -6.250_849_7e-4,
    8.57981e-5,
    -1.226_718_9e-5,
    1.804_043_1e-6,
    -2.708_342_5e-7,
    4.130472e-8,
    -6.378_092_7e-9,
];

/// Chebyshev coefficients of `2^f` on `[0, 1)`, argument `t = 2 f - 1`.
const EXP2_SERIES: [f32; 8] = [
    1.456_999_9,
    4.975_248_6e-1,
    4.289311e-2,
    2.471_428_1e-3,
    1.069_061_2e-4,
    3.701_381_5e-6,
    1.068_237_6e-7,
    2.643033e-9,
];

/// `sum' c_k T_k(t)` by Clenshaw's recurrence `b_k = 2 t b_{k+1} - b_{k+2} + c_k`, result
/// `t b_1 - b_2 + c_0`.
fn clenshaw(c: &[f32], t: f32) -> f32 {
    let two_t = 2.0 * t;
    let (mut b1, mut b2) = (0.0_f32, 0.0_f32);
    for &ck in c[1..].iter().rev() {
        let b0 = two_t * b1 - b2 + ck;
        b2 = b1;
        b1 = b0;
    }
    t * b1 - b2 + c[0]
}

/// `1 / sqrt(x)`, 0 for `x` below `f32::MIN_POSITIVE`, NaN or infinite.
#[must_use]
pub fn rsqrt(x: f32) -> f32 {
    if !(x >= f32::MIN_POSITIVE) || x == f32::INFINITY {
        return 0.0;
    }
    let h = 0.5 * x;
    let mut y = f32::from_bits(0x5f37_5a86_u32 - (x.to_bits() >> 1));
    for _ in 0..3 {
        y = y * (1.5 - h * y * y);
    }
    y
}

/// `log2(x)` for `x >= f32::MIN_POSITIVE` (finite); `-126` below.
#[must_use]
pub fn log2(x: f32) -> f32 {
    if !(x >= f32::MIN_POSITIVE) {
        return -126.0;
    }
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127;
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    clenshaw(&LOG2_SERIES, 2.0 * m - 3.0) + e as f32
}

/// `2^y`; 0 below `2^-126`, `f32::MAX` above `2^127`.
#[must_use]
pub fn exp2(y: f32) -> f32 {
    if !(y >= -126.0) {
        return 0.0;
    }
    if y >= 128.0 {
        return f32::MAX;
    }
    let k = y.floor();
    let f = y - k;
    let p = clenshaw(&EXP2_SERIES, 2.0 * f - 1.0);
    // p is about 1..2: scaling by 2^k adds k to its biased exponent (saturating above,
    // flushed to zero below the normal range).
    let biased = ((p.to_bits() >> 23) & 0xff) as i32 + k as i32;
    if biased >= 255 {
        return f32::MAX;
    }
    if biased <= 0 {
        return 0.0;
    }
    f32::from_bits((p.to_bits() & 0x807f_ffff) | ((biased as u32) << 23))
}

/// `sign(x) |x|^n` for `n >= 0` (`0^n = 0`, `x^0 = sign(x)`).
#[must_use]
pub fn signed_pow(x: f32, n: f32) -> f32 {
    let a = x.abs();
    if !(a >= f32::MIN_POSITIVE) {
        return 0.0;
    }
    let p = exp2(n * log2(a));
    if x < 0.0 {
        -p
    } else {
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-30)
    }

    proptest! {
        #[test]
        fn rsqrt_is_within_a_few_ulps(x in 1e-30_f32..1e30) {
            let exact = 1.0 / f64::from(x).sqrt();
            prop_assert!(rel(f64::from(rsqrt(x)), exact) < 4e-7, "{x}: {} vs {exact}", rsqrt(x));
        }

        #[test]
        fn log2_and_exp2_are_accurate(x in 1e-30_f32..1e30, y in -120.0_f32..120.0) {
            let exact = f64::from(x).log2();
            prop_assert!((f64::from(log2(x)) - exact).abs() < 2e-6 + 2e-7 * exact.abs());
            prop_assert!(rel(f64::from(exp2(y)), f64::from(y).exp2()) < 2e-6 * (1.0 + f64::from(y.abs())));
        }

        #[test]
        fn signed_pow_is_the_specular_power(x in -1.0_f32..1.0, n in 0.0_f32..200.0) {
            let exact = f64::from(x).signum() * f64::from(x.abs()).powf(f64::from(n));
            let got = f64::from(signed_pow(x, n));
            // exp2 amplifies the absolute error of n log2|x| into a relative one.
            let bound = 1e-5 * (1.0 + f64::from(n) * f64::from(x.abs().log2().abs()));
            prop_assert!((got - exact).abs() <= bound * exact.abs() + 1e-30, "{x}^{n}: {got} vs {exact}");
        }
    }

    #[test]
    fn edge_values() {
        assert_eq!(rsqrt(0.0), 0.0);
        assert_eq!(rsqrt(-1.0), 0.0);
        assert_eq!(rsqrt(f32::NAN), 0.0);
        assert_eq!(rsqrt(f32::INFINITY), 0.0);
        assert!((rsqrt(4.0) - 0.5).abs() < 1e-7);
        assert_eq!(signed_pow(0.0, 3.0), 0.0);
        assert_eq!(signed_pow(-0.5, 0.0), -1.0);
        assert!((signed_pow(-0.5, 2.0) + 0.25).abs() < 1e-6);
        assert_eq!(exp2(-200.0), 0.0);
        assert!((exp2(0.0) - 1.0).abs() < 1e-7);
        assert!((exp2(10.0) - 1024.0).abs() < 1e-4);
        assert!((exp2(-3.5) - 0.088_388_35).abs() < 1e-8);
    }
}
