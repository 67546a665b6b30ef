//! Contour detection (course I.2.1.4): Sobel 3x3 gradients (dx, dy, L1 or L2 magnitude,
//! direction), the Laplacian (4- and 8-neighbour) and Canny's detector, as OpenCV 4 computes
//! them (`Sobel`, `Laplacian(ksize=1)` / `filter2D`, `Canny`).
//!
//! - Sobel: `dx = (p[x+1,y-1] - p[x-1,y-1]) + 2 (p[x+1,y] - p[x-1,y]) + (p[x+1,y+1] -
//!   p[x-1,y+1])` (the separable `[-1 0 1] x [1 2 1]`), `dy` likewise across rows; integers for
//!   8-bit input (OpenCV's `CV_16S`), f32 sums in this order for f32 input.
//! - Laplacian: 4-neighbour `p[x-1] + p[x+1] + p[y-1] + p[y+1] - 4p` (OpenCV's `Laplacian`
//!   with `ksize = 1`), 8-neighbour `sum of the 8 neighbours - 8p` (`filter2D` with that kernel).
//! - 8-bit output is `saturate(|v|)` (OpenCV's `convertScaleAbs`); the L2 magnitude is rounded
//!   exactly (`round(sqrt(dx^2 + dy^2))`, no ties for integers); f32 output keeps the sign.
//!   Direction is `atan2(dy, dx)` in degrees in `[0, 360)` (f32 only; OpenCV's `phase` uses a
//!   polynomial `fastAtan2` good to about 0.3 degrees, ours is the f32 `atan2`).
//! - Canny (bit-equal to OpenCV on 8-bit input): Sobel with `BORDER_REPLICATE`, magnitude
//!   `|dx| + |dy|` or (`l2`) `dx^2 + dy^2` against squared thresholds, thresholds floored
//!   (`m > floor(low)`), non-maximum suppression in four sectors with OpenCV's fixed-point
//!   tangent test (`|dy| 2^15 < |dx| 13573` is "horizontal", `> |dx| (13573 + 2^16)` is
//!   "vertical", otherwise diagonal with the neighbours chosen by the sign of `dx dy`) and its
//!   asymmetric comparisons (`m > one side, m >= the other`; strict on both diagonals), the
//!   magnitude outside the image 0; then hysteresis: a pixel is an edge when it passes the
//!   suppression with `m > low` and is 8-connected through such pixels to one with `m > high`.
//!   Output 255 on edges, 0 elsewhere. f32 input (our extension, for depth images) runs the
//!   same steps in f32 with the tangent test `|dy| < |dx| 13573/2^15`.

use super::error::{ImageError, Result};
use super::types::{saturate_u8_i32, Border, Image, ImageF32, ImageU8, Sample};

/// What a Sobel operation outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SobelOutput {
    /// The x derivative.
    Dx,
    /// The y derivative (y down).
    Dy,
    /// The magnitude, L1 or L2.
    Magnitude,
    /// `atan2(dy, dx)` in degrees `[0, 360)` (f32 output only).
    Direction,
}

/// The norm of a gradient magnitude.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Norm {
    /// `|dx| + |dy|`.
    L1,
    /// `sqrt(dx^2 + dy^2)`.
    L2,
}

/// The sample type an operation writes: 8-bit (`saturate(|v|)`) or f32.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Depth {
    /// 8-bit.
    U8,
    /// 32-bit float.
    F32,
}

/// Sobel parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sobel {
    /// What to output.
    pub output: SobelOutput,
    /// Magnitude norm.
    pub norm: Norm,
    /// Output type; `None` is the input's type.
    pub depth: Option<Depth>,
    /// Border mode.
    pub border: Border,
}

/// Laplacian parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Laplacian {
    /// 4 or 8 neighbours.
    pub neighbours: u32,
    /// Output type; `None` is the input's type.
    pub depth: Option<Depth>,
    /// Border mode.
    pub border: Border,
}

/// Canny parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Canny {
    /// Low hysteresis threshold (magnitude units; `m > low` may join an edge).
    pub low: f64,
    /// High threshold (`m > high` starts an edge); `low <= high`.
    pub high: f64,
    /// L2 magnitude instead of L1 (OpenCV's `L2gradient`).
    pub l2: bool,
}

