//! Segmentation by thresholds (course I.2.1.5: "separates pixels into classes based on
//! thresholding", with one threshold or several), Otsu's automatic threshold and adaptive
//! (local mean) thresholds, as OpenCV 4 computes them (`threshold`, `THRESH_OTSU`,
//! `adaptiveThreshold`).
//!
//! - [`threshold_u8`] and [`threshold_f32`]: with `t` the threshold (floored for 8-bit images, OpenCV's
//!   `cvFloor(thresh)`) and `m` the maximum value (rounded and saturated for 8-bit):
//!   binary `v > t ? m : 0`, binary-inverse `v > t ? 0 : m`, truncate `v > t ? t : v`, to-zero
//!   `v > t ? v : 0`, to-zero-inverse `v > t ? 0 : v`.
//! - [`multi_threshold_u8`] and [`multi_threshold_f32`] (not in OpenCV): thresholds `t_1 < ... < t_{k-1}` split the values
//!   into `k` classes, class `i` = the number of thresholds below the value (`v > t_j`),
//!   written as the grey level `round(255 i / (k - 1))` or given levels.
//! - [`otsu_threshold`] (bit-equal to OpenCV's `getThreshVal_Otsu_8u`): over the 256-bin
//!   histogram with `p_i = h_i / N`, `q1 = sum_{j<=i} p_j`, `mu1`, `mu2` the class means, the
//!   threshold maximises the between-class variance `q1 q2 (mu1 - mu2)^2` (first maximum),
//!   computed in f64 in OpenCV's order (classes with `q < FLT_EPSILON` skipped).
//! - [`adaptive_threshold`] (bit-equal to `adaptiveThreshold`): the local mean `M` is the
//!   8-bit box filter (mean method) or the f32 Gaussian with `sigma = 0.3((b-1)/2 - 1) + 0.8`
//!   rounded to 8 bits (Gaussian method), both over a `b x b` block with replicated borders;
//!   with `d = ceil(C)` (binary) or `floor(C)` (inverse), binary is `v - M > -d ? m : 0` and
//!   inverse `v - M <= -d ? m : 0`.

use super::contour::one_channel;
use super::error::{ImageError, Result};
use super::filter::{box_u8, check_ksize, gaussian_kernel_f32, sep_filter_f32};
use super::histogram::histogram_u8;
use super::types::{saturate_u8, saturate_u8_f64, Border, Image, ImageF32, ImageU8, Sample};

/// The five threshold types of OpenCV.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThresholdType {
    /// `v > t ? max : 0`.
    Binary,
    /// `v > t ? 0 : max`.
    BinaryInv,
    /// `v > t ? t : v`.
    Trunc,
    /// `v > t ? v : 0`.
    ToZero,
    /// `v > t ? 0 : v`.
    ToZeroInv,
}

/// Threshold parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Threshold {
    /// The threshold.
    pub thresh: f64,
    /// The value written by binary thresholds; `None`: 255 for 8-bit images, 1 for f32.
    pub maxval: Option<f64>,
    /// The type.
    pub kind: ThresholdType,
}

/// `v` thresholded by `t` (the comparison `v > t` in the sample type) with maximum `m`.
#[must_use]
pub fn threshold_value<T: PartialOrd + Copy + Default>(v: T, t: T, m: T, kind: ThresholdType) -> T {
    let above = v > t;
    match kind {
        ThresholdType::Binary => {
            if above {
                m
            } else {
                T::default()
            }
        }
        ThresholdType::BinaryInv => {
            if above {
                T::default()
            } else {
                m
            }
        }
        ThresholdType::Trunc => {
            if above {
                t
            } else {
                v
            }
        }
        ThresholdType::ToZero => {
            if above {
                v
            } else {
                T::default()
            }
        }
        ThresholdType::ToZeroInv => {
            if above {
                T::default()
            } else {
                v
            }
        }
    }
}

/// The 8-bit threshold and maximum OpenCV uses: `floor(t)` (kept in `i32`) and
/// `saturate(round(max))`.
#[must_use]
pub fn threshold_params_u8(p: &Threshold) -> (i32, u8) {
    let t = p.thresh.floor().clamp(-1.0, 255.0) as i32;
    (t, saturate_u8_f64(p.maxval.unwrap_or(255.0)))
}

