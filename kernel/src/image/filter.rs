//! Filters (course I.2.1: denoising and smoothing before contour detection): separable
//! convolution with border modes, Gaussian blur, box (mean) filter and median filter, as OpenCV
//! 4 computes them (`sepFilter2D`, `GaussianBlur`, `blur`, `medianBlur`).
//!
//! - **Border**: [`Border::Reflect101`] by default (OpenCV's `BORDER_DEFAULT`), except the
//!   median, which OpenCV always runs with `BORDER_REPLICATE` (so does ours).
//! - **Gaussian kernel** ([`gaussian_kernel`], OpenCV's `getGaussianKernelBitExact`):
//!   `k_i = exp(-(i - (n-1)/2)^2 / (2 sigma^2))`, normalised to sum 1; `sigma <= 0` means
//!   `sigma = 0.3 ((n-1)/2 - 1) + 0.8`, and for `n <= 9` then the fixed binomial-like tables
//!   (`1 2 1 / 4`, `1 4 6 4 1 / 16`, ...). The size for `ksize = 0` is
//!   `round(sigma * 3 * 2 + 1) | 1` for 8-bit images and `round(sigma * 4 * 2 + 1) | 1` for f32.
//! - **8-bit Gaussian** (bit-equal to OpenCV's `GaussianBlurFixedPoint`): the kernel in 8.8
//!   fixed point with error diffusion ([`gaussian_kernel_fixed`]: taps rounded from the ends
//!   inwards carrying the rounding error, the centre tap taking what makes the sum exactly 256),
//!   a row pass `H = sum kx_i p_i` (exact, `<= 255 * 256`), a column pass `V = sum ky_j H_j`
//!   (exact, `< 2^24`) and `(V + 2^15) >> 16`.
//! - **8-bit box** (bit-equal to `blur`): `round(S / k^2)` of the integer window sum, which for
//!   odd `k` is `(S + (k^2 - 1)/2) / k^2` (OpenCV's `ColumnSum<ushort, uchar>` divides by a
//!   23-bit reciprocal; it gives the same quotient for every `S <= 255 k^2`, checked
//!   exhaustively in the tests).
//! - **f32** filters sum the taps in order in f32 (row pass, then column pass); OpenCV pairs
//!   symmetric taps and uses SIMD, so f32 results agree to about `1e-6` relative, not bit for bit.
//! - Constant borders: rows above and below the image are the row pass of a constant row
//!   (`c * sum kx`), as OpenCV's filter engine pads the source.

use super::error::{ImageError, Result};
use super::types::{saturate_u8, Border, Image, ImageF32, ImageU8, Sample};

/// Largest kernel, block or structuring-element size of any image operation: the taps are
/// allocated and a 2D element visits `size^2` pixels per pixel, so an unbounded size would
/// exhaust memory or time (issue 11 item 4).
pub const MAX_KSIZE: u32 = 1023;

/// Checks an odd kernel size in `min..=MAX_KSIZE`.
///
/// # Errors
/// [`ImageError::BadParam`] naming `op` and `param` for an even, zero, too small or too large
/// size.
pub fn check_ksize(op: &'static str, param: &'static str, ksize: u32, min: u32) -> Result<()> {
    if ksize < min || ksize % 2 == 0 || ksize > MAX_KSIZE {
        return Err(ImageError::BadParam {
            op,
            param,
            value: ksize.to_string(),
            reason: format!("must be odd, at least {min} and at most {MAX_KSIZE}"),
        });
    }
    Ok(())
}