impl Canny {
    /// Checks the thresholds.
    ///
    /// # Errors
    /// A negative or non-finite threshold, or `low > high`.
    pub fn validate(&self) -> Result<()> {
        for (param, v) in [("low", self.low), ("high", self.high)] {
            if !(v >= 0.0) || !v.is_finite() {
                return Err(ImageError::BadParam {
                    op: "canny",
                    param,
                    value: v.to_string(),
                    reason: "must be a finite number >= 0".into(),
                });
            }
        }
        if self.low > self.high {
            return Err(ImageError::BadParam {
                op: "canny",
                param: "low",
                value: self.low.to_string(),
                reason: format!("low threshold above high ({})", self.high),
            });
        }
        Ok(())
    }
}

/// The 3x3 neighbourhood of `(x, y)` in channel `ch` as `n[row][col]` (row 0 above), read with
/// the border rule (`constant` outside for [`Border::Constant`]).
pub fn neighbourhood<T: Sample>(
    image: &Image<T>,
    x: u32,
    y: u32,
    ch: u32,
    border: Border,
    constant: T,
) -> [[T; 3]; 3] {
    let (w, h) = (image.width(), image.height());
    let mut n = [[constant; 3]; 3];
    for (r, row) in n.iter_mut().enumerate() {
        let yy = border.index(i64::from(y) + r as i64 - 1, h);
        for (c, v) in row.iter_mut().enumerate() {
            let xx = border.index(i64::from(x) + c as i64 - 1, w);
            if let (Some(xx), Some(yy)) = (xx, yy) {
                *v = image.get(xx, yy, ch);
            }
        }
    }
    n
}

/// Integer Sobel `(dx, dy)` of an 8-bit neighbourhood.
#[must_use]
pub fn sobel_i32(n: &[[u8; 3]; 3]) -> (i32, i32) {
    let p = |r: usize, c: usize| i32::from(n[r][c]);
    let dx = (p(0, 2) - p(0, 0)) + 2 * (p(1, 2) - p(1, 0)) + (p(2, 2) - p(2, 0));
    let dy = (p(2, 0) - p(0, 0)) + 2 * (p(2, 1) - p(0, 1)) + (p(2, 2) - p(0, 2));
    (dx, dy)
}

/// f32 Sobel `(dx, dy)` of an f32 neighbourhood (same order as [`sobel_i32`]).
#[must_use]
pub fn sobel_f32(n: &[[f32; 3]; 3]) -> (f32, f32) {
    let dx = (n[0][2] - n[0][0]) + 2.0 * (n[1][2] - n[1][0]) + (n[2][2] - n[2][0]);
    let dy = (n[2][0] - n[0][0]) + 2.0 * (n[2][1] - n[0][1]) + (n[2][2] - n[0][2]);
    (dx, dy)
}

/// `round(sqrt(s))` for an integer `s >= 0`, exactly (no ties: `sqrt(s)` is never `k + 1/2`).
#[must_use]
pub fn isqrt_round(s: u32) -> u32 {
    let mut r = (f64::from(s)).sqrt().round() as u32;
    // (r - 1/2)^2 <= s < (r + 1/2)^2  <=>  4s in [(2r-1)^2, (2r+1)^2).
    let four = 4 * u64::from(s);
    while r > 0 && four < (2 * u64::from(r) - 1).pow(2) {
        r -= 1;
    }
    while four >= (2 * u64::from(r) + 1).pow(2) {
        r += 1;
    }
    r
}

/// Direction `atan2(dy, dx)` in degrees in `[0, 360)`; exact on the axes, 0 for a zero
/// gradient (whatever the signs of the zeros).
#[must_use]
pub fn direction_deg(dx: f32, dy: f32) -> f32 {
    if dy == 0.0 {
        return if dx < 0.0 { 180.0 } else { 0.0 };
    }
    if dx == 0.0 {
        return if dy > 0.0 { 90.0 } else { 270.0 };
    }
    let a = dy.atan2(dx).to_degrees();
    if a < 0.0 {
        a + 360.0
    } else {
        a
    }
}