/// One 8-bit sample thresholded with OpenCV's integer rule (`t` in `-1..=255`; truncation at a
/// negative threshold gives 0).
#[must_use]
pub fn threshold_u8_value(v: u8, t: i32, m: u8, kind: ThresholdType) -> u8 {
    threshold_value(i32::from(v), t, i32::from(m), kind).clamp(0, 255) as u8
}

fn check_threshold(p: &Threshold) -> Result<()> {
    for (param, v) in [("thresh", p.thresh), ("maxval", p.maxval.unwrap_or(0.0))] {
        if !v.is_finite() {
            return Err(ImageError::BadParam {
                op: "threshold",
                param,
                value: v.to_string(),
                reason: "must be a finite number".into(),
            });
        }
    }
    Ok(())
}

/// Threshold of an 8-bit image (bit-equal to OpenCV's `threshold`).
///
/// # Errors
/// A non-finite threshold or maximum.
pub fn threshold_u8(image: &ImageU8, p: &Threshold) -> Result<ImageU8> {
    check_threshold(p)?;
    let (t, m) = threshold_params_u8(p);
    Ok(image.map(|v| threshold_u8_value(v, t, m, p.kind)))
}

/// Threshold of an f32 image (comparisons in f32).
///
/// # Errors
/// A non-finite threshold or maximum.
pub fn threshold_f32(image: &ImageF32, p: &Threshold) -> Result<ImageF32> {
    check_threshold(p)?;
    let (t, m) = (p.thresh as f32, p.maxval.unwrap_or(1.0) as f32);
    Ok(image.map(|v| threshold_value(v, t, m, p.kind)))
}

/// Several thresholds into `k` classes.
#[derive(Clone, Debug, PartialEq)]
pub struct MultiThreshold {
    /// Strictly increasing thresholds (at least one).
    pub thresholds: Vec<f64>,
    /// The grey level of each class (one more than thresholds); empty for
    /// `round(255 i / (k - 1))`.
    pub levels: Vec<u8>,
}

impl MultiThreshold {
    /// Checks the thresholds and levels.
    ///
    /// # Errors
    /// No threshold, thresholds not finite or not strictly increasing, or a level count other
    /// than thresholds + 1.
    pub fn validate(&self) -> Result<()> {
        let bad = |param, value: String, reason: &str| ImageError::BadParam {
            op: "multi_threshold",
            param,
            value,
            reason: reason.into(),
        };
        let list = |v: &[f64]| v.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
        if self.thresholds.is_empty() || self.thresholds.iter().any(|t| !t.is_finite()) {
            return Err(bad(
                "thresholds",
                list(&self.thresholds),
                "needs finite numbers",
            ));
        }
        if self.thresholds.windows(2).any(|w| !(w[0] < w[1])) {
            return Err(bad(
                "thresholds",
                list(&self.thresholds),
                "must increase strictly",
            ));
        }
        if !self.levels.is_empty() && self.levels.len() != self.thresholds.len() + 1 {
            return Err(bad(
                "levels",
                format!("{:?}", self.levels),
                "needs one more level than thresholds",
            ));
        }
        Ok(())
    }

    /// The level of each class.
    #[must_use]
    pub fn class_levels(&self) -> Vec<u8> {
        if !self.levels.is_empty() {
            return self.levels.clone();
        }
        let k = self.thresholds.len();
        (0..=k)
            .map(|i| saturate_u8_f64(255.0 * i as f64 / k as f64))
            .collect()
    }
}

/// The class of `v`: the number of thresholds `t` with `v > t`.
#[must_use]
pub fn class_of<T: PartialOrd + Copy>(v: T, thresholds: &[T]) -> usize {
    thresholds.iter().filter(|&&t| v > t).count()
}

/// `image` mapped to the level of each sample's class among thresholds `t`.
fn classify<T: Sample, K: PartialOrd + Copy>(
    image: &Image<T>,
    t: &[K],
    key: impl Fn(T) -> K,
    levels: &[u8],
) -> ImageU8 {
    image.map(|v| levels[class_of(key(v), t)])
}

