//! Histograms (course I.2.1.6: "the distribution of pixel intensities, which allows its
//! contrast and brightness to be analysed"), min-max normalisation and equalisation, as
//! OpenCV 4 computes them (`calcHist`, `normalize(NORM_MINMAX)`, `equalizeHist`).
//!
//! - [`histogram_u8`]: 256 bins per channel; [`histogram_f32`]: `bins` bins over `[lo, hi)`,
//!   bin `floor((v - lo) bins / (hi - lo))`, values outside and non-finite ones not counted
//!   (`calcHist` with uniform ranges).
//! - [`normalize`] (min-max stretch to `[alpha, beta]`): over all samples (all channels, as
//!   OpenCV's `minMaxIdx`; non-finite samples left out), `scale = (beta - alpha) / (max - min)`
//!   (0 when `max = min`) and `shift = alpha - min scale` in f64, applied in f32 as
//!   `fma(v, scale, shift)` and rounded half to even for 8-bit output (OpenCV's `convertTo`,
//!   whose vector loop fuses the multiply-add on x86-64).
//! - [`equalize`] (bit-equal to `equalizeHist`, per channel): with `i` the first non-empty bin
//!   and `N` the pixel count, `lut[i] = 0` and `lut[j] = saturate(round(f32(c_j) * (255 /
//!   f32(N - h_i))))` for `j > i`, `c_j = h_{i+1} + ... + h_j`; an image of one value keeps it.
//! - [`plot_data`]: the before/after histograms a plot shows (256 bins; f32 images over the
//!   finite range of the first image).

use super::contour::Depth;
use super::error::{ImageError, Result};
use super::types::{saturate_u8, AnyImage, Image, ImageF32, ImageU8, Sample};

/// Per-channel histograms over `[lo, hi)` with equal bins.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    /// Lower edge of bin 0.
    pub lo: f64,
    /// Upper edge of the last bin.
    pub hi: f64,
    /// `bins[channel][bin]`: pixel counts.
    pub bins: Vec<Vec<u32>>,
}

/// 256-bin histograms of an 8-bit image, one per channel.
#[must_use]
pub fn histogram_u8(image: &ImageU8) -> Histogram {
    let c = image.channels() as usize;
    let mut bins = vec![vec![0_u32; 256]; c];
    for p in image.data().chunks_exact(c) {
        for (ch, &v) in p.iter().enumerate() {
            bins[ch][usize::from(v)] += 1;
        }
    }
    Histogram {
        lo: 0.0,
        hi: 256.0,
        bins,
    }
}

/// The bin of `v` among `bins` bins over `[lo, hi)`, or `None` outside (or non-finite):
/// `floor(v a + b)` with `a = bins / (hi - lo)`, `b = -lo a` in f64 (OpenCV's `calcHist`).
#[must_use]
pub fn bin_of(v: f32, bins: u32, lo: f64, hi: f64) -> Option<u32> {
    let a = f64::from(bins) / (hi - lo);
    let b = -lo * a;
    let i = (f64::from(v) * a + b).floor();
    (v.is_finite() && f64::from(v) >= lo && f64::from(v) < hi && i >= 0.0 && i < f64::from(bins))
        .then_some(i as u32)
}

/// Checks a histogram range and bin count.
fn check_range(bins: u32, lo: f64, hi: f64) -> Result<()> {
    if bins == 0 || bins > 1 << 20 {
        return Err(ImageError::BadParam {
            op: "histogram",
            param: "bins",
            value: bins.to_string(),
            reason: "must be 1 to 2^20".into(),
        });
    }
    if !(lo < hi) || !lo.is_finite() || !hi.is_finite() {
        return Err(ImageError::BadParam {
            op: "histogram",
            param: "range",
            value: format!("{lo}..{hi}"),
            reason: "needs finite lo < hi".into(),
        });
    }
    Ok(())
}

/// Histograms of an f32 image, one per channel.
///
/// # Errors
/// No bins, more than 2^20, or an empty or non-finite range.
pub fn histogram_f32(image: &ImageF32, bins: u32, lo: f64, hi: f64) -> Result<Histogram> {
    check_range(bins, lo, hi)?;
    let c = image.channels() as usize;
    let mut out = vec![vec![0_u32; bins as usize]; c];
    for p in image.data().chunks_exact(c) {
        for (ch, &v) in p.iter().enumerate() {
            if let Some(i) = bin_of(v, bins, lo, hi) {
                out[ch][i as usize] += 1;
            }
        }
    }
    Ok(Histogram { lo, hi, bins: out })
}

