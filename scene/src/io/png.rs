//! 8-bit sRGB image files: textures read into linear RGBA (`kernel::shade::Texture`) and the
//! PNG preview written from a framebuffer's colour (DESIGN §7), both through the `image` crate.
//!
//! The transfer function is the sRGB standard's (IEC 61966-2-1):
//! encode `c <= 0.0031308 ? 12.92 c : 1.055 c^(1/2.4) - 0.055`,
//! decode `s <= 0.04045 ? s / 12.92 : ((s + 0.055) / 1.055)^2.4`. Alpha is linear in both.

use std::io::{BufRead, Cursor, Seek};
use std::path::Path;

use image::codecs::png::PngEncoder;
use image::{
    DynamicImage, ExtendedColorType, ImageDecoder, ImageEncoder, ImageError, ImageReader, Limits,
};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::scene::Texture;
use imsynth_kernel::scene::MAX_IMAGE_SIDE;

use crate::error::{FileError, ImageIoError};
use crate::io::atomic_write::write_bytes_atomically;
use crate::io::input::{read_input, InputKind};

/// sRGB encoding of a linear value in [0, 1] (IEC 61966-2-1):
/// `12.92 c` below 0.0031308, else `1.055 c^(1/2.4) - 0.055`.
#[must_use]
pub fn srgb_encode(linear: f32) -> f32 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB decoding of an encoded value in [0, 1] (IEC 61966-2-1):
/// `s / 12.92` up to 0.04045, else `((s + 0.055) / 1.055)^2.4`.
#[must_use]
pub fn srgb_decode(encoded: f32) -> f32 {
    if encoded <= 0.040_45 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// A linear value in [0, 1] as an 8-bit sRGB code: clamped, encoded, rounded to nearest.
/// NaN becomes 0.
#[must_use]
pub fn linear_to_srgb8(linear: f32) -> u8 {
    let c = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    // In [0, 255.5) after the clamp, so the cast cannot truncate out of range.
    (srgb_encode(c) * 255.0 + 0.5) as u8
}

/// An alpha in [0, 1] as an 8-bit code: clamped, scaled, rounded to nearest (no transfer
/// function). NaN becomes 0.
fn alpha_to_8(alpha: f32) -> u8 {
    let a = if alpha.is_nan() {
        0.0
    } else {
        alpha.clamp(0.0, 1.0)
    };
    (a * 255.0 + 0.5) as u8
}

/// Reads an image file (any format the `image` crate was built with: PNG here) as a linear
/// RGBA texture: RGB decoded from 8-bit sRGB with [`srgb_decode`], alpha scaled to [0, 1]. Row 0
/// is the top row of the image (v = 0). 16-bit images are reduced to 8 bits first.
///
/// # Errors
/// [`ImageIoError::File`] when the file cannot be read or is not a regular file,
/// [`ImageIoError::Invalid`] over the image file cap ([`crate::io::input`]), when it is not a
/// decodable image or a side exceeds `MAX_IMAGE_SIDE`.
pub fn load_texture(path: &Path) -> Result<Texture, ImageIoError> {
    let bytes = read_input(path, InputKind::Image, "read")?;
    let image = decode_image(Cursor::new(bytes), path)?;
    let rgba = image.to_rgba8();
    let lut: Vec<f32> = (0..=255u8)
        .map(|s| srgb_decode(f32::from(s) / 255.0))
        .collect();
    let texels = rgba
        .pixels()
        .map(|p| {
            let [r, g, b, a] = p.0;
            [
                lut[usize::from(r)],
                lut[usize::from(g)],
                lut[usize::from(b)],
                f32::from(a) / 255.0,
            ]
        })
        .collect();
    Ok(Texture {
        width: rgba.width(),
        height: rgba.height(),
        texels,
    })
}

/// The framebuffer's colour as 8-bit sRGBA bytes, row 0 first: RGB by [`linear_to_srgb8`],
/// alpha clamped and scaled.
#[must_use]
pub fn preview_rgba8(framebuffer: &Framebuffer) -> Vec<u8> {
    framebuffer
        .color
        .iter()
        .flat_map(|&[r, g, b, a]| {
            [
                linear_to_srgb8(r),
                linear_to_srgb8(g),
                linear_to_srgb8(b),
                alpha_to_8(a),
            ]
        })
        .collect()
}

/// Writes the PNG preview of `framebuffer` (8-bit sRGB RGBA, clamped; see [`preview_rgba8`])
/// to `path` atomically.
///
/// # Errors
/// As [`encode_png`], or [`ImageIoError::File`] when the file cannot be written (nothing is
/// left behind then).
pub fn write_png(path: &Path, framebuffer: &Framebuffer) -> Result<(), ImageIoError> {
    let bytes = encode_png(path, framebuffer)?;
    Ok(write_bytes_atomically(path, &bytes)?)
}

/// The bytes of the PNG preview of `framebuffer` (see [`write_png`]); `path` names the file
/// in errors.
///
/// # Errors
/// [`ImageIoError::Encode`] for an empty or inconsistent framebuffer or an encoder failure.
pub fn encode_png(path: &Path, framebuffer: &Framebuffer) -> Result<Vec<u8>, ImageIoError> {
    let (w, h) = (framebuffer.width, framebuffer.height);
    let encode = |reason: String| ImageIoError::Encode {
        path: path.to_path_buf(),
        reason,
    };
    if w == 0 || h == 0 || framebuffer.color.len() != w as usize * h as usize {
        return Err(encode(format!(
            "framebuffer {w}x{h} has {} colour values",
            framebuffer.color.len()
        )));
    }
    let rgba = preview_rgba8(framebuffer);
    let mut bytes = Vec::new();
    PngEncoder::new(&mut bytes)
        .write_image(&rgba, w, h, ExtendedColorType::Rgba8)
        .map_err(|e| encode(e.to_string()))?;
    Ok(bytes)
}

/// Decodes an image (any format the `image` crate was built with: PNG here) from `reader`,
/// refusing a side over `MAX_IMAGE_SIDE`, or decoded samples plus a linear `f32` RGBA copy (16
/// bytes a pixel: the largest conversion a caller makes, [`load_texture`]) over the host memory
/// budget (`imsynth_kernel::memory`), before any pixel is allocated. The one image decoder of
/// the project: textures, `imsynth image` and `imsynth dmc read` all read through it.
///
/// # Errors
/// [`ImageIoError::File`] when reading fails, [`ImageIoError::Invalid`] naming `path` for a
/// truncated file ("truncated image"), anything the decoder refuses ("not a readable image")
/// or an image over the memory budget.
pub fn decode_image<R: BufRead + Seek>(
    reader: R,
    path: &Path,
) -> Result<DynamicImage, ImageIoError> {
    let invalid = |reason: String| ImageIoError::Invalid {
        path: path.to_path_buf(),
        reason,
    };
    let mut reader = ImageReader::new(reader)
        .with_guessed_format()
        .map_err(FileError::on("read", path))?;
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    reader.limits(limits);
    let decode_error = |e| match e {
        ImageError::IoError(source) if source.kind() == std::io::ErrorKind::UnexpectedEof => {
            invalid(format!("truncated image: {source}"))
        }
        ImageError::IoError(source) => FileError::on("read", path)(source).into(),
        other => invalid(format!("not a readable image: {other}")),
    };
    let decoder = reader.into_decoder().map_err(decode_error)?;
    let (w, h) = decoder.dimensions();
    let pixels = u128::from(w) * u128::from(h);
    imsynth_kernel::memory::check(
        || format!("decoding its {w}x{h} pixels"),
        u128::from(decoder.total_bytes()) + pixels * 16,
    )
    .map_err(|e| invalid(e.to_string()))?;
    DynamicImage::from_decoder(decoder).map_err(decode_error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn srgb_decode_inverts_encode(c in 0.0f32..=1.0) {
            let back = srgb_decode(srgb_encode(c));
            prop_assert!((back - c).abs() <= 1e-5, "{c} -> {back}");
        }

        #[test]
        fn srgb8_round_trip_is_exact(s in 0u8..=255) {
            prop_assert_eq!(linear_to_srgb8(srgb_decode(f32::from(s) / 255.0)), s);
        }
    }

    #[test]
    fn srgb_known_values() {
        // Both branches meet at the break point, and mid grey encodes to 0.7354.
        assert!((srgb_encode(0.003_130_8) - 0.040_45).abs() < 1e-6);
        assert!((srgb_encode(0.5) - 0.735_357).abs() < 1e-5);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        assert_eq!(linear_to_srgb8(-3.0), 0);
        assert_eq!(linear_to_srgb8(7.0), 255);
        assert_eq!(linear_to_srgb8(0.5), 188);
    }
}