/// Multi-threshold of an 8-bit image into class levels (thresholds `floor(t)` clamped to
/// `-1..=255`, as [`threshold_u8`]).
///
/// # Errors
/// Bad thresholds or levels.
pub fn multi_threshold_u8(image: &ImageU8, p: &MultiThreshold) -> Result<ImageU8> {
    p.validate()?;
    let t: Vec<i32> = p
        .thresholds
        .iter()
        .map(|&t| t.floor().clamp(-1.0, 255.0) as i32)
        .collect();
    Ok(classify(image, &t, i32::from, &p.class_levels()))
}

/// Multi-threshold of an f32 image into 8-bit class levels (comparisons in f32).
///
/// # Errors
/// Bad thresholds or levels.
pub fn multi_threshold_f32(image: &ImageF32, p: &MultiThreshold) -> Result<ImageU8> {
    p.validate()?;
    let t: Vec<f32> = p.thresholds.iter().map(|&t| t as f32).collect();
    Ok(classify(image, &t, |v| v, &p.class_levels()))
}

/// Otsu's threshold of a histogram of at most 256 bins (OpenCV's `getThreshVal_Otsu_8u`, in its order of
/// f64 operations, including `mu1 *= q1` before the skip of empty classes).
#[must_use]
pub fn otsu_from_histogram(h: &[u32]) -> u8 {
    let total: u64 = h.iter().map(|&c| u64::from(c)).sum();
    if total == 0 {
        return 0;
    }
    let scale = 1.0 / total as f64;
    let mut mu = 0.0;
    for (i, &c) in h.iter().enumerate() {
        mu += i as f64 * f64::from(c);
    }
    mu *= scale;
    let (mut mu1, mut q1) = (0.0_f64, 0.0_f64);
    let (mut max_sigma, mut max_val) = (0.0_f64, 0_u8);
    let eps = f64::from(f32::EPSILON);
    for (i, &c) in h.iter().enumerate() {
        let p_i = f64::from(c) * scale;
        mu1 *= q1;
        q1 += p_i;
        let q2 = 1.0 - q1;
        if q1.min(q2) < eps || q1.max(q2) > 1.0 - eps {
            continue;
        }
        mu1 = (mu1 + i as f64 * p_i) / q1;
        let mu2 = (mu - q1 * mu1) / q2;
        let sigma = q1 * q2 * (mu1 - mu2) * (mu1 - mu2);
        if sigma > max_sigma {
            max_sigma = sigma;
            max_val = i as u8;
        }
    }
    max_val
}

/// Otsu parameters: the binary threshold applied with the computed threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Otsu {
    /// The value above the threshold (binary) or at or below it (inverse).
    pub maxval: f64,
    /// Binary or binary-inverse.
    pub invert: bool,
}

/// Otsu's threshold of a 1-channel 8-bit image.
///
/// # Errors
/// More than one channel.
pub fn otsu_threshold(image: &ImageU8) -> Result<u8> {
    one_channel("otsu", image)?;
    let h = histogram_u8(image);
    Ok(otsu_from_histogram(&h.bins[0]))
}

/// Otsu binarisation of a 1-channel 8-bit image and the threshold used (OpenCV's
/// `threshold(src, 0, maxval, THRESH_BINARY | THRESH_OTSU)`).
///
/// # Errors
/// More than one channel.
pub fn otsu(image: &ImageU8, p: &Otsu) -> Result<(ImageU8, u8)> {
    let t = otsu_threshold(image)?;
    let kind = if p.invert {
        ThresholdType::BinaryInv
    } else {
        ThresholdType::Binary
    };
    let out = threshold_u8(
        image,
        &Threshold {
            thresh: f64::from(t),
            maxval: Some(p.maxval),
            kind,
        },
    )?;
    Ok((out, t))
}

/// The local mean of an adaptive threshold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdaptiveMethod {
    /// Box mean over the block.
    Mean,
    /// Gaussian-weighted mean over the block.
    Gaussian,
}

/// Adaptive threshold parameters (OpenCV's `adaptiveThreshold`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveThreshold {
    /// The local mean.
    pub method: AdaptiveMethod,
    /// Odd block size `>= 3`.
    pub block: u32,
    /// The offset `C` subtracted from the mean.
    pub c: f64,
    /// The value written.
    pub maxval: f64,
    /// Binary-inverse instead of binary.
    pub invert: bool,
}