/// Smallest and largest finite sample (`(0, 0)` when there is none).
#[must_use]
pub fn finite_range(data: &[f32]) -> (f32, f32) {
    let mut it = data.iter().copied().filter(|v| v.is_finite());
    let Some(first) = it.next() else {
        return (0.0, 0.0);
    };
    it.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// Min-max normalisation parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalize {
    /// The value the minimum maps to.
    pub alpha: f64,
    /// The value the maximum maps to; `None`: 255 for 8-bit output, 1 for f32.
    pub beta: Option<f64>,
    /// Output type; `None` is the input's.
    pub depth: Option<Depth>,
}

/// The f32 `(scale, shift)` that maps `[min, max]` onto `[alpha, beta]` (OpenCV's
/// `normalize`, computed in f64 and rounded to f32).
#[must_use]
pub fn normalize_coefficients(min: f64, max: f64, alpha: f64, beta: f64) -> (f32, f32) {
    let range = max - min;
    let scale = (beta - alpha)
        * if range > f64::EPSILON {
            1.0 / range
        } else {
            0.0
        };
    let shift = alpha - min * scale;
    (scale as f32, shift as f32)
}

/// The normalised image (same sample type unless `depth` says otherwise).
#[derive(Clone, Debug, PartialEq)]
pub enum Normalized {
    /// 8-bit output.
    U8(ImageU8),
    /// f32 output.
    F32(ImageF32),
}

fn check_normalize(p: &Normalize, beta: f64) -> Result<()> {
    for (param, v) in [("alpha", p.alpha), ("beta", beta)] {
        if !v.is_finite() {
            return Err(ImageError::BadParam {
                op: "normalize",
                param,
                value: v.to_string(),
                reason: "must be a finite number".into(),
            });
        }
    }
    Ok(())
}

/// Applies `fma(v, scale, shift)` to f32 values and converts to the output depth.
fn apply<T: Sample>(
    image: &Image<T>,
    to_f32: impl Fn(T) -> f32,
    depth: Depth,
    (scale, shift): (f32, f32),
) -> Normalized {
    match depth {
        Depth::U8 => Normalized::U8(image.map(|v| saturate_u8(to_f32(v).mul_add(scale, shift)))),
        Depth::F32 => Normalized::F32(image.map(|v| to_f32(v).mul_add(scale, shift))),
    }
}

