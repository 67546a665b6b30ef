//! Colour spaces (course I.2.1.1): RGB to grey (BT.601 luma), RGB <-> HSV, RGB <-> YUV, as
//! OpenCV 4's `cvtColor` computes them (`COLOR_RGB2GRAY`, `COLOR_RGB2HSV`, `COLOR_HSV2RGB`,
//! `COLOR_RGB2YUV`, `COLOR_YUV2RGB`). Alpha is dropped (RGBA in, 3 channels out, as OpenCV's
//! `RGBA2HSV`); a grey image goes back to RGB by copying it to the three channels.
//!
//! 8-bit (bit-equal to OpenCV 4.6, checked over all 2^24 colours by the oracle tests):
//! - grey `Y = (9798 R + 19235 G + 3735 B + 2^14) >> 15` (BT.601 `0.299, 0.587, 0.114` in
//!   15-bit fixed point);
//! - HSV with OpenCV's 8-bit convention: `H = hue / 2` in `[0, 180)`, `S, V` in `[0, 255]`,
//!   from the 12-bit division tables `sdiv[v] = round(255 * 2^12 / v)`,
//!   `hdiv[d] = round(180 * 2^12 / (6 d))`:
//!   `S = (diff sdiv[V] + 2^11) >> 12`, `H = (h' hdiv[diff] + 2^11) >> 12` (+180 if negative)
//!   with `h' = G - B` (max R), `B - R + 2 diff` (max G), `R - G + 4 diff` (max B);
//! - HSV to RGB in f32 with `s = S/255, v = V/255`, the sector `trunc(H 6/180)` and
//!   `tab = (v, v(1-s), v(1-s h), v(1-s(1-h)))`, then `trunc(255 x)`: OpenCV's vector path,
//!   whose `1 - s h` products are fused multiply-adds on x86-64 builds (FMA3); ours are too
//!   ([`f32::mul_add`], `fma` in the shader). OpenCV's scalar tail (the last `n mod 32` pixels
//!   of a row on AVX2) rounds instead of truncating; we do not copy that inconsistency;
//! - YUV (BT.601, "analog" YUV of `COLOR_RGB2YUV`, not YCrCb) in 14-bit fixed point:
//!   `Y` as grey with the 14-bit weights `4899, 9617, 1868`, `U = ((B - Y) 8061 + 128 2^14 +
//!   2^13) >> 14`, `V = ((R - Y) 14369 + 128 2^14 + 2^13) >> 14` (offset 128 on U and V:
//!   `U = 0.492 (B - Y) + 128`, `V = 0.877 (R - Y) + 128`), and back
//!   `B = Y + ((U-128) 33292 + 2^13) >> 14`, `G = Y + ((U-128)(-6472) + (V-128)(-9519) + 2^13)
//!   >> 14`, `R = Y + ((V-128) 18678 + 2^13) >> 14`, saturated.
//!
//! f32 (RGB in `[0, 1]`): grey `0.299 R + 0.587 G + 0.114 B`; HSV with `H` in degrees
//! `[0, 360)`, `S, V` in `[0, 1]` (OpenCV's `RGB2HSV_f`: `S = diff / (V + FLT_EPSILON)`,
//! `H = 60 h' / (diff + FLT_EPSILON)`, the quotient in f32); YUV with offset 0.5 on U and V and the coefficients
//! `0.492, 0.877` forward and `2.032, -0.395, -0.581, 1.140` back.

use super::error::{ImageError, Result};
use super::types::{saturate_u8_i32, Image, ImageF32, ImageU8, Sample};

/// 15-bit BT.601 luma weights of OpenCV's 8-bit `RGB2Gray` (sum `2^15`).
pub const GRAY15: [i32; 3] = [9798, 19235, 3735];
/// 14-bit BT.601 luma weights of OpenCV's 8-bit `RGB2YUV`.
pub const YUV_Y14: [i32; 3] = [4899, 9617, 1868];
/// 14-bit `0.492` (U from B - Y) and `0.877` (V from R - Y).
pub const YUV_UV14: [i32; 2] = [8061, 14369];
/// 14-bit YUV to RGB: `U -> B 2.032`, `U -> G -0.395`, `V -> G -0.581`, `V -> R 1.140`.
pub const YUV_RGB14: [i32; 4] = [33292, -6472, -9519, 18678];

