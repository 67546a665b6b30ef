//! Noise for tests and demos (course I.2.1: the defects denoising removes): additive Gaussian
//! noise and salt-and-pepper, from a seed, the same on every run and on CPU and GPU.
//!
//! Random numbers are a counter-based hash: sample `i` (pixel index times channels plus the
//! channel for Gaussian noise, the pixel index for salt-and-pepper) draws
//! `u = lowbias32(i ^ lowbias32(seed_lo ^ lowbias32(seed_hi ^ stream)))` with Chris Wellons'
//! `lowbias32` integer hash, so no state passes between pixels and any pixel can be computed
//! alone (on the GPU, in any order).
//!
//! - Gaussian: `z = table[u >> 16]` with `table[k] = Phi^-1((k + 1/2) / 65536)` (the standard
//!   normal quantile by Acklam's rational approximation, relative error below `1.2e-9`, in f64
//!   then rounded to f32; tails end near 4.3 sigma), and `v' = v + (mean + sigma z)` in f32,
//!   saturated and rounded half to even for 8-bit images. A table keeps the GPU bit-equal to
//!   the CPU (no transcendental functions on the device).
//! - Salt-and-pepper with `amount` `p`: `u < p/2 2^32` gives pepper (0), else `u < p 2^32`
//!   salt (255 for 8-bit, 1.0 for f32), on all channels of the pixel.

use super::error::{ImageError, Result};
use super::types::{saturate_u8, Image, ImageF32, ImageU8, Sample};

/// Size of the Gaussian quantile table.
pub const GAUSS_TABLE: usize = 65536;

/// The kind of noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoiseKind {
    /// Additive Gaussian noise.
    Gaussian {
        /// Mean (image units: grey levels for 8-bit).
        mean: f64,
        /// Standard deviation (`>= 0`).
        sigma: f64,
    },
    /// Salt-and-pepper with probability `amount` in `[0, 1]` per pixel.
    SaltPepper {
        /// Fraction of pixels changed.
        amount: f64,
    },
}

/// Noise parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// What noise.
    pub kind: NoiseKind,
    /// The seed.
    pub seed: u64,
}

impl Noise {
    /// Checks the parameters.
    ///
    /// # Errors
    /// A negative or non-finite sigma, a non-finite mean, an amount outside `[0, 1]`.
    pub fn validate(&self) -> Result<()> {
        let bad = |param, v: f64, reason: &str| ImageError::BadParam {
            op: "noise",
            param,
            value: v.to_string(),
            reason: reason.into(),
        };
        match self.kind {
            NoiseKind::Gaussian { mean, sigma } => {
                if !(sigma >= 0.0) || !sigma.is_finite() {
                    return Err(bad("sigma", sigma, "must be a finite number >= 0"));
                }
                if !mean.is_finite() {
                    return Err(bad("mean", mean, "must be a finite number"));
                }
            }
            NoiseKind::SaltPepper { amount } => {
                if !(0.0..=1.0).contains(&amount) {
                    return Err(bad("amount", amount, "must be in [0, 1]"));
                }
            }
        }
        Ok(())
    }
}

/// Chris Wellons' `lowbias32` integer hash.
#[must_use]
pub fn lowbias32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// The per-seed key of a stream (0 Gaussian, 1 salt-and-pepper).
#[must_use]
pub fn seed_key(seed: u64, stream: u32) -> u32 {
    lowbias32((seed as u32) ^ lowbias32(((seed >> 32) as u32) ^ stream))
}

/// The random word of sample `index` under `key`.
#[must_use]
pub fn random_u32(key: u32, index: u32) -> u32 {
    lowbias32(index ^ key)
}

/// Acklam's approximation of the standard normal quantile `Phi^-1(p)`, `0 < p < 1`.
#[must_use]
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The Gaussian quantile table (`GAUSS_TABLE` f32 values).
#[must_use]
pub fn gauss_table() -> Vec<f32> {
    (0..GAUSS_TABLE)
        .map(|k| normal_quantile((k as f64 + 0.5) / GAUSS_TABLE as f64) as f32)
        .collect()
}

/// The salt-and-pepper thresholds `(pepper, salt)` on a 32-bit word, as `u64` in `[0, 2^32]`.
#[must_use]
pub fn salt_pepper_thresholds(amount: f64) -> (u64, u64) {
    let scale = 4_294_967_296.0;
    (
        (amount * 0.5 * scale).floor() as u64,
        (amount * scale).floor() as u64,
    )
}