/// `getGaussianKernelBitExact(n, sigma)` in f64 (the platform's `exp`; OpenCV's is a softfloat
/// polynomial, so taps may differ in the last bits; the 8-bit kernel rounds them to 1/256).
#[must_use]
pub fn gaussian_kernel(n: usize, sigma: f64) -> Vec<f64> {
    if sigma <= 0.0 {
        let table: Option<&[f64]> = match n {
            1 => Some(&[1.0]),
            3 => Some(&[0.25, 0.5, 0.25]),
            5 => Some(&[0.0625, 0.25, 0.375, 0.25, 0.0625]),
            7 => Some(&[
                0.03125, 0.109375, 0.21875, 0.28125, 0.21875, 0.109375, 0.03125,
            ]),
            9 => Some(&[
                4.0 / 256.0,
                13.0 / 256.0,
                30.0 / 256.0,
                51.0 / 256.0,
                60.0 / 256.0,
                51.0 / 256.0,
                30.0 / 256.0,
                13.0 / 256.0,
                4.0 / 256.0,
            ]),
            _ => None,
        };
        if let Some(t) = table {
            return t.to_vec();
        }
    }
    let sigma = if sigma > 0.0 {
        sigma
    } else {
        (n as f64).mul_add(0.15, 0.35)
    };
    let scale2x = -0.125 / (sigma * sigma);
    let half = (n - 1) / 2;
    let mut values = Vec::with_capacity(half);
    let mut sum = 0.0;
    for i in 0..half {
        // x = 2 (i - (n - 1)/2), so exp(x^2 * -0.125/sigma^2) = exp(-(i - c)^2 / (2 sigma^2)).
        let x = 2 * i as i64 + 1 - n as i64;
        let t = ((x * x) as f64 * scale2x).exp();
        values.push(t);
        sum += t;
    }
    sum = sum * 2.0 + 1.0;
    if n % 2 == 0 {
        sum += 1.0;
    }
    let mul1 = 1.0 / sum;
    let mut result = vec![0.0; n];
    for (i, v) in values.iter().enumerate() {
        result[i] = v * mul1;
        result[n - 1 - i] = v * mul1;
    }
    result[half] = mul1;
    if n % 2 == 0 {
        result[half + 1] = mul1;
    }
    result
}

/// The 8-bit Gaussian kernel: [`gaussian_kernel`] in 8.8 fixed point with error diffusion
/// (OpenCV's `getGaussianKernelFixedPoint_ED`); the taps sum to 256. `n` is odd.
#[must_use]
pub fn gaussian_kernel_fixed(n: usize, sigma: f64) -> Vec<u32> {
    let k = gaussian_kernel(n, sigma);
    let mut result = vec![0_i64; n];
    let mut err = 0.0;
    let mut sum = 0;
    for i in 0..n / 2 {
        let adj = k[i] * 256.0 + err;
        let v = adj.round_ties_even() as i64;
        err = adj - v as f64;
        result[i] = v;
        result[n - 1 - i] = v;
        sum += v;
    }
    result[n / 2] = 256 - 2 * sum;
    result.iter().map(|&v| v.max(0) as u32).collect()
}

/// The Gaussian kernel size OpenCV picks for `sigma` when none is given:
/// `round(sigma * (3 for 8-bit, 4 for f32) * 2 + 1) | 1`.
#[must_use]
pub fn gaussian_ksize(sigma: f64, eight_bit: bool) -> u32 {
    let k = (sigma * if eight_bit { 3.0 } else { 4.0 } * 2.0 + 1.0).round_ties_even();
    (k.clamp(1.0, f64::from(u32::MAX >> 1)) as u32) | 1
}

/// Gaussian blur parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gaussian {
    /// Standard deviation in pixels (`> 0`).
    pub sigma: f64,
    /// Odd kernel size, or 0 for OpenCV's rule ([`gaussian_ksize`]).
    pub ksize: u32,
    /// Border mode.
    pub border: Border,
}