/// Which colour space an image is in, for `rgb from=...`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColourSpace {
    /// One grey channel.
    Gray,
    /// HSV (8-bit: H/2; f32: degrees).
    Hsv,
    /// YUV (BT.601).
    Yuv,
}

/// The first three channels of an RGB or RGBA image, or an error naming `op`.
fn rgb_channels<T: Sample>(op: &'static str, image: &Image<T>) -> Result<()> {
    if image.channels() < 3 {
        return Err(ImageError::Unsupported {
            op,
            reason: format!(
                "needs an RGB or RGBA image, got {} channel{}",
                image.channels(),
                if image.channels() == 1 { "" } else { "s" }
            ),
        });
    }
    Ok(())
}

/// A three-channel image from `f` applied to the first three samples of every pixel.
fn per_pixel3<T: Sample, U: Sample>(
    op: &'static str,
    image: &Image<T>,
    out_channels: u32,
    f: impl Fn([T; 3]) -> [U; 3],
) -> Result<Image<U>> {
    rgb_channels(op, image)?;
    let c = image.channels() as usize;
    let mut data = Vec::with_capacity(image.pixel_count() * out_channels as usize);
    for p in image.data().chunks_exact(c) {
        let v = f([p[0], p[1], p[2]]);
        data.extend_from_slice(&v[..out_channels as usize]);
    }
    Ok(image.with_data(out_channels, data))
}

/// 8-bit grey of one RGB pixel (15-bit fixed point, see the module docs).
#[must_use]
pub fn gray_u8_px([r, g, b]: [u8; 3]) -> u8 {
    let y = i32::from(r) * GRAY15[0] + i32::from(g) * GRAY15[1] + i32::from(b) * GRAY15[2];
    ((y + (1 << 14)) >> 15) as u8
}

/// f32 grey of one RGB pixel: `0.299 R + 0.587 G + 0.114 B` (in this order).
#[must_use]
pub fn gray_f32_px([r, g, b]: [f32; 3]) -> f32 {
    r * 0.299 + g * 0.587 + b * 0.114
}

/// Grey (one channel) of an 8-bit RGB or RGBA image.
///
/// # Errors
/// Fewer than three channels.
pub fn gray_u8(image: &ImageU8) -> Result<ImageU8> {
    per_pixel3("gray", image, 1, |p| [gray_u8_px(p), 0, 0])
}

/// Grey of an f32 RGB or RGBA image.
///
/// # Errors
/// Fewer than three channels.
pub fn gray_f32(image: &ImageF32) -> Result<ImageF32> {
    per_pixel3("gray", image, 1, |p| [gray_f32_px(p), 0.0, 0.0])
}

/// `round_half_even(n / d)` for `d > 0` in integers (the value of OpenCV's
/// `saturate_cast<int>(n / (double)d)`, exact for the table sizes used here).
#[must_use]
pub fn div_round_even(n: i32, d: i32) -> i32 {
    let (q, r) = (n / d, n % d);
    if 2 * r > d || (2 * r == d && q % 2 == 1) {
        q + 1
    } else {
        q
    }
}

/// `sdiv[v] = round(255 * 2^12 / v)`, `sdiv[0] = 0` (OpenCV's `sdiv_table`).
#[must_use]
pub fn hsv_sdiv(v: i32) -> i32 {
    if v == 0 {
        0
    } else {
        div_round_even(255 << 12, v)
    }
}

/// `hdiv[d] = round(180 * 2^12 / (6 d))`, `hdiv[0] = 0` (OpenCV's `hdiv_table180`).
#[must_use]
pub fn hsv_hdiv(d: i32) -> i32 {
    if d == 0 {
        0
    } else {
        div_round_even(180 << 12, 6 * d)
    }
}

