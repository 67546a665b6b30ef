//! Image files for the image operations of course chapter I (`imsynth image`): PNG and EXR in
//! and out as `imsynth_kernel::image::AnyImage`, row 0 at the top.
//!
//! - PNG in: 8-bit grey, grey+alpha, RGB, RGBA as 8-bit images (samples unchanged, no sRGB
//!   decoding); 16-bit ones as f32 images `v / 65535`. Other kinds are refused.
//! - EXR in (any file, not only imsynth's): the named channels (`R,G,B`, `Z`, `normal.x`, ...;
//!   default `R,G,B` when the file has them, else its only channel) as an f32 image with one
//!   channel per name, in the order given. f16 and u32 samples are converted to f32.
//! - PNG out: 8-bit images of 1, 2, 3 or 4 channels (grey, grey+alpha, RGB, RGBA).
//! - EXR out: f32 images as channels `Y` / `Y,A` / `R,G,B` / `R,G,B,A`, label images as one
//!   u32 channel `label`; lossless ZIP compression.
//!
//! Every file is written whole or not at all ([`crate::io::atomic_write`]).

use std::io::Cursor;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use exr::meta::MetaData;
use exr::prelude::{
    AnyChannel, AnyChannels, Encoding, FlatSamples, Image as ExrFile, Layer, LayerAttributes,
    ReadChannels, ReadLayers, SmallVec, Text, Vec2, WritableImage,
};
use image::codecs::png::PngEncoder;
use image::{DynamicImage, ExtendedColorType, ImageEncoder};
use imsynth_kernel::image::{AnyImage, ImageF32, ImageU8};
use imsynth_kernel::scene::MAX_IMAGE_SIDE;

use crate::error::{FileError, ImageIoError};
use crate::io::atomic_write::FileSet;
use crate::io::input::{read_input, InputKind};
use crate::io::png::decode_image;

