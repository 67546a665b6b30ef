//! Comparison of two imsynth framebuffers (`imsynth diff`, the reference check): per channel
//! error metrics, a pass/fail against per-channel tolerances, and a heat map.
//!
//! # Float channels (`R G B A Z normal.X normal.Y normal.Z`)
//! For a pixel with values `a` (first image) and `b` (second, the reference):
//! - the *error* is `0` when `a == b` (this includes `+inf == +inf`, the depth of a background
//!   pixel in both) or both are NaN; `+inf` when exactly one is non-finite, or they are
//!   infinities of opposite sign (a *non-finite mismatch*, e.g. NaN against a number); else
//!   `|a - b|` computed in `f64`;
//! - the pixel is *over tolerance* `t` when the error exceeds `t * max(1, |b|)` (absolute below
//!   magnitude 1, relative above: colour and normals in [0, 1] are compared absolutely, depth
//!   relatively) — a non-finite mismatch always is.
//!
//! Over the `n` pixels that are not non-finite mismatches: mean absolute error
//! `MAE = sum(e) / n`, `RMSE = sqrt(sum(e^2) / n)`, and `PSNR = 10 log10(peak^2 / RMSE^2)` dB
//! with `peak` 1 for `R G B A`, 2 for the normal components (range [-1, 1]) and the range
//! `max - min` of the finite `Z` values of both images for `Z` (1 if that range is 0). PSNR
//! is `None` when the RMSE is 0 (identical) or `n` is 0. The maximum error and its first pixel
//! (row-major) include the non-finite mismatches (the maximum is then `+inf`).
//!
//! # Integer channels (`id prim`)
//! Compared exactly: the number and share of differing pixels and the first one (row-major),
//! with both values. They have no tolerance.
//!
//! # Heat map
//! Per pixel, the largest error over the chosen float channels (`R`) and a `differs` mask (1
//! where any chosen channel is over its tolerance or an integer channel differs), written as
//! an EXR with the channels `R` (f32) and `differs` (u32), and as an sRGB PNG for people (see
//! [`heat_map_png_colors`]).

use std::path::Path;

use exr::image::{AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer};
use exr::meta::attribute::Text;
use exr::meta::header::LayerAttributes;
use exr::prelude::traits::*;
use exr::prelude::SmallVec;
use imsynth_kernel::framebuffer::Framebuffer;
use serde::Serialize;

use crate::error::{FileError, ImageIoError};
use crate::io::atomic_write::write_atomically;
use crate::io::png::write_png;

/// Default tolerance of every float channel for `imsynth diff`.
pub const DEFAULT_TOLERANCE: f64 = 1e-5;

/// One channel of an imsynth framebuffer / EXR file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Channel {
    /// Linear red.
    R,
    /// Linear green.
    G,
    /// Linear blue.
    B,
    /// Alpha.
    A,
    /// View-space depth, `+inf` where nothing is hit.
    Z,
    /// World normal x.
    NormalX,
    /// World normal y.
    NormalY,
    /// World normal z.
    NormalZ,
    /// Object index + 1 (u32).
    Id,
    /// Triangle index + 1 (u32).
    Prim,
}

impl Channel {
    /// Every channel, in the order of the EXR module's table.
    pub const ALL: [Self; 10] = [
        Self::R,
        Self::G,
        Self::B,
        Self::A,
        Self::Z,
        Self::NormalX,
        Self::NormalY,
        Self::NormalZ,
        Self::Id,
        Self::Prim,
    ];

    /// The EXR channel name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::R => "R",
            Self::G => "G",
            Self::B => "B",
            Self::A => "A",
            Self::Z => "Z",
            Self::NormalX => "normal.X",
            Self::NormalY => "normal.Y",
            Self::NormalZ => "normal.Z",
            Self::Id => "id",
            Self::Prim => "prim",
        }
    }

    /// The channel named `name` (an EXR channel name, ASCII case ignored).
    #[must_use]
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(name))
    }

    /// Whether the channel holds floats (else u32).
    #[must_use]
    pub fn is_float(self) -> bool {
        !matches!(self, Self::Id | Self::Prim)
    }

    /// Index among the eight float channels (`None` for `id`, `prim`).
    fn float_index(self) -> Option<usize> {
        Self::ALL[..8].iter().position(|&c| c == self)
    }

    /// The float sample of pixel `i` (0 for integer channels).
    fn float(self, fb: &Framebuffer, i: usize) -> f32 {
        match self {
            Self::R => fb.color[i][0],
            Self::G => fb.color[i][1],
            Self::B => fb.color[i][2],
            Self::A => fb.color[i][3],
            Self::Z => fb.depth[i],
            Self::NormalX => fb.normal[i][0],
            Self::NormalY => fb.normal[i][1],
            Self::NormalZ => fb.normal[i][2],
            Self::Id | Self::Prim => 0.0,
        }
    }

    /// The integer channel's samples (empty for float channels).
    fn uints(self, fb: &Framebuffer) -> &[u32] {
        match self {
            Self::Id => &fb.id,
            Self::Prim => &fb.prim,
            _ => &[],
        }
    }
}

