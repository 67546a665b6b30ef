//! Host <-> device layout of images (DESIGN §10): rows of `pitch(width)` pixels, 8-bit samples
//! packed four to a word (little end first), f32 and u32 samples one per word; padding zero.

use imsynth_kernel::image::gpu::{format, pitch};
use imsynth_kernel::image::{AnyImage, Image, ImageError, SampleType};

/// The device format of a sample type.
#[must_use]
pub fn format_of(ty: SampleType) -> u32 {
    match ty {
        SampleType::U8 => format::U8,
        SampleType::F32 => format::F32,
        SampleType::U32 => format::U32,
    }
}

/// Words of a device image (`None` past `u64`).
#[must_use]
pub fn image_words(width: u32, height: u32, channels: u32, ty: SampleType) -> Option<u64> {
    let row = u64::from(pitch(width)) * u64::from(channels);
    let row = if ty == SampleType::U8 { row / 4 } else { row };
    row.checked_mul(u64::from(height))
}

/// The device words of `image`.
#[must_use]
pub fn pack(image: &AnyImage) -> Vec<u32> {
    let (w, h, c) = (
        image.width() as usize,
        image.height() as usize,
        image.channels() as usize,
    );
    let p = pitch(image.width()) as usize;
    match image {
        AnyImage::U8(i) => {
            let mut bytes = vec![0_u8; p * c * h];
            for y in 0..h {
                bytes[y * p * c..][..w * c].copy_from_slice(&i.data()[y * w * c..][..w * c]);
            }
            bytes
                .chunks_exact(4)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect()
        }
        AnyImage::F32(i) => padded(i.data().iter().map(|v| v.to_bits()).collect(), w, h, c, p),
        AnyImage::U32(i) => padded(i.data().to_vec(), w, h, c, p),
    }
}

fn padded(words: Vec<u32>, w: usize, h: usize, c: usize, p: usize) -> Vec<u32> {
    let mut out = vec![0_u32; p * c * h];
    for y in 0..h {
        out[y * p * c..][..w * c].copy_from_slice(&words[y * w * c..][..w * c]);
    }
    out
}

/// The image held by device `words`.
///
/// # Errors
/// Never for words of the right length (the shape is the caller's).
pub fn unpack(
    words: &[u32],
    width: u32,
    height: u32,
    channels: u32,
    ty: SampleType,
) -> Result<AnyImage, ImageError> {
    let (w, h, c) = (width as usize, height as usize, channels as usize);
    let p = pitch(width) as usize;
    Ok(match ty {
        SampleType::U8 => {
            let bytes: Vec<u8> = words.iter().flat_map(|x| x.to_le_bytes()).collect();
            let mut data = Vec::with_capacity(w * h * c);
            for y in 0..h {
                data.extend_from_slice(&bytes[y * p * c..][..w * c]);
            }
            AnyImage::U8(Image::new(width, height, channels, data)?)
        }
        SampleType::F32 => {
            let mut data = Vec::with_capacity(w * h * c);
            for y in 0..h {
                data.extend(
                    words[y * p * c..][..w * c]
                        .iter()
                        .map(|&b| f32::from_bits(b)),
                );
            }
            AnyImage::F32(Image::new(width, height, channels, data)?)
        }
        SampleType::U32 => {
            let mut data = Vec::with_capacity(w * h * c);
            for y in 0..h {
                data.extend_from_slice(&words[y * p * c..][..w * c]);
            }
            AnyImage::U32(Image::new(width, height, channels, data)?)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use imsynth_kernel::image::ImageU8;

    #[test]
    fn pack_round_trips_with_padding() {
        let img =
            AnyImage::U8(ImageU8::from_fn(5, 3, 3, |x, y, c| (x * 40 + y * 7 + c) as u8).unwrap());
        let words = pack(&img);
        assert_eq!(
            words.len() as u64,
            image_words(5, 3, 3, SampleType::U8).unwrap()
        );
        assert_eq!(unpack(&words, 5, 3, 3, SampleType::U8).unwrap(), img);
    }
}