/// 8-bit HSV of one RGB pixel (OpenCV's `RGB2HSV_b` with `hrange = 180`).
#[must_use]
pub fn hsv_u8_px([r, g, b]: [u8; 3]) -> [u8; 3] {
    let (r, g, b) = (i32::from(r), i32::from(g), i32::from(b));
    let v = r.max(g).max(b);
    let vmin = r.min(g).min(b);
    let diff = v - vmin;
    let s = (diff * hsv_sdiv(v) + (1 << 11)) >> 12;
    let h = if v == r {
        g - b
    } else if v == g {
        b - r + 2 * diff
    } else {
        r - g + 4 * diff
    };
    let mut h = (h * hsv_hdiv(diff) + (1 << 11)) >> 12;
    if h < 0 {
        h += 180;
    }
    [saturate_u8_i32(h), s as u8, v as u8]
}

/// f32 HSV of one RGB pixel: `H` in degrees (OpenCV's `RGB2HSV_f` with `hrange = 360`).
#[must_use]
pub fn hsv_f32_px([r, g, b]: [f32; 3]) -> [f32; 3] {
    let mut v = r;
    let mut vmin = r;
    if v < g {
        v = g;
    }
    if v < b {
        v = b;
    }
    if vmin > g {
        vmin = g;
    }
    if vmin > b {
        vmin = b;
    }
    let diff = v - vmin;
    let s = diff / (v.abs() + f32::EPSILON);
    // OpenCV divides in f64 and rounds to f32; the f32 division differs only when the f64
    // quotient falls exactly between two floats, and is what the shader computes.
    let k = 60.0 / (diff + f32::EPSILON);
    let mut h = if v == r {
        (g - b) * k
    } else if v == g {
        (b - r) * k + 120.0
    } else {
        (r - g) * k + 240.0
    };
    if h < 0.0 {
        h += 360.0;
    }
    [h, s, v]
}

/// RGB `[0, 1]` of HSV with hue scaled by `hscale` to sectors (`6/180` for 8-bit H, `6/360`
/// for degrees): OpenCV's `HSV2RGB_simd` (sector by truncation, the products `s h` and
/// `s (1 - h)` fused into `1 - ...`).
#[must_use]
pub fn rgb_from_hsv_unit(h: f32, s: f32, v: f32, hscale: f32) -> [f32; 3] {
    let h = h * hscale;
    let pre_sector = h.trunc();
    let h = h - pre_sector;
    let tab0 = v;
    let tab1 = v * (1.0 - s);
    let tab2 = v * (-s).mul_add(h, 1.0);
    let tab3 = v * (-s).mul_add(1.0 - h, 1.0);
    let sector = pre_sector - (pre_sector * (1.0 / 6.0)).trunc() * 6.0;
    let b = if sector < 2.0 {
        tab1
    } else if sector == 2.0 {
        tab3
    } else if sector <= 4.0 {
        tab0
    } else {
        tab2
    };
    let g = if sector < 1.0 {
        tab3
    } else if sector <= 2.0 {
        tab0
    } else if sector == 3.0 {
        tab2
    } else {
        tab1
    };
    let r = if sector < 1.0 {
        tab0
    } else if sector == 1.0 {
        tab2
    } else if sector <= 3.0 {
        tab1
    } else if sector == 4.0 {
        tab3
    } else {
        tab0
    };
    [r, g, b]
}

/// 8-bit RGB of one 8-bit HSV pixel (`trunc(255 x)` of [`rgb_from_hsv_unit`]).
#[must_use]
pub fn rgb_from_hsv_u8_px([h, s, v]: [u8; 3]) -> [u8; 3] {
    let rgb = rgb_from_hsv_unit(
        f32::from(h),
        f32::from(s) * (1.0 / 255.0),
        f32::from(v) * (1.0 / 255.0),
        6.0 / 180.0,
    );
    rgb.map(|x| (x * 255.0).trunc().clamp(0.0, 255.0) as u8)
}

/// f32 RGB of one f32 HSV pixel (H in degrees).
#[must_use]
pub fn rgb_from_hsv_f32_px([h, s, v]: [f32; 3]) -> [f32; 3] {
    rgb_from_hsv_unit(h, s, v, 6.0 / 360.0)
}