impl std::fmt::Display for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The float channels a tolerance name stands for: a float channel's name, `color` (or
/// `colour`: R G B A), `normal` (the three normal components) or `all` (every float channel),
/// ASCII case ignored; `None` for an unknown name or an integer channel.
#[must_use]
pub fn tolerance_channels(name: &str) -> Option<Vec<Channel>> {
    let floats = Channel::ALL.into_iter().filter(|c| c.is_float());
    match name.trim().to_ascii_lowercase().as_str() {
        "all" => Some(floats.collect()),
        "color" | "colour" => Some(floats.take(4).collect()),
        "normal" => Some(floats.skip(5).collect()),
        _ => Channel::parse(name.trim())
            .filter(|c| c.is_float())
            .map(|c| vec![c]),
    }
}

/// A tolerance that is not a finite number `>= 0`, or one given to an integer channel.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("tolerance of {channel}: {reason}")]
pub struct ToleranceError {
    /// The channel.
    pub channel: Channel,
    /// What is wrong.
    pub reason: String,
}

/// The tolerance of each float channel (integer channels are always exact).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances([f64; 8]);

impl Default for Tolerances {
    /// [`DEFAULT_TOLERANCE`] everywhere.
    fn default() -> Self {
        Self::uniform(DEFAULT_TOLERANCE)
    }
}

impl Tolerances {
    /// The same tolerance `t` for every float channel (not checked).
    #[must_use]
    pub const fn uniform(t: f64) -> Self {
        Self([t; 8])
    }

    /// The tolerance of `channel`; `None` for the exact integer channels.
    #[must_use]
    pub fn get(&self, channel: Channel) -> Option<f64> {
        channel.float_index().map(|i| self.0[i])
    }

    /// Sets the tolerance of float channel `channel` to `t`.
    ///
    /// # Errors
    /// `channel` is an integer channel, or `t` is not finite and `>= 0`.
    pub fn set(&mut self, channel: Channel, t: f64) -> Result<(), ToleranceError> {
        let bad = |reason: &str| ToleranceError {
            channel,
            reason: reason.into(),
        };
        let i = channel
            .float_index()
            .ok_or_else(|| bad("integer channels are compared exactly"))?;
        if !(t.is_finite() && t >= 0.0) {
            return Err(bad(&format!("must be a finite number >= 0, got {t}")));
        }
        self.0[i] = t;
        Ok(())
    }
}

/// The error between samples `a` and `b` (module docs): 0 when equal or both NaN, `+inf` for
/// a non-finite mismatch, else `|a - b|` in f64.
#[must_use]
pub fn sample_error(a: f32, b: f32) -> f64 {
    if a == b || (a.is_nan() && b.is_nan()) {
        0.0
    } else if !(a.is_finite() && b.is_finite()) {
        f64::INFINITY
    } else {
        (f64::from(a) - f64::from(b)).abs()
    }
}

/// Whether error `e` against reference value `b` is over tolerance `t`:
/// `e > t * max(1, |b|)` (a non-finite error always is).
#[must_use]
pub fn over_tolerance(e: f64, b: f32, t: f64) -> bool {
    let scale = f64::from(b.abs()).max(1.0);
    e.is_infinite() || e > t * if scale.is_finite() { scale } else { 1.0 }
}

/// A pixel position, column `x`, row `y` (row 0 on top).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Pixel {
    /// Column.
    pub x: u32,
    /// Row.
    pub y: u32,
}