/// The 8-bit Sobel output of integer derivatives.
#[must_use]
pub fn sobel_u8_value(output: SobelOutput, norm: Norm, dx: i32, dy: i32) -> u8 {
    match output {
        SobelOutput::Dx => saturate_u8_i32(dx.abs()),
        SobelOutput::Dy => saturate_u8_i32(dy.abs()),
        SobelOutput::Magnitude | SobelOutput::Direction => match norm {
            Norm::L1 => saturate_u8_i32(dx.abs() + dy.abs()),
            Norm::L2 => isqrt_round((dx * dx + dy * dy) as u32).min(255) as u8,
        },
    }
}

/// The f32 Sobel output of f32 derivatives.
#[must_use]
pub fn sobel_f32_value(output: SobelOutput, norm: Norm, dx: f32, dy: f32) -> f32 {
    match output {
        SobelOutput::Dx => dx,
        SobelOutput::Dy => dy,
        SobelOutput::Magnitude => match norm {
            Norm::L1 => dx.abs() + dy.abs(),
            Norm::L2 => (dx * dx + dy * dy).sqrt(),
        },
        SobelOutput::Direction => direction_deg(dx, dy),
    }
}

/// The output type of `op` on an image of sample type `u8` or not.
fn out_depth(
    op: &'static str,
    depth: Option<Depth>,
    eight_bit: bool,
    direction: bool,
) -> Result<Depth> {
    let d = depth.unwrap_or(if eight_bit { Depth::U8 } else { Depth::F32 });
    if d == Depth::U8 && !eight_bit {
        return Err(ImageError::Unsupported {
            op,
            reason: "8-bit output needs 8-bit input (use normalize depth=u8 on the f32 result)"
                .into(),
        });
    }
    if d == Depth::U8 && direction {
        return Err(ImageError::Unsupported {
            op,
            reason: "output=dir gives degrees; ask for depth=f32".into(),
        });
    }
    Ok(d)
}

/// An image from a per-sample function of the 3x3 neighbourhood.
fn per_neighbourhood<T: Sample, U: Sample>(
    image: &Image<T>,
    border: Border,
    constant: T,
    f: impl Fn(&[[T; 3]; 3]) -> U,
) -> Image<U> {
    let (w, h, c) = (image.width(), image.height(), image.channels());
    let mut data = Vec::with_capacity(image.data().len());
    for y in 0..h {
        for x in 0..w {
            for ch in 0..c {
                data.push(f(&neighbourhood(image, x, y, ch, border, constant)));
            }
        }
    }
    image.with_data(c, data)
}

/// An 8-bit or f32 result of a contour operation.
#[derive(Clone, Debug, PartialEq)]
pub enum Gradient {
    /// 8-bit output.
    U8(ImageU8),
    /// f32 output.
    F32(ImageF32),
}

/// Sobel of an 8-bit image: 8-bit `saturate(|v|)` or f32 signed values.
///
/// # Errors
/// `output=dir` with 8-bit output.
pub fn sobel_u8(image: &ImageU8, p: &Sobel) -> Result<Gradient> {
    let dir = p.output == SobelOutput::Direction;
    let constant = super::types::saturate_u8(p.border.value());
    Ok(match out_depth("sobel", p.depth, true, dir)? {
        Depth::U8 => Gradient::U8(per_neighbourhood(image, p.border, constant, |n| {
            let (dx, dy) = sobel_i32(n);
            sobel_u8_value(p.output, p.norm, dx, dy)
        })),
        Depth::F32 => Gradient::F32(per_neighbourhood(image, p.border, constant, |n| {
            let (dx, dy) = sobel_i32(n);
            sobel_f32_value(p.output, p.norm, dx as f32, dy as f32)
        })),
    })
}

/// Sobel of an f32 image (f32 output).
///
/// # Errors
/// 8-bit output asked.
pub fn sobel_f32_image(image: &ImageF32, p: &Sobel) -> Result<ImageF32> {
    out_depth("sobel", p.depth, false, p.output == SobelOutput::Direction)?;
    Ok(per_neighbourhood(image, p.border, p.border.value(), |n| {
        let (dx, dy) = sobel_f32(n);
        sobel_f32_value(p.output, p.norm, dx, dy)
    }))
}