impl AdaptiveThreshold {
    /// Checks the parameters.
    ///
    /// # Errors
    /// An even block or one below 3, a non-finite `C` or maximum.
    pub fn validate(&self) -> Result<()> {
        check_ksize("adaptive_threshold", "block", self.block, 3)?;
        for (param, v) in [("c", self.c), ("maxval", self.maxval)] {
            if !v.is_finite() {
                return Err(ImageError::BadParam {
                    op: "adaptive_threshold",
                    param,
                    value: v.to_string(),
                    reason: "must be a finite number".into(),
                });
            }
        }
        Ok(())
    }

    /// OpenCV's integer offset: `ceil(C)` for binary, `floor(C)` for inverse.
    #[must_use]
    pub fn delta(&self) -> i32 {
        let d = if self.invert {
            self.c.floor()
        } else {
            self.c.ceil()
        };
        d.clamp(-1024.0, 1024.0) as i32
    }
}

/// The decision of an adaptive threshold for value `v` and local mean `mean`.
#[must_use]
pub fn adaptive_value(v: u8, mean: u8, delta: i32, maxval: u8, invert: bool) -> u8 {
    let d = i32::from(v) - i32::from(mean);
    let on = if invert { d <= -delta } else { d > -delta };
    if on {
        maxval
    } else {
        0
    }
}

/// The 8-bit local mean of an adaptive threshold.
///
/// # Errors
/// Bad parameters.
pub fn adaptive_mean(image: &ImageU8, p: &AdaptiveThreshold) -> Result<ImageU8> {
    p.validate()?;
    match p.method {
        AdaptiveMethod::Mean => box_u8(image, p.block, Border::Replicate),
        AdaptiveMethod::Gaussian => {
            let k = gaussian_kernel_f32(p.block as usize, 0.0);
            let f = image.map(f32::from);
            let blurred = sep_filter_f32(&f, &k, &k, Border::Replicate)?;
            Ok(blurred.map(saturate_u8))
        }
    }
}