/// 8-bit YUV of one RGB pixel (14-bit fixed point).
#[must_use]
pub fn yuv_u8_px([r, g, b]: [u8; 3]) -> [u8; 3] {
    let (r, g, b) = (i32::from(r), i32::from(g), i32::from(b));
    let descale = |x: i32| (x + (1 << 13)) >> 14;
    let y = descale(r * YUV_Y14[0] + g * YUV_Y14[1] + b * YUV_Y14[2]);
    let delta = 128 << 14;
    let u = descale((b - y) * YUV_UV14[0] + delta);
    let v = descale((r - y) * YUV_UV14[1] + delta);
    [y, u, v].map(saturate_u8_i32)
}

/// 8-bit RGB of one 8-bit YUV pixel.
#[must_use]
pub fn rgb_from_yuv_u8_px([y, u, v]: [u8; 3]) -> [u8; 3] {
    let (y, u, v) = (i32::from(y), i32::from(u) - 128, i32::from(v) - 128);
    let descale = |x: i32| (x + (1 << 13)) >> 14;
    let b = y + descale(u * YUV_RGB14[0]);
    let g = y + descale(u * YUV_RGB14[1] + v * YUV_RGB14[2]);
    let r = y + descale(v * YUV_RGB14[3]);
    [r, g, b].map(saturate_u8_i32)
}

/// f32 YUV of one RGB pixel (offset 0.5 on U and V).
#[must_use]
pub fn yuv_f32_px([r, g, b]: [f32; 3]) -> [f32; 3] {
    let y = r * 0.299 + g * 0.587 + b * 0.114;
    let u = (b - y) * 0.492 + 0.5;
    let v = (r - y) * 0.877 + 0.5;
    [y, u, v]
}

/// f32 RGB of one f32 YUV pixel.
#[must_use]
pub fn rgb_from_yuv_f32_px([y, u, v]: [f32; 3]) -> [f32; 3] {
    let (u, v) = (u - 0.5, v - 0.5);
    let b = y + u * 2.032;
    let g = y + u * -0.395 + v * -0.581;
    let r = y + v * 1.140;
    [r, g, b]
}

/// HSV of an 8-bit RGB(A) image (H/2, S, V).
///
/// # Errors
/// Fewer than three channels.
pub fn hsv_u8(image: &ImageU8) -> Result<ImageU8> {
    per_pixel3("hsv", image, 3, hsv_u8_px)
}

/// HSV of an f32 RGB(A) image (H in degrees).
///
/// # Errors
/// Fewer than three channels.
pub fn hsv_f32(image: &ImageF32) -> Result<ImageF32> {
    per_pixel3("hsv", image, 3, hsv_f32_px)
}

/// YUV of an 8-bit RGB(A) image.
///
/// # Errors
/// Fewer than three channels.
pub fn yuv_u8(image: &ImageU8) -> Result<ImageU8> {
    per_pixel3("yuv", image, 3, yuv_u8_px)
}

/// YUV of an f32 RGB(A) image.
///
/// # Errors
/// Fewer than three channels.
pub fn yuv_f32(image: &ImageF32) -> Result<ImageF32> {
    per_pixel3("yuv", image, 3, yuv_f32_px)
}

/// RGB of an 8-bit image in `from` (a grey image is copied to three channels).
///
/// # Errors
/// HSV or YUV with fewer than three channels, grey with more than one.
pub fn rgb_u8(image: &ImageU8, from: ColourSpace) -> Result<ImageU8> {
    match from {
        ColourSpace::Gray => gray_to_rgb(image),
        ColourSpace::Hsv => per_pixel3("rgb", image, 3, rgb_from_hsv_u8_px),
        ColourSpace::Yuv => per_pixel3("rgb", image, 3, rgb_from_yuv_u8_px),
    }
}

/// RGB of an f32 image in `from`.
///
/// # Errors
/// As [`rgb_u8`].
pub fn rgb_f32(image: &ImageF32, from: ColourSpace) -> Result<ImageF32> {
    match from {
        ColourSpace::Gray => gray_to_rgb(image),
        ColourSpace::Hsv => per_pixel3("rgb", image, 3, rgb_from_hsv_f32_px),
        ColourSpace::Yuv => per_pixel3("rgb", image, 3, rgb_from_yuv_f32_px),
    }
}