/// Metrics of one float channel (module docs). In JSON, infinite numbers are `null`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FloatStats {
    /// The tolerance used.
    pub tolerance: f64,
    /// Mean absolute error over the pixels without a non-finite mismatch.
    pub mean_abs: f64,
    /// Root mean square error over the same pixels.
    pub rmse: f64,
    /// The PSNR peak (1 colour, 2 normals, Z's finite range).
    pub peak: f64,
    /// `10 log10(peak^2 / rmse^2)`; `None` when the RMSE is 0 or nothing was compared.
    pub psnr_db: Option<f64>,
    /// Largest error (`+inf` with a non-finite mismatch).
    pub max_abs: f64,
    /// First pixel with the largest error; `None` when every error is 0.
    pub max_at: Option<Pixel>,
    /// Pixels over the tolerance.
    pub over_tolerance: u64,
    /// `over_tolerance` / pixel count.
    pub over_share: f64,
    /// Pixels where exactly one value is finite (or infinities of opposite sign).
    pub non_finite_mismatches: u64,
}

/// The first differing pixel of an integer channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct FirstDifference {
    /// Where.
    pub at: Pixel,
    /// Value in the first image.
    pub a: u32,
    /// Value in the second image.
    pub b: u32,
}

/// Metrics of one integer channel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UintStats {
    /// Pixels whose values differ.
    pub differing: u64,
    /// `differing` / pixel count.
    pub differing_share: f64,
    /// The first differing pixel (row-major).
    pub first: Option<FirstDifference>,
}

/// The metrics of a channel, by kind (JSON: the fields with `"kind": "float"` or `"uint"`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum ChannelStats {
    /// A float channel.
    Float(FloatStats),
    /// An integer channel.
    Uint(UintStats),
}

/// One channel's comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelDiff {
    /// The channel.
    pub channel: Channel,
    /// Its metrics.
    pub stats: ChannelStats,
}

impl ChannelDiff {
    /// Whether the channel is within tolerance: no pixel over it (float), no differing pixel
    /// (integer).
    #[must_use]
    pub fn passes(&self) -> bool {
        match &self.stats {
            ChannelStats::Float(f) => f.over_tolerance == 0,
            ChannelStats::Uint(u) => u.differing == 0,
        }
    }
}

/// The comparison of two framebuffers of the same size.
#[derive(Clone, Debug, PartialEq)]
pub struct Diff {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The compared channels, in the order asked for.
    pub channels: Vec<ChannelDiff>,
}

impl Diff {
    /// Whether every channel passes.
    #[must_use]
    pub fn within_tolerance(&self) -> bool {
        self.channels.iter().all(ChannelDiff::passes)
    }
}

/// Two images that cannot be compared pixel by pixel.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the images differ in size: {}x{} and {}x{}", a.0, a.1, b.0, b.1)]
pub struct ShapeMismatch {
    /// First image's width and height.
    pub a: (u32, u32),
    /// Second image's.
    pub b: (u32, u32),
}

/// Checks `a` and `b` have the same size; returns the pixel count.
fn same_shape(a: &Framebuffer, b: &Framebuffer) -> Result<usize, ShapeMismatch> {
    let n = a.width as usize * a.height as usize;
    let consistent = |f: &Framebuffer| {
        [
            f.color.len(),
            f.depth.len(),
            f.normal.len(),
            f.id.len(),
            f.prim.len(),
        ]
        .iter()
        .all(|&l| l == n)
    };
    if (a.width, a.height) != (b.width, b.height) || !consistent(a) || !consistent(b) {
        return Err(ShapeMismatch {
            a: (a.width, a.height),
            b: (b.width, b.height),
        });
    }
    Ok(n)
}

/// `i` as a pixel of a `width`-wide image.
fn pixel(i: usize, width: u32) -> Pixel {
    let w = width.max(1) as usize;
    Pixel {
        x: (i % w) as u32,
        y: (i / w) as u32,
    }
}

/// PSNR peak of `channel` (module docs).
fn peak(channel: Channel, a: &Framebuffer, b: &Framebuffer) -> f64 {
    match channel {
        Channel::NormalX | Channel::NormalY | Channel::NormalZ => 2.0,
        Channel::Z => {
            let finite = a.depth.iter().chain(&b.depth).filter(|z| z.is_finite());
            let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &z| {
                (lo.min(f64::from(z)), hi.max(f64::from(z)))
            });
            if hi > lo {
                hi - lo
            } else {
                1.0
            }
        }
        _ => 1.0,
    }
}