/// Checks a Laplacian neighbourhood.
fn check_neighbours(n: u32) -> Result<()> {
    if n != 4 && n != 8 {
        return Err(ImageError::BadParam {
            op: "laplacian",
            param: "neighbours",
            value: n.to_string(),
            reason: "must be 4 or 8".into(),
        });
    }
    Ok(())
}

/// Integer Laplacian of an 8-bit neighbourhood.
#[must_use]
pub fn laplacian_i32(n: &[[u8; 3]; 3], neighbours: u32) -> i32 {
    let p = |r: usize, c: usize| i32::from(n[r][c]);
    let cross = p(0, 1) + p(1, 0) + p(1, 2) + p(2, 1);
    if neighbours == 4 {
        cross - 4 * p(1, 1)
    } else {
        cross + p(0, 0) + p(0, 2) + p(2, 0) + p(2, 2) - 8 * p(1, 1)
    }
}

/// f32 Laplacian of an f32 neighbourhood (same order as [`laplacian_i32`]).
#[must_use]
pub fn laplacian_f32(n: &[[f32; 3]; 3], neighbours: u32) -> f32 {
    let cross = n[0][1] + n[1][0] + n[1][2] + n[2][1];
    if neighbours == 4 {
        cross - 4.0 * n[1][1]
    } else {
        cross + n[0][0] + n[0][2] + n[2][0] + n[2][2] - 8.0 * n[1][1]
    }
}

/// Laplacian of an 8-bit image: 8-bit `saturate(|v|)` or f32 signed values.
///
/// # Errors
/// Neighbours other than 4 or 8.
pub fn laplacian_u8(image: &ImageU8, p: &Laplacian) -> Result<Gradient> {
    check_neighbours(p.neighbours)?;
    let constant = super::types::saturate_u8(p.border.value());
    Ok(match out_depth("laplacian", p.depth, true, false)? {
        Depth::U8 => Gradient::U8(per_neighbourhood(image, p.border, constant, |n| {
            saturate_u8_i32(laplacian_i32(n, p.neighbours).abs())
        })),
        Depth::F32 => Gradient::F32(per_neighbourhood(image, p.border, constant, |n| {
            laplacian_i32(n, p.neighbours) as f32
        })),
    })
}

/// Laplacian of an f32 image.
///
/// # Errors
/// Neighbours other than 4 or 8, or 8-bit output asked.
pub fn laplacian_f32_image(image: &ImageF32, p: &Laplacian) -> Result<ImageF32> {
    check_neighbours(p.neighbours)?;
    out_depth("laplacian", p.depth, false, false)?;
    Ok(per_neighbourhood(image, p.border, p.border.value(), |n| {
        laplacian_f32(n, p.neighbours)
    }))
}

/// Classes of Canny's suppression map.
pub mod class {
    /// Suppressed or below the low threshold.
    pub const NONE: u32 = 0;
    /// A local maximum with `low < m <= high`.
    pub const WEAK: u32 = 1;
    /// A local maximum with `m > high`.
    pub const STRONG: u32 = 2;
}

/// OpenCV's `TG22 = round(tan(22.5 deg) 2^15)`.
pub const TG22: i32 = 13573;

/// The suppression sector of a gradient: 0 horizontal (compare left and right), 1 vertical
/// (above and below), 2 diagonal through `(x-1, y-1), (x+1, y+1)`, 3 diagonal through
/// `(x+1, y-1), (x-1, y+1)`. Integer test of OpenCV's Canny.
#[must_use]
pub fn canny_sector_i32(dx: i32, dy: i32) -> u32 {
    let x = dx.abs();
    let y = dy.abs() << 15;
    let tg22x = x * TG22;
    if y < tg22x {
        0
    } else if y > tg22x + (x << 16) {
        1
    } else if (dx ^ dy) < 0 {
        3
    } else {
        2
    }
}