/// Checks that sample indices fit in 32 bits.
fn check_size<T: Sample>(image: &Image<T>) -> Result<()> {
    if image.data().len() > u32::MAX as usize {
        return Err(ImageError::Unsupported {
            op: "noise",
            reason: format!("{} samples; at most 2^32 - 1", image.data().len()),
        });
    }
    Ok(())
}

/// Noise added to a sample type: `add(v, n)` for Gaussian noise, `salt` and `pepper` values.
fn apply<T: Sample>(
    image: &Image<T>,
    p: &Noise,
    add: impl Fn(T, f32) -> T,
    salt: T,
    pepper: T,
) -> Result<Image<T>> {
    p.validate()?;
    check_size(image)?;
    let c = image.channels() as usize;
    let data = match p.kind {
        NoiseKind::Gaussian { mean, sigma } => {
            let table = gauss_table();
            let key = seed_key(p.seed, 0);
            let (mean, sigma) = (mean as f32, sigma as f32);
            image
                .data()
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    let z = table[(random_u32(key, i as u32) >> 16) as usize];
                    add(v, mean + sigma * z)
                })
                .collect()
        }
        NoiseKind::SaltPepper { amount } => {
            let key = seed_key(p.seed, 1);
            let (tp, ts) = salt_pepper_thresholds(amount);
            image
                .data()
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    let u = u64::from(random_u32(key, (i / c) as u32));
                    if u < tp {
                        pepper
                    } else if u < ts {
                        salt
                    } else {
                        v
                    }
                })
                .collect()
        }
    };
    Ok(image.with_data(image.channels(), data))
}

/// Noise on an 8-bit image.
///
/// # Errors
/// Bad parameters or more than 2^32 - 1 samples.
pub fn noise_u8(image: &ImageU8, p: &Noise) -> Result<ImageU8> {
    apply(image, p, |v, n| saturate_u8(f32::from(v) + n), 255, 0)
}

/// Noise on an f32 image.
///
/// # Errors
/// Bad parameters or more than 2^32 - 1 samples.
pub fn noise_f32(image: &ImageF32, p: &Noise) -> Result<ImageF32> {
    apply(image, p, |v, n| v + n, 1.0, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_matches_known_values() {
        assert!(normal_quantile(0.5).abs() < 1e-12);
        assert!((normal_quantile(0.975) - 1.959963984540054).abs() < 1e-8);
        assert!((normal_quantile(0.001) + 3.090232306167814).abs() < 1e-8);
    }

    #[test]
    fn gaussian_noise_has_the_asked_moments_and_is_deterministic() {
        let img = ImageF32::filled(256, 256, 1, 0.0).unwrap();
        let p = Noise {
            kind: NoiseKind::Gaussian {
                mean: 0.25,
                sigma: 2.0,
            },
            seed: 7,
        };
        let a = noise_f32(&img, &p).unwrap();
        assert_eq!(a, noise_f32(&img, &p).unwrap());
        let n = a.data().len() as f64;
        let mean = a.data().iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let var = a
            .data()
            .iter()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / n;
        // Standard errors: sigma / sqrt(n) = 0.008 for the mean, about 0.011 for the variance.
        assert!((mean - 0.25).abs() < 0.04, "{mean}");
        assert!((var - 4.0).abs() < 0.1, "{var}");
        let b = noise_f32(&img, &Noise { seed: 8, ..p }).unwrap();
        assert_ne!(a, b);
    }

    #[test]
    fn salt_and_pepper_changes_the_asked_fraction() {
        let img = ImageU8::filled(200, 200, 3, 100).unwrap();
        let out = noise_u8(
            &img,
            &Noise {
                kind: NoiseKind::SaltPepper { amount: 0.1 },
                seed: 1,
            },
        )
        .unwrap();
        let px: Vec<&[u8]> = out.data().chunks_exact(3).collect();
        let salt = px.iter().filter(|p| p == &&[255, 255, 255]).count() as f64 / px.len() as f64;
        let pepper = px.iter().filter(|p| p == &&[0, 0, 0]).count() as f64 / px.len() as f64;
        assert!(
            (salt - 0.05).abs() < 0.005 && (pepper - 0.05).abs() < 0.005,
            "{salt} {pepper}"
        );
        assert!(px
            .iter()
            .all(|p| p == &[255, 255, 255] || p == &[0, 0, 0] || p == &[100, 100, 100]));
        assert!(noise_u8(
            &img,
            &Noise {
                kind: NoiseKind::SaltPepper { amount: 1.5 },
                seed: 1
            }
        )
        .is_err());
    }
}