impl Gaussian {
    /// Checks the parameters.
    ///
    /// # Errors
    /// `sigma <= 0` or not finite, an even kernel size.
    pub fn validate(&self) -> Result<()> {
        if !(self.sigma > 0.0) || !self.sigma.is_finite() {
            return Err(ImageError::BadParam {
                op: "gaussian",
                param: "sigma",
                value: self.sigma.to_string(),
                reason: "must be a positive number".into(),
            });
        }
        if self.ksize != 0 {
            check_ksize("gaussian", "ksize", self.ksize, 1)?;
        } else if self.size(false) > MAX_KSIZE {
            // OpenCV's rule gives at most `8 sigma + 1` taps (f32; 8-bit: `6 sigma + 1`).
            return Err(ImageError::BadParam {
                op: "gaussian",
                param: "sigma",
                value: self.sigma.to_string(),
                reason: format!(
                    "with ksize=0 gives {} taps, over {MAX_KSIZE}: at most {} (or give ksize)",
                    self.size(false),
                    f64::from(MAX_KSIZE - 1) / 8.0
                ),
            });
        }
        Ok(())
    }

    /// The kernel size used on an image (`eight_bit` for the 8-bit rule when `ksize = 0`).
    #[must_use]
    pub fn size(&self, eight_bit: bool) -> u32 {
        if self.ksize == 0 {
            gaussian_ksize(self.sigma, eight_bit)
        } else {
            self.ksize
        }
    }
}

/// The rows (or columns) a window of radius `r` around `p` reads: `None` for the constant.
#[must_use]
pub fn window(p: u32, r: u32, len: u32, border: Border) -> Vec<Option<u32>> {
    (0..=2 * r)
        .map(|k| border.index(i64::from(p) + i64::from(k) - i64::from(r), len))
        .collect()
}

/// Row `y` of `image` padded by `r` pixels on each side with the border rule (`constant`
/// outside for [`Border::Constant`]).
fn padded_row<T: Sample>(image: &Image<T>, y: u32, r: u32, border: Border, constant: T) -> Vec<T> {
    let c = image.channels() as usize;
    let w = image.width();
    let row = &image.data()[image.index(0, y, 0)..][..w as usize * c];
    let mut out = Vec::with_capacity((w + 2 * r) as usize * c);
    for x in -i64::from(r)..i64::from(w) + i64::from(r) {
        match border.index(x, w) {
            Some(i) => out.extend_from_slice(&row[i as usize * c..][..c]),
            None => out.extend(std::iter::repeat_n(constant, c)),
        }
    }
    out
}

/// A separable integer filter: row pass `H = sum kx_i p_i` in `u32`, column pass
/// `V = sum ky_j H_j`, then `finish(V)` per sample; `constant` is the border value.
fn separable_u8_int(
    image: &ImageU8,
    kx: &[u32],
    ky: &[u32],
    border: Border,
    finish: impl Fn(u32) -> u8,
) -> ImageU8 {
    let (w, h, c) = (image.width(), image.height(), image.channels() as usize);
    let rx = (kx.len() / 2) as u32;
    let ry = (ky.len() / 2) as u32;
    let constant = saturate_u8(border.value());
    let row_len = w as usize * c;
    let mut rows = vec![0_u32; h as usize * row_len];
    for y in 0..h {
        let pad = padded_row(image, y, rx, border, constant);
        let out = &mut rows[y as usize * row_len..][..row_len];
        for (i, o) in out.iter_mut().enumerate() {
            *o = kx
                .iter()
                .enumerate()
                .map(|(k, &kv)| kv * u32::from(pad[i + k * c]))
                .sum();
        }
    }
    let constant_row: u32 = kx.iter().map(|&k| k * u32::from(constant)).sum();
    let mut data = vec![0_u8; h as usize * row_len];
    for y in 0..h {
        let taps = window(y, ry, h, border);
        for i in 0..row_len {
            let v: u32 = taps
                .iter()
                .zip(ky)
                .map(|(t, &kv)| kv * t.map_or(constant_row, |r| rows[r as usize * row_len + i]))
                .sum();
            data[y as usize * row_len + i] = finish(v);
        }
    }
    image.with_data(image.channels(), data)
}