/// [`canny_sector_i32`] for f32 gradients (`13573 / 2^15` and `2 + 13573 / 2^15` are exact).
#[must_use]
pub fn canny_sector_f32(dx: f32, dy: f32) -> u32 {
    let x = dx.abs();
    let y = dy.abs();
    let tg22x = x * (TG22 as f32 / 32768.0);
    if y < tg22x {
        0
    } else if y > x * (2.0 + TG22 as f32 / 32768.0) {
        1
    } else if (dx < 0.0) != (dy < 0.0) && dx != 0.0 && dy != 0.0 {
        3
    } else {
        2
    }
}

/// The suppression class of a pixel with magnitude `m` in sector `sector`, given the
/// magnitudes `before` and `after` along the sector's direction (0 outside the image):
/// horizontal and vertical need `m > before && m >= after`, diagonals `m > both`.
#[must_use]
pub fn canny_class<T: PartialOrd>(m: T, before: T, after: T, sector: u32, low: T, high: T) -> u32 {
    if !(m > low) {
        return class::NONE;
    }
    let keep = if sector < 2 {
        m > before && m >= after
    } else {
        m > before && m > after
    };
    if !keep {
        class::NONE
    } else if m > high {
        class::STRONG
    } else {
        class::WEAK
    }
}

/// The offsets `(before, after)` of a sector's two neighbours.
#[must_use]
pub fn sector_offsets(sector: u32) -> [(i64, i64); 2] {
    match sector {
        0 => [(-1, 0), (1, 0)],
        1 => [(0, -1), (0, 1)],
        2 => [(-1, -1), (1, 1)],
        _ => [(1, -1), (-1, 1)],
    }
}

/// The suppression map of magnitudes `mag` and sectors `sector` (row-major `w x h`).
fn suppression<T: Copy + PartialOrd + Default>(
    w: u32,
    h: u32,
    mag: &[T],
    sector: &[u32],
    low: T,
    high: T,
) -> Vec<u32> {
    let at = |x: i64, y: i64| {
        if x < 0 || y < 0 || x >= i64::from(w) || y >= i64::from(h) {
            T::default()
        } else {
            mag[(y * i64::from(w) + x) as usize]
        }
    };
    let mut map = vec![class::NONE; mag.len()];
    for y in 0..i64::from(h) {
        for x in 0..i64::from(w) {
            let i = (y * i64::from(w) + x) as usize;
            let [(bx, by), (ax, ay)] = sector_offsets(sector[i]);
            map[i] = canny_class(
                mag[i],
                at(x + bx, y + by),
                at(x + ax, y + ay),
                sector[i],
                low,
                high,
            );
        }
    }
    map
}

/// Hysteresis on a suppression map: strong pixels and the weak ones 8-connected to them
/// through weak pixels become 255, the rest 0 (a flood from every strong pixel, as OpenCV's
/// stack).
#[must_use]
pub fn hysteresis(w: u32, h: u32, map: &[u32]) -> Vec<u8> {
    let mut out = vec![0_u8; map.len()];
    let mut stack: Vec<usize> = (0..map.len())
        .filter(|&i| map[i] == class::STRONG)
        .collect();
    for &i in &stack {
        out[i] = 255;
    }
    while let Some(i) = stack.pop() {
        let (x, y) = ((i % w as usize) as i64, (i / w as usize) as i64);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (xx, yy) = (x + dx, y + dy);
                if xx < 0 || yy < 0 || xx >= i64::from(w) || yy >= i64::from(h) {
                    continue;
                }
                let j = (yy * i64::from(w) + xx) as usize;
                if map[j] != class::NONE && out[j] == 0 {
                    out[j] = 255;
                    stack.push(j);
                }
            }
        }
    }
    out
}

/// Checks a 1-channel image for `op`.
pub(crate) fn one_channel<T: Sample>(op: &'static str, image: &Image<T>) -> Result<()> {
    if image.channels() != 1 {
        return Err(ImageError::Unsupported {
            op,
            reason: format!(
                "needs a 1-channel image, got {} (use gray first)",
                image.channels()
            ),
        });
    }
    Ok(())
}