/// Min-max normalisation of an 8-bit image.
///
/// # Errors
/// Non-finite `alpha` or `beta`.
pub fn normalize_u8(image: &ImageU8, p: &Normalize) -> Result<Normalized> {
    let depth = p.depth.unwrap_or(Depth::U8);
    let beta = p
        .beta
        .unwrap_or(if depth == Depth::U8 { 255.0 } else { 1.0 });
    check_normalize(p, beta)?;
    let (lo, hi) = image
        .data()
        .iter()
        .fold((255_u8, 0_u8), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let (lo, hi) = if image.data().is_empty() {
        (0, 0)
    } else {
        (lo, hi)
    };
    let k = normalize_coefficients(f64::from(lo), f64::from(hi), p.alpha, beta);
    Ok(apply(image, f32::from, depth, k))
}

/// Min-max normalisation of an f32 image over its finite samples.
///
/// # Errors
/// Non-finite `alpha` or `beta`.
pub fn normalize_f32(image: &ImageF32, p: &Normalize) -> Result<Normalized> {
    let depth = p.depth.unwrap_or(Depth::F32);
    let beta = p
        .beta
        .unwrap_or(if depth == Depth::U8 { 255.0 } else { 1.0 });
    check_normalize(p, beta)?;
    let (lo, hi) = finite_range(image.data());
    let k = normalize_coefficients(f64::from(lo), f64::from(hi), p.alpha, beta);
    Ok(apply(image, |v| v, depth, k))
}

/// The equalisation table of one 256-bin histogram (OpenCV's `equalizeHist`).
#[must_use]
pub fn equalize_lut(h: &[u32]) -> [u8; 256] {
    let mut lut = [0_u8; 256];
    let total: u32 = h.iter().sum();
    let Some(first) = h.iter().position(|&c| c > 0) else {
        return lut;
    };
    if h[first] == total {
        return [first as u8; 256];
    }
    let scale = 255.0_f32 / (total - h[first]) as f32;
    let mut sum = 0_u32;
    for j in first + 1..256 {
        sum += h[j];
        lut[j] = saturate_u8(sum as f32 * scale);
    }
    lut
}

/// Histogram equalisation of an 8-bit image, per channel.
#[must_use]
pub fn equalize(image: &ImageU8) -> ImageU8 {
    let h = histogram_u8(image);
    let luts: Vec<[u8; 256]> = h.bins.iter().map(|b| equalize_lut(b)).collect();
    let c = image.channels() as usize;
    let data = image
        .data()
        .iter()
        .enumerate()
        .map(|(i, &v)| luts[i % c][usize::from(v)])
        .collect();
    image.with_data(image.channels(), data)
}

/// The histograms of a before/after plot: 256 bins each; 8-bit images over `[0, 256)`, f32
/// ones over the finite range of `before` (its maximum in the last bin), labels over
/// `[0, 256)` of their value modulo 256.
#[must_use]
pub fn plot_data(before: &AnyImage, after: &AnyImage) -> (Histogram, Histogram) {
    let range = match before {
        AnyImage::F32(i) => {
            let (lo, hi) = finite_range(i.data());
            let (lo, hi) = (f64::from(lo), f64::from(hi));
            (
                lo,
                if hi > lo {
                    hi + (hi - lo) / 1e6
                } else {
                    lo + 1.0
                },
            )
        }
        _ => (0.0, 256.0),
    };
    let of = |image: &AnyImage| match image {
        AnyImage::U8(i) => histogram_u8(i),
        AnyImage::U32(i) => histogram_u8(&i.map(|v| (v % 256) as u8)),
        AnyImage::F32(i) => histogram_f32(i, 256, range.0, range.1).unwrap_or(Histogram {
            lo: range.0,
            hi: range.1,
            bins: vec![vec![0; 256]; i.channels() as usize],
        }),
    };
    (of(before), of(after))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A 128x128 image with values `floor(256 u^0.7)` (skewed, every level populated, a light
    /// first bin) from a simple LCG.
    fn skewed(seed: u64) -> ImageU8 {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ImageU8::from_fn(128, 128, 1, |_, _, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1_u64 << 53) as f64;
            (256.0 * u.powf(0.7)).min(255.0) as u8
        })
        .unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        #[test]
        fn equalised_cdf_is_within_1_over_256_of_linear(seed: u64) {
            let img = skewed(seed);
            let out = equalize(&img);
            let h = histogram_u8(&out);
            let n = img.pixel_count() as f64;
            let mut cdf = 0.0;
            for v in 0..256 {
                cdf += f64::from(h.bins[0][v]);
                if h.bins[0][v] > 0 {
                    let linear = v as f64 / 255.0;
                    prop_assert!((cdf / n - linear).abs() <= 1.0 / 256.0, "level {v}: cdf {} vs {linear}", cdf / n);
                }
            }
        }
    }

    #[test]
    fn normalize_stretches_to_the_full_range() {
        let img = ImageU8::from_fn(10, 1, 1, |x, _, _| (50 + 10 * x) as u8).unwrap();
        let p = Normalize {
            alpha: 0.0,
            beta: None,
            depth: None,
        };
        let Normalized::U8(out) = normalize_u8(&img, &p).unwrap() else {
            unreachable!()
        };
        assert_eq!(out.get(0, 0, 0), 0);
        assert_eq!(out.get(9, 0, 0), 255);
        let f = ImageF32::new(3, 1, 1, vec![-2.0, f32::INFINITY, 6.0]).unwrap();
        let Normalized::F32(o) = normalize_f32(&f, &p).unwrap() else {
            unreachable!()
        };
        assert_eq!(o.data(), &[0.0, f32::INFINITY, 1.0]);
        let flat = ImageU8::filled(3, 3, 1, 9).unwrap();
        let Normalized::U8(o) = normalize_u8(
            &flat,
            &Normalize {
                alpha: 20.0,
                beta: None,
                depth: None,
            },
        )
        .unwrap() else {
            unreachable!()
        };
        assert!(o.data().iter().all(|&v| v == 20));
    }

    #[test]
    fn f32_bins_follow_calchist() {
        assert_eq!(bin_of(0.0, 4, 0.0, 1.0), Some(0));
        assert_eq!(bin_of(0.999, 4, 0.0, 1.0), Some(3));
        assert_eq!(bin_of(1.0, 4, 0.0, 1.0), None);
        assert_eq!(bin_of(f32::NAN, 4, 0.0, 1.0), None);
        assert!(histogram_f32(&ImageF32::filled(2, 2, 1, 0.0).unwrap(), 0, 0.0, 1.0).is_err());
    }
}