fn float_stats(channel: Channel, a: &Framebuffer, b: &Framebuffer, t: f64) -> FloatStats {
    let n = a.len();
    let (mut sum, mut sum_sq, mut counted) = (0.0, 0.0, 0_u64);
    let (mut max_abs, mut max_at) = (0.0_f64, None);
    let (mut over, mut non_finite) = (0_u64, 0_u64);
    for i in 0..n {
        let bv = channel.float(b, i);
        let e = sample_error(channel.float(a, i), bv);
        if e.is_infinite() {
            non_finite += 1;
        } else {
            sum += e;
            sum_sq += e * e;
            counted += 1;
        }
        if e > max_abs {
            max_abs = e;
            max_at = Some(pixel(i, a.width));
        }
        if over_tolerance(e, bv, t) {
            over += 1;
        }
    }
    let mean = |s: f64| if counted > 0 { s / counted as f64 } else { 0.0 };
    let rmse = mean(sum_sq).sqrt();
    let peak = peak(channel, a, b);
    let psnr_db = (rmse > 0.0).then(|| 10.0 * (peak * peak / (rmse * rmse)).log10());
    FloatStats {
        tolerance: t,
        mean_abs: mean(sum),
        rmse,
        peak,
        psnr_db,
        max_abs,
        max_at,
        over_tolerance: over,
        over_share: over as f64 / n.max(1) as f64,
        non_finite_mismatches: non_finite,
    }
}

fn uint_stats(channel: Channel, a: &Framebuffer, b: &Framebuffer) -> UintStats {
    let (va, vb) = (channel.uints(a), channel.uints(b));
    let mut differing = 0_u64;
    let mut first = None;
    for (i, (&x, &y)) in va.iter().zip(vb).enumerate() {
        if x != y {
            differing += 1;
            first.get_or_insert(FirstDifference {
                at: pixel(i, a.width),
                a: x,
                b: y,
            });
        }
    }
    UintStats {
        differing,
        differing_share: differing as f64 / va.len().max(1) as f64,
        first,
    }
}

/// Compares `channels` of `a` against the reference `b` (module docs).
///
/// # Errors
/// The images differ in size.
pub fn compare(
    a: &Framebuffer,
    b: &Framebuffer,
    channels: &[Channel],
    tolerances: &Tolerances,
) -> Result<Diff, ShapeMismatch> {
    same_shape(a, b)?;
    let channels = channels
        .iter()
        .map(|&channel| ChannelDiff {
            channel,
            stats: match tolerances.get(channel) {
                Some(t) => ChannelStats::Float(float_stats(channel, a, b, t)),
                None => ChannelStats::Uint(uint_stats(channel, a, b)),
            },
        })
        .collect();
    Ok(Diff {
        width: a.width,
        height: a.height,
        channels,
    })
}

/// Per-pixel error image (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct HeatMap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Largest error over the chosen float channels (`+inf` for a non-finite mismatch).
    pub error: Vec<f32>,
    /// 1 where a chosen channel is over tolerance or differs, else 0.
    pub differs: Vec<u32>,
}

/// The heat map of `channels` of `a` against `b`.
///
/// # Errors
/// The images differ in size.
pub fn heat_map(
    a: &Framebuffer,
    b: &Framebuffer,
    channels: &[Channel],
    tolerances: &Tolerances,
) -> Result<HeatMap, ShapeMismatch> {
    let n = same_shape(a, b)?;
    let mut error = vec![0.0_f32; n];
    let mut differs = vec![0_u32; n];
    for &channel in channels {
        for i in 0..n {
            let over = match tolerances.get(channel) {
                Some(t) => {
                    let bv = channel.float(b, i);
                    let e = sample_error(channel.float(a, i), bv);
                    error[i] = error[i].max(e as f32);
                    over_tolerance(e, bv, t)
                }
                None => channel.uints(a)[i] != channel.uints(b)[i],
            };
            differs[i] |= u32::from(over);
        }
    }
    Ok(HeatMap {
        width: a.width,
        height: a.height,
        error,
        differs,
    })
}