/// The integer thresholds OpenCV compares magnitudes with: `floor(t)`, or `floor(min(t,
/// 32767)^2)` for L2.
#[must_use]
pub fn canny_threshold_i32(t: f64, l2: bool) -> i32 {
    let t = if l2 {
        let t = t.min(32767.0);
        if t > 0.0 {
            t * t
        } else {
            t
        }
    } else {
        t
    };
    t.floor().min(f64::from(i32::MAX)) as i32
}

/// The integer magnitude of Canny: `|dx| + |dy|` or `dx^2 + dy^2`.
#[must_use]
pub fn canny_magnitude_i32(dx: i32, dy: i32, l2: bool) -> i32 {
    if l2 {
        dx * dx + dy * dy
    } else {
        dx.abs() + dy.abs()
    }
}

/// The f32 magnitude of Canny: `|dx| + |dy|` or `dx^2 + dy^2` (thresholds squared).
#[must_use]
pub fn canny_magnitude_f32(dx: f32, dy: f32, l2: bool) -> f32 {
    if l2 {
        dx * dx + dy * dy
    } else {
        dx.abs() + dy.abs()
    }
}

/// The suppression map of Canny on an 8-bit image (before hysteresis).
///
/// # Errors
/// Bad thresholds or more than one channel.
pub fn canny_map_u8(image: &ImageU8, p: &Canny) -> Result<Vec<u32>> {
    p.validate()?;
    one_channel("canny", image)?;
    let (w, h) = (image.width(), image.height());
    let n = image.pixel_count();
    let (mut mag, mut sector) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = sobel_i32(&neighbourhood(image, x, y, 0, Border::Replicate, 0));
            mag.push(canny_magnitude_i32(dx, dy, p.l2));
            sector.push(canny_sector_i32(dx, dy));
        }
    }
    let low = canny_threshold_i32(p.low, p.l2);
    let high = canny_threshold_i32(p.high, p.l2);
    Ok(suppression(w, h, &mag, &sector, low, high))
}

/// The f32 thresholds of Canny on f32 input: `t` or `t^2` (L2).
#[must_use]
pub fn canny_threshold_f32(t: f64, l2: bool) -> f32 {
    let t = t as f32;
    if l2 {
        t * t
    } else {
        t
    }
}

/// The suppression map of Canny on an f32 image.
///
/// # Errors
/// Bad thresholds or more than one channel.
pub fn canny_map_f32(image: &ImageF32, p: &Canny) -> Result<Vec<u32>> {
    p.validate()?;
    one_channel("canny", image)?;
    let (w, h) = (image.width(), image.height());
    let n = image.pixel_count();
    let (mut mag, mut sector) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = sobel_f32(&neighbourhood(image, x, y, 0, Border::Replicate, 0.0));
            mag.push(canny_magnitude_f32(dx, dy, p.l2));
            sector.push(canny_sector_f32(dx, dy));
        }
    }
    let low = canny_threshold_f32(p.low, p.l2);
    let high = canny_threshold_f32(p.high, p.l2);
    Ok(suppression(w, h, &mag, &sector, low, high))
}

/// Canny edges of a 1-channel 8-bit image (255 on edges; bit-equal to OpenCV's `Canny` with
/// `apertureSize = 3`).
///
/// # Errors
/// Bad thresholds or more than one channel.
pub fn canny_u8(image: &ImageU8, p: &Canny) -> Result<ImageU8> {
    let map = canny_map_u8(image, p)?;
    Ok(image.with_data(1, hysteresis(image.width(), image.height(), &map)))
}