fn invalid(path: &Path, reason: impl Into<String>) -> ImageIoError {
    ImageIoError::Invalid {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn is_exr(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

/// Reads a PNG or EXR file (by content for PNG, by the `.exr` extension for EXR) as an image;
/// `channels` names the EXR channels to read (ignored for PNG, which has none to name).
///
/// # Errors
/// [`ImageIoError::File`] when the file cannot be read or is not a regular file,
/// [`ImageIoError::Invalid`] over the image file cap ([`crate::io::input`]) or when it is not a
/// decodable image, an unsupported PNG kind, a missing EXR channel, or over
/// `MAX_IMAGE_SIDE`.
pub fn read_image(path: &Path, channels: Option<&[String]>) -> Result<AnyImage, ImageIoError> {
    let bytes = read_input(path, InputKind::Image, "read")?;
    if is_exr(path) {
        read_exr_channels(&bytes, path, channels)
    } else {
        if channels.is_some() {
            return Err(invalid(
                path,
                "--channel applies to EXR input only (a PNG's channels are read as they are)",
            ));
        }
        read_png(&bytes, path)
    }
}

fn read_png(bytes: &[u8], path: &Path) -> Result<AnyImage, ImageIoError> {
    let decoded = decode_image(Cursor::new(bytes), path)?;
    let (w, h) = (decoded.width(), decoded.height());
    let shape_err = |e: imsynth_kernel::image::ImageError| invalid(path, e.to_string());
    let image = match decoded {
        DynamicImage::ImageLuma8(i) => ImageU8::new(w, h, 1, i.into_raw()).map(AnyImage::U8),
        DynamicImage::ImageLumaA8(i) => ImageU8::new(w, h, 2, i.into_raw()).map(AnyImage::U8),
        DynamicImage::ImageRgb8(i) => ImageU8::new(w, h, 3, i.into_raw()).map(AnyImage::U8),
        DynamicImage::ImageRgba8(i) => ImageU8::new(w, h, 4, i.into_raw()).map(AnyImage::U8),
        DynamicImage::ImageLuma16(i) => {
            ImageF32::from_u16(w, h, 1, &i.into_raw()).map(AnyImage::F32)
        }
        DynamicImage::ImageLumaA16(i) => {
            ImageF32::from_u16(w, h, 2, &i.into_raw()).map(AnyImage::F32)
        }
        DynamicImage::ImageRgb16(i) => {
            ImageF32::from_u16(w, h, 3, &i.into_raw()).map(AnyImage::F32)
        }
        DynamicImage::ImageRgba16(i) => {
            ImageF32::from_u16(w, h, 4, &i.into_raw()).map(AnyImage::F32)
        }
        other => {
            return Err(invalid(
                path,
                format!(
                    "unsupported image kind {:?} (8- or 16-bit grey, grey+alpha, RGB or RGBA)",
                    other.color()
                ),
            ))
        }
    };
    image.map_err(shape_err)
}

fn read_exr_channels(
    bytes: &[u8],
    path: &Path,
    names: Option<&[String]>,
) -> Result<AnyImage, ImageIoError> {
    // The exr crate can panic on corrupt input (see crate::io::exr).
    let decoded = catch_unwind(AssertUnwindSafe(|| {
        // The size before any pixel is allocated: a header may claim any size.
        let meta =
            MetaData::read_from_buffered(Cursor::new(bytes), false).map_err(|e| e.to_string())?;
        for header in &meta.headers {
            let Vec2(w, h) = header.layer_size;
            if w == 0 || h == 0 || w > MAX_IMAGE_SIDE as usize || h > MAX_IMAGE_SIDE as usize {
                return Err(format!(
                    "image size {w}x{h} is outside 1..={MAX_IMAGE_SIDE} per side"
                ));
            }
        }
        exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .non_parallel()
            .from_buffered(Cursor::new(bytes))
            .map_err(|e| e.to_string())
    }));
    let file = match decoded {
        Ok(Ok(file)) => file,
        Ok(Err(reason)) => return Err(invalid(path, format!("not a readable EXR: {reason}"))),
        Err(_) => {
            return Err(invalid(
                path,
                "not a readable EXR: corrupt data (the EXR decoder panicked)",
            ))
        }
    };
    let layer = &file.layer_data;
    let (w, h) = (layer.size.0, layer.size.1);
    let list = &layer.channel_data.list;
    let present: Vec<String> = list.iter().map(|c| c.name.to_string()).collect();
    let wanted: Vec<String> = match names {
        Some(n) => n.to_vec(),
        None if ["R", "G", "B"]
            .iter()
            .all(|c| present.iter().any(|p| p == c)) =>
        {
            vec!["R".into(), "G".into(), "B".into()]
        }
        None if present.len() == 1 => present.clone(),
        None => {
            return Err(invalid(
                path,
                format!(
                    "no R,G,B channels: name the channels with --channel (it has {})",
                    present.join(", ")
                ),
            ))
        }
    };
    let mut planes = Vec::with_capacity(wanted.len());
    for name in &wanted {
        let channel = list
            .iter()
            .find(|c| c.name.to_string() == *name)
            .ok_or_else(|| {
                invalid(
                    path,
                    format!("no channel '{name}' (it has {})", present.join(", ")),
                )
            })?;
        planes.push(channel.sample_data.values_as_f32().collect::<Vec<f32>>());
    }
    let c = planes.len();
    let mut data = vec![0.0_f32; w * h * c];
    for (k, plane) in planes.iter().enumerate() {
        for (i, &v) in plane.iter().enumerate() {
            data[i * c + k] = v;
        }
    }
    ImageF32::new(w as u32, h as u32, c as u32, data)
        .map(AnyImage::F32)
        .map_err(|e| invalid(path, e.to_string()))
}

/// Writes `image` to `path`: PNG for 8-bit images, EXR (by the `.exr` extension) for f32 and
/// label images, atomically.
///
/// # Errors
/// As [`stage_image`], and [`ImageIoError::File`] when the file cannot be renamed into place.
pub fn write_image(path: &Path, image: &AnyImage) -> Result<(), ImageIoError> {
    let mut set = FileSet::new();
    stage_image(&mut set, path, image)?;
    Ok(set.commit()?)
}

/// Writes `image` into the file set `set` (renamed to `path` with the set's other files at
/// its commit): PNG for 8-bit images, EXR (by the `.exr` extension) for f32 and label images.
///
/// # Errors
/// [`ImageIoError::Encode`] for an image the format cannot hold (f32 or labels as PNG, 8-bit
/// as EXR) or an encoder failure, [`ImageIoError::File`] when it cannot be written.
pub fn stage_image(set: &mut FileSet, path: &Path, image: &AnyImage) -> Result<(), ImageIoError> {
    let encode = |reason: String| ImageIoError::Encode {
        path: path.to_path_buf(),
        reason,
    };
    match (image, is_exr(path)) {
        (AnyImage::U8(i), false) => {
            let kind = match i.channels() {
                1 => ExtendedColorType::L8,
                2 => ExtendedColorType::La8,
                3 => ExtendedColorType::Rgb8,
                _ => ExtendedColorType::Rgba8,
            };
            let mut png = Vec::new();
            PngEncoder::new(&mut png)
                .write_image(i.data(), i.width(), i.height(), kind)
                .map_err(|e| encode(e.to_string()))?;
            set.write_bytes(path, &png)?;
            Ok(())
        }
        (AnyImage::U8(_), true) => Err(encode(
            "an 8-bit image is written as PNG (give OUT.png)".into(),
        )),
        (other, false) => Err(encode(format!(
            "PNG holds 8-bit images; this is {} (write OUT.exr, or end the chain with \
             --op normalize depth=u8)",
            other.shape()
        ))),
        (AnyImage::F32(i), true) => {
            let names: &[&str] = match i.channels() {
                1 => &["Y"],
                2 => &["Y", "A"],
                3 => &["R", "G", "B"],
                _ => &["R", "G", "B", "A"],
            };
            let c = i.channels() as usize;
            let channels = names
                .iter()
                .enumerate()
                .map(|(k, n)| {
                    let plane = i.data().iter().skip(k).step_by(c).copied().collect();
                    (*n, FlatSamples::F32(plane))
                })
                .collect();
            write_exr_channels(set, path, i.width(), i.height(), channels)
        }
        (AnyImage::U32(i), true) => write_exr_channels(
            set,
            path,
            i.width(),
            i.height(),
            vec![("label", FlatSamples::U32(i.data().to_vec()))],
        ),
    }
}

fn write_exr_channels(
    set: &mut FileSet,
    path: &Path,
    width: u32,
    height: u32,
    channels: Vec<(&str, FlatSamples)>,
) -> Result<(), ImageIoError> {
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = channels
        .into_iter()
        .map(|(name, sample_data)| AnyChannel {
            name: Text::from(name),
            sample_data,
            quantize_linearly: false,
            sampling: Vec2(1, 1),
        })
        .collect();
    let layer = Layer::new(
        (width as usize, height as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    let file = ExrFile::from_layer(layer);
    set.write(path, |writer| {
        file.write().to_buffered(writer).map_err(|e| match e {
            exr::error::Error::Io(source) => FileError::on("write", path)(source).into(),
            other => ImageIoError::Encode {
                path: path.to_path_buf(),
                reason: other.to_string(),
            },
        })
    })
}