/// Writes `heat` as an EXR with channels `R` (f32 error) and `differs` (u32), ZIP
/// compressed, atomically.
///
/// # Errors
/// [`ImageIoError::File`] when the file cannot be written, [`ImageIoError::Encode`] for an
/// encoder failure.
pub fn write_heat_map_exr(path: &Path, heat: &HeatMap) -> Result<(), ImageIoError> {
    let encode = |reason: String| ImageIoError::Encode {
        path: path.to_path_buf(),
        reason,
    };
    // pLinear off (OpenEXR's default), as in `exr_io`.
    let channel = |name: &str, sample_data| AnyChannel {
        name: Text::from(name),
        sample_data,
        quantize_linearly: false,
        sampling: exr::math::Vec2(1, 1),
    };
    let mut channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    channels.push(channel("R", FlatSamples::F32(heat.error.clone())));
    channels.push(channel("differs", FlatSamples::U32(heat.differs.clone())));
    let size = (heat.width as usize, heat.height as usize);
    let layer = Layer::new(
        size,
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    );
    let image = Image::from_layer(layer);
    write_atomically(path, |writer| {
        image.write().to_buffered(writer).map_err(|e| match e {
            exr::error::Error::Io(source) => FileError::on("write", path)(source).into(),
            other => encode(other.to_string()),
        })
    })
}

/// The linear colours of the PNG heat map: black where every error is 0, dark blue
/// `(0, 0, 0.05)` where the pixel differs but within tolerance, magenta `(1, 0, 1)` where
/// only an integer channel differs, white where a non-finite mismatch makes the error
/// infinite, and otherwise, over tolerance, red to yellow `(1, s, 0)` with
/// `s = error / largest finite error`.
#[must_use]
pub fn heat_map_png_colors(heat: &HeatMap) -> Vec<[f32; 4]> {
    let largest = heat
        .error
        .iter()
        .copied()
        .filter(|e| e.is_finite())
        .fold(0.0_f32, f32::max);
    heat.error
        .iter()
        .zip(&heat.differs)
        .map(|(&e, &d)| {
            if d == 0 {
                if e == 0.0 {
                    [0.0, 0.0, 0.0, 1.0]
                } else {
                    [0.0, 0.0, 0.05, 1.0]
                }
            } else if e == 0.0 {
                [1.0, 0.0, 1.0, 1.0]
            } else if e.is_infinite() {
                [1.0, 1.0, 1.0, 1.0]
            } else {
                [1.0, if largest > 0.0 { e / largest } else { 1.0 }, 0.0, 1.0]
            }
        })
        .collect()
}