/// Separable convolution of an f32 image: row pass with `kx` then column pass with `ky`, taps
/// summed in order in f32 (OpenCV's `sepFilter2D` up to summation order; anchors centred).
///
/// # Errors
/// An even-length kernel.
pub fn sep_filter_f32(
    image: &ImageF32,
    kx: &[f32],
    ky: &[f32],
    border: Border,
) -> Result<ImageF32> {
    for (param, k) in [("kx", kx), ("ky", ky)] {
        check_ksize("sep_filter", param, k.len() as u32, 1)?;
    }
    let (w, h, c) = (image.width(), image.height(), image.channels() as usize);
    let rx = (kx.len() / 2) as u32;
    let ry = (ky.len() / 2) as u32;
    let constant = border.value();
    let row_len = w as usize * c;
    let mut rows = vec![0_f32; h as usize * row_len];
    for y in 0..h {
        let pad = padded_row(image, y, rx, border, constant);
        let out = &mut rows[y as usize * row_len..][..row_len];
        for (i, o) in out.iter_mut().enumerate() {
            let mut s = 0.0_f32;
            for (k, &kv) in kx.iter().enumerate() {
                s += kv * pad[i + k * c];
            }
            *o = s;
        }
    }
    let mut constant_row = 0.0_f32;
    for &k in kx {
        constant_row += k * constant;
    }
    let mut data = vec![0_f32; h as usize * row_len];
    for y in 0..h {
        let taps = window(y, ry, h, border);
        for i in 0..row_len {
            let mut s = 0.0_f32;
            for (t, &kv) in taps.iter().zip(ky) {
                s += kv * t.map_or(constant_row, |r| rows[r as usize * row_len + i]);
            }
            data[y as usize * row_len + i] = s;
        }
    }
    Ok(image.with_data(image.channels(), data))
}

/// Separable convolution of an 8-bit image with 8.8 fixed-point kernels that each sum to 256:
/// `(sum ky_j sum kx_i p + 2^15) >> 16` (OpenCV's fixed-point Gaussian).
///
/// # Errors
/// An even-length kernel or one that does not sum to 256.
pub fn sep_filter_u8_fixed(
    image: &ImageU8,
    kx: &[u32],
    ky: &[u32],
    border: Border,
) -> Result<ImageU8> {
    for (param, k) in [("kx", kx), ("ky", ky)] {
        check_ksize("sep_filter", param, k.len() as u32, 1)?;
        let sum: u32 = k.iter().sum();
        if sum != 256 {
            return Err(ImageError::BadParam {
                op: "sep_filter",
                param,
                value: format!("{k:?}"),
                reason: format!("fixed-point taps must sum to 256, sum to {sum}"),
            });
        }
    }
    Ok(separable_u8_int(image, kx, ky, border, |v| {
        ((v + (1 << 15)) >> 16).min(255) as u8
    }))
}

/// Gaussian blur of an 8-bit image (bit-equal to OpenCV's `GaussianBlur` with
/// `sigmaY = sigmaX`).
///
/// # Errors
/// Bad parameters ([`Gaussian::validate`]).
pub fn gaussian_u8(image: &ImageU8, p: &Gaussian) -> Result<ImageU8> {
    p.validate()?;
    let k = gaussian_kernel_fixed(p.size(true) as usize, p.sigma);
    sep_filter_u8_fixed(image, &k, &k, p.border)
}

/// The f32 Gaussian kernel (OpenCV's `getGaussianKernel(n, sigma, CV_32F)`).
#[must_use]
pub fn gaussian_kernel_f32(n: usize, sigma: f64) -> Vec<f32> {
    gaussian_kernel(n, sigma)
        .iter()
        .map(|&v| v as f32)
        .collect()
}

/// Gaussian blur of an f32 image.
///
/// # Errors
/// Bad parameters ([`Gaussian::validate`]).
pub fn gaussian_f32(image: &ImageF32, p: &Gaussian) -> Result<ImageF32> {
    p.validate()?;
    let k = gaussian_kernel_f32(p.size(false) as usize, p.sigma);
    sep_filter_f32(image, &k, &k, p.border)
}