/// Adaptive threshold of a 1-channel 8-bit image (OpenCV's `adaptiveThreshold`).
///
/// # Errors
/// Bad parameters or more than one channel.
pub fn adaptive_threshold(image: &ImageU8, p: &AdaptiveThreshold) -> Result<ImageU8> {
    one_channel("adaptive_threshold", image)?;
    let mean = adaptive_mean(image, p)?;
    if p.maxval < 0.0 {
        return Ok(image.map(|_| 0));
    }
    let (delta, m) = (p.delta(), saturate_u8_f64(p.maxval));
    let data = image
        .data()
        .iter()
        .zip(mean.data())
        .map(|(&v, &mu)| adaptive_value(v, mu, delta, m, p.invert))
        .collect();
    Ok(image.with_data(1, data))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Between-class variance of threshold `t` in exact rationals (numerator and denominator
    /// of `(mu_T q1 - s1)^2 / (q1 q2)` scaled by N^3), for the brute-force check.
    fn between_class(h: &[u32], t: usize) -> Option<(u128, u128)> {
        let n: u128 = h.iter().map(|&c| u128::from(c)).sum();
        let s: u128 = h
            .iter()
            .enumerate()
            .map(|(i, &c)| i as u128 * u128::from(c))
            .sum();
        let n1: u128 = h[..=t].iter().map(|&c| u128::from(c)).sum();
        let s1: u128 = h[..=t]
            .iter()
            .enumerate()
            .map(|(i, &c)| i as u128 * u128::from(c))
            .sum();
        let n2 = n - n1;
        if n1 == 0 || n2 == 0 {
            return None;
        }
        // sigma_b N^2 = (S n1 - N s1)^2 / (n1 n2) (up to the constant factor 1/N^2).
        let a = (s * n1).abs_diff(n * s1);
        Some((a * a, n1 * n2))
    }

    proptest! {
        #[test]
        fn otsu_maximises_between_class_variance(counts in proptest::collection::vec(0..50_u32, 256), seed in 0..4_u32) {
            // Histograms with a few non-empty bins have wide plateaus; this checks that every
            // plateau's value is the maximum, which all its thresholds share.
            let mut h = [0_u32; 256];
            for (i, &c) in counts.iter().enumerate() {
                h[i] = if seed == 0 || i as u32 % (seed + 2) == 0 { c } else { 0 };
            }
            let t = usize::from(otsu_from_histogram(&h));
            let best = (0..255).filter_map(|u| between_class(&h, u)).max_by(|a, b| (a.0 * b.1).cmp(&(b.0 * a.1)));
            if let (Some(best), Some(ours)) = (best, between_class(&h, t)) {
                // Equal up to f64 rounding: compare the ratios in f64 with a relative 1e-9.
                let (b, o) = (best.0 as f64 / best.1 as f64, ours.0 as f64 / ours.1 as f64);
                prop_assert!(o >= b * (1.0 - 1e-9), "threshold {t}: {o} < best {b}");
            }
        }

        #[test]
        fn threshold_types_match_their_definitions(v: u8, t in -5.0..260.0_f64, m in 0.0..300.0_f64) {
            let ti = t.floor().clamp(-1.0, 255.0) as i32;
            let mi = m.round().min(255.0) as u8;
            let above = i32::from(v) > ti;
            let tv = ti.clamp(0, 255) as u8;
            let cases = [
                (ThresholdType::Binary, if above { mi } else { 0 }),
                (ThresholdType::BinaryInv, if above { 0 } else { mi }),
                (ThresholdType::Trunc, if above { tv } else { v }),
                (ThresholdType::ToZero, if above { v } else { 0 }),
                (ThresholdType::ToZeroInv, if above { 0 } else { v }),
            ];
            for (kind, expected) in cases {
                let (t8, m8) = threshold_params_u8(&Threshold { thresh: t, maxval: Some(m), kind });
                prop_assert_eq!(threshold_u8_value(v, t8, m8, kind), expected, "{:?}", kind);
            }
        }
    }

    #[test]
    fn otsu_of_two_levels_splits_them() {
        let img = ImageU8::from_fn(16, 16, 1, |x, _, _| if x < 5 { 40 } else { 200 }).unwrap();
        let (out, t) = otsu(
            &img,
            &Otsu {
                maxval: 255.0,
                invert: false,
            },
        )
        .unwrap();
        assert!((40..200).contains(&t));
        assert!(out
            .data()
            .iter()
            .zip(img.data())
            .all(|(&o, &v)| o == if v > t { 255 } else { 0 }));
    }

    #[test]
    fn multi_threshold_classes_and_errors() {
        let img = ImageU8::from_fn(256, 1, 1, |x, _, _| x as u8).unwrap();
        let p = MultiThreshold {
            thresholds: vec![50.0, 120.5, 200.0],
            levels: vec![],
        };
        let out = multi_threshold_u8(&img, &p).unwrap();
        assert_eq!(
            [
                out.get(50, 0, 0),
                out.get(51, 0, 0),
                out.get(120, 0, 0),
                out.get(121, 0, 0),
                out.get(255, 0, 0)
            ],
            [0, 85, 85, 170, 255]
        );
        let bad = MultiThreshold {
            thresholds: vec![9.0, 3.0],
            levels: vec![],
        };
        assert!(multi_threshold_u8(&img, &bad)
            .unwrap_err()
            .to_string()
            .contains("increase"));
    }

    #[test]
    fn adaptive_threshold_finds_dark_text_on_a_gradient() {
        // A dark 3x3 square on a bright horizontal gradient: a global threshold cannot split it
        // from the dark end; the local mean can.
        let img = ImageU8::from_fn(40, 12, 1, |x, y, _| {
            if (18..21).contains(&x) && (4..7).contains(&y) {
                20
            } else {
                (60 + 4 * x) as u8
            }
        })
        .unwrap();
        for method in [AdaptiveMethod::Mean, AdaptiveMethod::Gaussian] {
            let p = AdaptiveThreshold {
                method,
                block: 7,
                c: 5.0,
                maxval: 255.0,
                invert: true,
            };
            let out = adaptive_threshold(&img, &p).unwrap();
            for y in 0..12 {
                for x in 0..40 {
                    let dark = (18..21).contains(&x) && (4..7).contains(&y);
                    assert_eq!(out.get(x, y, 0) == 255, dark, "{method:?} ({x}, {y})");
                }
            }
        }
        let p = AdaptiveThreshold {
            method: AdaptiveMethod::Mean,
            block: 4,
            c: 0.0,
            maxval: 255.0,
            invert: false,
        };
        assert!(adaptive_threshold(&img, &p)
            .unwrap_err()
            .to_string()
            .contains("block=4"));
    }
}