/// Canny edges of a 1-channel f32 image (8-bit output, 255 on edges).
///
/// # Errors
/// Bad thresholds or more than one channel.
pub fn canny_f32(image: &ImageF32, p: &Canny) -> Result<ImageU8> {
    let map = canny_map_f32(image, p)?;
    Ok(image.with_data(1, hysteresis(image.width(), image.height(), &map)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn isqrt_round_is_exact() {
        for s in 0..200_000_u32 {
            let r = isqrt_round(s);
            let exact = f64::from(s).sqrt();
            assert!((f64::from(r) - exact).abs() <= 0.5, "{s}: {r}");
        }
    }

    proptest! {
        #[test]
        fn sobel_of_a_ramp_is_constant_inside(a in -6..=6_i32, b in -6..=6_i32, c in -10..=10_i32) {
            // f = 128 + c + a x + b y stays in [10, 246] on a 10x10 image.
            let img = ImageU8::from_fn(10, 10, 1, |x, y, _| (128 + c + a * x as i32 + b * y as i32) as u8).unwrap();
            for output in [SobelOutput::Dx, SobelOutput::Dy] {
                let p = Sobel { output, norm: Norm::L1, depth: Some(Depth::F32), border: Border::Reflect101 };
                let Gradient::F32(out) = sobel_u8(&img, &p).unwrap() else { unreachable!() };
                let expected = if output == SobelOutput::Dx { 8 * a } else { 8 * b };
                for y in 1..9 {
                    for x in 1..9 {
                        prop_assert_eq!(out.get(x, y, 0), expected as f32);
                    }
                }
            }
        }

        #[test]
        fn sobel_and_laplacian_of_a_constant_are_zero(v: u8, border in 0..3_u32) {
            let border = [Border::Reflect101, Border::Replicate, Border::Reflect][border as usize];
            let img = ImageU8::filled(7, 5, 2, v).unwrap();
            let p = Sobel { output: SobelOutput::Magnitude, norm: Norm::L2, depth: None, border };
            let Gradient::U8(out) = sobel_u8(&img, &p).unwrap() else { unreachable!() };
            prop_assert!(out.data().iter().all(|&x| x == 0));
            for neighbours in [4, 8] {
                let l = Laplacian { neighbours, depth: None, border };
                let Gradient::U8(out) = laplacian_u8(&img, &l).unwrap() else { unreachable!() };
                prop_assert!(out.data().iter().all(|&x| x == 0));
            }
        }

        #[test]
        fn laplacian_of_a_quadratic_is_constant(a in -8..=8_i32, b in -8..=8_i32, c in -8..=8_i32, d in -8..=8_i32) {
            // f = a x^2 + b y^2 + c x y + d x with coefficients in quarters: every sample and
            // every partial sum is exact in f32, so the result is exactly 2a + 2b (4-neighbour)
            // or 6a + 6b (8-neighbour; the xy and linear terms cancel).
            let (a, b, c, d) = (a as f32 / 4.0, b as f32 / 4.0, c as f32 / 4.0, d as f32 / 4.0);
            let img = ImageF32::from_fn(9, 9, 1, |x, y, _| {
                let (x, y) = (x as f32, y as f32);
                a * x * x + b * y * y + c * x * y + d * x
            }).unwrap();
            for (neighbours, expected) in [(4, 2.0 * (a + b)), (8, 6.0 * (a + b))] {
                let l = Laplacian { neighbours, depth: None, border: Border::Reflect101 };
                let out = laplacian_f32_image(&img, &l).unwrap();
                for y in 1..8 {
                    for x in 1..8 {
                        let v = out.get(x, y, 0);
                        prop_assert_eq!(v, expected, "({},{})", x, y);
                    }
                }
            }
        }
    }

    #[test]
    fn sectors_follow_the_gradient_angle() {
        assert_eq!(canny_sector_i32(10, 0), 0);
        assert_eq!(canny_sector_i32(0, -10), 1);
        assert_eq!(canny_sector_i32(10, 10), 2);
        assert_eq!(canny_sector_i32(-10, 10), 3);
        for (dx, dy) in [
            (10, 3),
            (-7, 20),
            (5, 5),
            (-5, 5),
            (0, 0),
            (100, 41),
            (100, 42),
        ] {
            assert_eq!(
                canny_sector_f32(dx as f32, dy as f32),
                canny_sector_i32(dx, dy),
                "{dx} {dy}"
            );
        }
    }

    #[test]
    fn canny_thresholds_are_checked() {
        let img = ImageU8::filled(4, 4, 1, 0).unwrap();
        let e = canny_u8(
            &img,
            &Canny {
                low: 50.0,
                high: 20.0,
                l2: false,
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("low threshold above high"), "{e}");
        assert!(canny_u8(
            &img,
            &Canny {
                low: -1.0,
                high: 20.0,
                l2: false
            }
        )
        .is_err());
    }
}