/// A grey image copied to three channels.
fn gray_to_rgb<T: Sample>(image: &Image<T>) -> Result<Image<T>> {
    if image.channels() != 1 {
        return Err(ImageError::Unsupported {
            op: "rgb",
            reason: format!(
                "from=gray needs a 1-channel image, got {}",
                image.channels()
            ),
        });
    }
    let data = image.data().iter().flat_map(|&v| [v, v, v]).collect();
    Ok(image.with_data(3, data))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn gray_weights_are_bt601_in_fixed_point() {
        assert_eq!(GRAY15.iter().sum::<i32>(), 1 << 15);
        for (w, c) in GRAY15.iter().zip([0.299, 0.587, 0.114]) {
            assert!((f64::from(*w) / 32768.0 - c).abs() < 1.0 / 32768.0);
        }
        assert_eq!(gray_u8_px([255, 255, 255]), 255);
        assert_eq!(gray_u8_px([255, 0, 0]), 76); // 0.299 * 255 = 76.2
    }

    #[test]
    fn hsv_of_primaries_and_greys() {
        assert_eq!(hsv_u8_px([255, 0, 0]), [0, 255, 255]);
        assert_eq!(hsv_u8_px([0, 255, 0]), [60, 255, 255]);
        assert_eq!(hsv_u8_px([0, 0, 255]), [120, 255, 255]);
        assert_eq!(hsv_u8_px([90, 90, 90]), [0, 0, 90]);
        let [h, s, v] = hsv_f32_px([0.0, 0.0, 1.0]);
        assert!((h - 240.0).abs() < 1e-3 && (s - 1.0).abs() < 1e-6 && v == 1.0);
    }

    #[test]
    fn yuv_of_grey_has_centred_chroma() {
        for g in [0_u8, 17, 128, 255] {
            assert_eq!(yuv_u8_px([g, g, g]), [g, 128, 128]);
            assert_eq!(rgb_from_yuv_u8_px([g, 128, 128]), [g, g, g]);
        }
    }

    proptest! {
        #[test]
        fn hsv_f32_round_trip(r in 0.0..=1.0_f32, g in 0.0..=1.0_f32, b in 0.0..=1.0_f32) {
            let back = rgb_from_hsv_f32_px(hsv_f32_px([r, g, b]));
            for (x, y) in back.iter().zip([r, g, b]) {
                prop_assert!((x - y).abs() < 2e-5, "{:?} -> {:?}", [r, g, b], back);
            }
        }

        #[test]
        fn yuv_f32_round_trip(r in 0.0..=1.0_f32, g in 0.0..=1.0_f32, b in 0.0..=1.0_f32) {
            // The coefficients are rounded to 3 decimals (OpenCV's), so the inverse is not
            // exact: about 2e-3 at most.
            let back = rgb_from_yuv_f32_px(yuv_f32_px([r, g, b]));
            for (x, y) in back.iter().zip([r, g, b]) {
                prop_assert!((x - y).abs() < 3e-3, "{:?} -> {:?}", [r, g, b], back);
            }
        }

        #[test]
        fn hsv_u8_round_trip_within_quantisation(r: u8, g: u8, b: u8) {
            // H has 180 levels and truncation loses up to one level per channel; the error
            // bound is what 2-degree hue steps cost at full saturation and value.
            let back = rgb_from_hsv_u8_px(hsv_u8_px([r, g, b]));
            for (x, y) in back.iter().zip([r, g, b]) {
                prop_assert!((i32::from(*x) - i32::from(y)).abs() <= 6, "{:?} -> {:?}", [r, g, b], back);
            }
        }

        #[test]
        fn yuv_u8_round_trip_within_two(r: u8, g: u8, b: u8) {
            // 8-bit YUV clips: V = 0.877 (R - Y) + 128 reaches 284 for pure red. Where U and V
            // are not clipped the round trip loses at most 2 levels to the 14-bit rounding.
            let yuv = yuv_u8_px([r, g, b]);
            if yuv[1] == 0 || yuv[1] == 255 || yuv[2] == 0 || yuv[2] == 255 {
                return Ok(());
            }
            let back = rgb_from_yuv_u8_px(yuv);
            for (x, y) in back.iter().zip([r, g, b]) {
                prop_assert!((i32::from(*x) - i32::from(y)).abs() <= 2, "{:?} -> {:?}", [r, g, b], back);
            }
        }
    }
}