/// Box (mean) filter of an 8-bit image over an odd `ksize x ksize` window: `round(S / k^2)`
/// (bit-equal to OpenCV's `blur`).
///
/// # Errors
/// An even or zero `ksize`.
pub fn box_u8(image: &ImageU8, ksize: u32, border: Border) -> Result<ImageU8> {
    check_ksize("box", "ksize", ksize, 1)?;
    let ones = vec![1_u32; ksize as usize];
    let area = ksize * ksize;
    Ok(separable_u8_int(image, &ones, &ones, border, |s| {
        ((s + (area - 1) / 2) / area) as u8
    }))
}

/// Box (mean) filter of an f32 image: the window sum (f32, row then column) times `1 / k^2`.
///
/// # Errors
/// An even or zero `ksize`.
pub fn box_f32(image: &ImageF32, ksize: u32, border: Border) -> Result<ImageF32> {
    check_ksize("box", "ksize", ksize, 1)?;
    let ones = vec![1.0_f32; ksize as usize];
    let sums = sep_filter_f32(image, &ones, &ones, border)?;
    let scale = 1.0 / (ksize * ksize) as f32;
    Ok(sums.map(|s| s * scale))
}

/// Checks a median size (3 or 5, as the issue and OpenCV's float median allow).
fn check_median(ksize: u32) -> Result<()> {
    if ksize != 3 && ksize != 5 {
        return Err(ImageError::BadParam {
            op: "median",
            param: "ksize",
            value: ksize.to_string(),
            reason: "must be 3 or 5".into(),
        });
    }
    Ok(())
}

/// Median over a `ksize x ksize` window with replicated borders, per channel, for any ordered
/// sample type (`sort` is the comparison).
fn median_generic<T: Sample + PartialOrd>(image: &Image<T>, ksize: u32) -> Result<Image<T>> {
    check_median(ksize)?;
    let (w, h, c) = (image.width(), image.height(), image.channels());
    let r = ksize / 2;
    let mut data = Vec::with_capacity(image.data().len());
    let mut window_values = Vec::with_capacity((ksize * ksize) as usize);
    for y in 0..h {
        let rows = window(y, r, h, Border::Replicate);
        for x in 0..w {
            let cols = window(x, r, w, Border::Replicate);
            for ch in 0..c {
                window_values.clear();
                for &ry in &rows {
                    for &cx in &cols {
                        let (Some(yy), Some(xx)) = (ry, cx) else {
                            unreachable!("replicate borders always index the image")
                        };
                        window_values.push(image.get(xx, yy, ch));
                    }
                }
                window_values.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
                data.push(window_values[window_values.len() / 2]);
            }
        }
    }
    Ok(image.with_data(c, data))
}

/// Median filter of an 8-bit image (3x3 or 5x5, replicated border; bit-equal to OpenCV's
/// `medianBlur`).
///
/// # Errors
/// A size other than 3 or 5.
pub fn median_u8(image: &ImageU8, ksize: u32) -> Result<ImageU8> {
    median_generic(image, ksize)
}