/// Writes the PNG heat map ([`heat_map_png_colors`], sRGB encoded) atomically.
///
/// # Errors
/// As [`write_png`].
pub fn write_heat_map_png(path: &Path, heat: &HeatMap) -> Result<(), ImageIoError> {
    let mut fb = Framebuffer::new(heat.width, heat.height, [0.0, 0.0, 0.0, 1.0]);
    fb.color = heat_map_png_colors(heat);
    write_png(path, &fb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn image(w: u32, h: u32) -> Framebuffer {
        let mut fb = Framebuffer::new(w, h, [0.2, 0.4, 0.6, 1.0]);
        for (i, z) in fb.depth.iter_mut().enumerate() {
            *z = if i % 3 == 0 {
                f32::INFINITY
            } else {
                1.0 + i as f32
            };
        }
        fb
    }

    #[test]
    fn identical_images_pass_with_zero_error_and_no_psnr() {
        let a = image(5, 4);
        let d = compare(&a, &a, &Channel::ALL, &Tolerances::default()).unwrap();
        assert!(d.within_tolerance());
        for c in &d.channels {
            if let ChannelStats::Float(f) = &c.stats {
                assert_eq!((f.max_abs, f.max_at, f.psnr_db), (0.0, None, None));
            }
        }
    }

    #[test]
    fn infinities_equal_nan_against_number_differs() {
        assert_eq!(sample_error(f32::INFINITY, f32::INFINITY), 0.0);
        assert_eq!(sample_error(f32::NAN, f32::NAN), 0.0);
        assert_eq!(sample_error(f32::NAN, 1.0), f64::INFINITY);
        assert_eq!(sample_error(f32::INFINITY, 1.0), f64::INFINITY);
        assert_eq!(
            sample_error(f32::INFINITY, f32::NEG_INFINITY),
            f64::INFINITY
        );
        assert!(over_tolerance(f64::INFINITY, 1.0, 1.0));
    }

    #[test]
    fn integer_difference_reports_first_pixel() {
        let a = image(6, 3);
        let mut b = a.clone();
        b.id[2 * 6 + 4] += 1;
        b.id[2 * 6 + 5] += 1;
        let d = compare(
            &a,
            &b,
            &[Channel::Id, Channel::Prim],
            &Tolerances::default(),
        )
        .unwrap();
        assert!(!d.within_tolerance());
        let ChannelStats::Uint(u) = &d.channels[0].stats else {
            panic!("id is an integer channel")
        };
        assert_eq!(u.differing, 2);
        assert_eq!(
            u.first,
            Some(FirstDifference {
                at: Pixel { x: 4, y: 2 },
                a: 0,
                b: 1
            })
        );
        assert!(d.channels[1].passes());
    }

    #[test]
    fn depth_tolerance_is_relative_above_one() {
        assert!(!over_tolerance(5e-4, 100.0, 1e-5));
        assert!(over_tolerance(2e-3, 100.0, 1e-5));
        assert!(over_tolerance(2e-5, 0.5, 1e-5));
    }

    #[test]
    fn psnr_of_known_error() {
        let a = image(4, 4);
        let mut b = a.clone();
        for c in &mut b.color {
            c[0] += 0.1;
        }
        let d = compare(&a, &b, &[Channel::R], &Tolerances::default()).unwrap();
        let ChannelStats::Float(f) = &d.channels[0].stats else {
            panic!()
        };
        // Every error 0.1 (up to f32 rounding): RMSE 0.1, PSNR 20 dB.
        assert!((f.rmse - 0.1).abs() < 1e-6, "{}", f.rmse);
        assert!((f.psnr_db.unwrap() - 20.0).abs() < 1e-4);
        assert_eq!(f.over_tolerance, 16);
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let e = compare(
            &image(2, 2),
            &image(3, 2),
            &Channel::ALL,
            &Tolerances::default(),
        );
        assert_eq!(
            e.unwrap_err().to_string(),
            "the images differ in size: 2x2 and 3x2"
        );
    }

    #[test]
    fn tolerances_refuse_integer_channels_and_bad_values() {
        let mut t = Tolerances::default();
        assert!(t.set(Channel::Id, 0.0).is_err());
        assert!(t.set(Channel::R, -1.0).is_err());
        assert!(t.set(Channel::R, f64::NAN).is_err());
        t.set(Channel::Z, 0.5).unwrap();
        assert_eq!((t.get(Channel::Z), t.get(Channel::Prim)), (Some(0.5), None));
    }

    #[test]
    fn tolerance_names_cover_groups_and_float_channels() {
        assert_eq!(tolerance_channels("all").unwrap().len(), 8);
        assert_eq!(
            tolerance_channels("Colour").unwrap(),
            [Channel::R, Channel::G, Channel::B, Channel::A]
        );
        assert_eq!(
            tolerance_channels("normal").unwrap(),
            [Channel::NormalX, Channel::NormalY, Channel::NormalZ]
        );
        assert_eq!(tolerance_channels("z").unwrap(), [Channel::Z]);
        assert_eq!(tolerance_channels("id"), None);
        assert_eq!(tolerance_channels("W"), None);
    }

    #[test]
    fn channel_names_round_trip() {
        for c in Channel::ALL {
            assert_eq!(Channel::parse(c.name()), Some(c));
        }
        assert_eq!(Channel::parse("NORMAL.x"), Some(Channel::NormalX));
        assert_eq!(Channel::parse("X"), None);
    }

    proptest! {
        /// The heat map's error is the largest channel error and `differs` agrees with the
        /// per-channel over-tolerance counts.
        #[test]
        fn heat_map_agrees_with_channel_metrics(
            deltas in proptest::collection::vec((0usize..12, 0usize..3, -1e-3f32..1e-3), 0..8),
        ) {
            let a = image(4, 3);
            let mut b = a.clone();
            for &(i, c, d) in &deltas {
                b.color[i][c] += d;
            }
            let channels = [Channel::R, Channel::G, Channel::B];
            let t = Tolerances::uniform(2e-4);
            let heat = heat_map(&a, &b, &channels, &t).unwrap();
            let diff = compare(&a, &b, &channels, &t).unwrap();
            let max_channel = diff.channels.iter().map(|c| match &c.stats {
                ChannelStats::Float(f) => f.max_abs,
                ChannelStats::Uint(_) => 0.0,
            }).fold(0.0, f64::max);
            let max_heat = heat.error.iter().copied().fold(0.0f32, f32::max);
            prop_assert_eq!(f64::from(max_heat), f64::from(max_channel as f32));
            let any_over = heat.differs.iter().any(|&d| d != 0);
            prop_assert_eq!(any_over, !diff.within_tolerance());
        }
    }
}