/// Median filter of an f32 image (3x3 or 5x5, replicated border). NaN samples sort as equal
/// to everything (results with NaN inputs are unspecified, as in OpenCV).
///
/// # Errors
/// A size other than 3 or 5.
pub fn median_f32(image: &ImageF32, ksize: u32) -> Result<ImageF32> {
    median_generic(image, ksize)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: u32, h: u32) -> ImageU8 {
        ImageU8::from_fn(w, h, 1, |x, y, _| ((x * 37 + y * 91) % 256) as u8).unwrap()
    }

    #[test]
    fn fixed_gaussian_kernels_match_opencv_values() {
        // Printed by OpenCV 4.6 (getGaussianKernelFixedPoint_ED, via GaussianBlur impulse
        // responses): sigma 2 gives 13 taps.
        assert_eq!(gaussian_ksize(2.0, true), 13);
        assert_eq!(
            gaussian_kernel_fixed(13, 2.0),
            [1, 2, 7, 16, 31, 45, 52, 45, 31, 16, 7, 2, 1]
        );
        assert_eq!(gaussian_kernel_fixed(7, 1.0), [1, 14, 62, 102, 62, 14, 1]);
        assert_eq!(gaussian_kernel_fixed(5, 0.0), [16, 64, 96, 64, 16]);
        for n in [3, 7, 15, 31] {
            assert_eq!(gaussian_kernel_fixed(n, 1.7).iter().sum::<u32>(), 256);
            let k = gaussian_kernel(n, 1.7);
            assert!((k.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn box_quotient_equals_opencv_reciprocal_division() {
        // OpenCV's ColumnSum<ushort, uchar>: d = k^2, divScale = floor(2^23 / d) (+1 when the
        // fraction is >= 0.5, else divDelta + 1), D = (S + divDelta) * divScale >> 23.
        for k in (3..=15_u64).step_by(2) {
            let d = k * k;
            let exact = (1_u64 << 23) as f64 / d as f64;
            let (mut scale, mut delta) = (exact.floor() as u64, d / 2);
            if exact - exact.floor() < 0.5 {
                delta += 1;
            } else {
                scale += 1;
            }
            for s in 0..=255 * d {
                let ours = (s + (d - 1) / 2) / d;
                assert_eq!(ours, ((s + delta) * scale) >> 23, "k {k} S {s}");
            }
        }
    }

    #[test]
    fn filters_of_a_constant_are_the_constant() {
        let img = ImageU8::filled(9, 7, 2, 77).unwrap();
        let g = Gaussian {
            sigma: 1.5,
            ksize: 0,
            border: Border::Reflect101,
        };
        assert_eq!(gaussian_u8(&img, &g).unwrap(), img);
        assert_eq!(box_u8(&img, 5, Border::Replicate).unwrap(), img);
        assert_eq!(median_u8(&img, 5).unwrap(), img);
        let f = img.to_f32();
        let gf = gaussian_f32(&f, &g).unwrap();
        assert!(gf.data().iter().all(|&v| (v - 77.0 / 255.0).abs() < 1e-6));
    }

    #[test]
    fn box_equals_brute_force_mean() {
        let img = ramp(11, 8);
        for border in [Border::Reflect101, Border::Replicate, Border::Constant(9.0)] {
            let out = box_u8(&img, 5, border).unwrap();
            for y in 0..8 {
                for x in 0..11 {
                    let mut s = 0_u32;
                    for dy in -2..=2_i64 {
                        for dx in -2..=2_i64 {
                            s += match (
                                border.index(i64::from(x) + dx, 11),
                                border.index(i64::from(y) + dy, 8),
                            ) {
                                (Some(xx), Some(yy)) => u32::from(img.get(xx, yy, 0)),
                                _ => 9,
                            };
                        }
                    }
                    let mean = (f64::from(s) / 25.0).round() as u8;
                    assert_eq!(out.get(x, y, 0), mean, "({x}, {y}) {border:?}");
                }
            }
        }
    }

    #[test]
    fn median_removes_isolated_salt() {
        let mut img = ImageU8::filled(8, 8, 1, 10).unwrap();
        img.set(3, 4, 0, 255);
        img.set(0, 0, 0, 0);
        assert_eq!(
            median_u8(&img, 3).unwrap(),
            ImageU8::filled(8, 8, 1, 10).unwrap()
        );
    }

    #[test]
    fn bad_sizes_are_errors_naming_the_parameter() {
        let img = ramp(4, 4);
        let e = box_u8(&img, 4, Border::Reflect101).unwrap_err().to_string();
        assert!(e.contains("box: ksize=4"), "{e}");
        assert!(box_u8(&img, 0, Border::Reflect101).is_err());
        assert!(median_u8(&img, 7).is_err());
        let g = Gaussian {
            sigma: 0.0,
            ksize: 3,
            border: Border::Reflect101,
        };
        assert!(gaussian_u8(&img, &g)
            .unwrap_err()
            .to_string()
            .contains("sigma"));
    }
}
