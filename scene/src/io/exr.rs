//! imsynth's EXR files (DESIGN §7): one part, scan lines, ZIP (16 lines) compression, the
//! channels of a [`Framebuffer`] and text attributes naming the device, driver, scene hash and
//! program version.
//!
//! | channel                              | type | content                                   |
//! |--------------------------------------|------|-------------------------------------------|
//! | `R` `G` `B` `A`                      | f32  | linear colour                             |
//! | `Z`                                  | f32  | view-space depth, `+inf` where no hit     |
//! | `normal.X` `normal.Y` `normal.Z`     | f32  | world-space unit normal, 0 where no hit   |
//! | `id`                                 | u32  | object index + 1, 0 = background          |
//! | `prim`                               | u32  | triangle index + 1, 0 = background        |
//!
//! Writing is atomic ([`crate::io::atomic_write`]). Reading checks the header before decoding (one part,
//! flat, sides within `MAX_IMAGE_SIDE`, lossless compression, exactly these channels with these
//! types, a file long enough for the pixel count it claims) and runs the decoder under
//! `catch_unwind`, because the `exr` crate can panic on some corrupt inputs; such a panic
//! becomes an [`ImageIoError::Invalid`] (the default panic hook still prints its message).

use std::collections::BTreeMap;
use std::io::Cursor;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use exr::image::{AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer};
use exr::math::Vec2;
use exr::meta::attribute::ChannelList;
use exr::meta::attribute::{AttributeValue, Compression, SampleType, Text};
use exr::meta::header::LayerAttributes;
use exr::meta::MetaData;
// The builder traits of `exr::prelude` (`read()`, `.write()` and their steps).
use exr::prelude::traits::*;
use exr::prelude::SmallVec;
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::scene::MAX_IMAGE_SIDE;

use crate::error::ImageIoError;
use crate::io::atomic_write::write_bytes_atomically;
use crate::io::input::{read_input, InputKind};

/// Header attribute naming the device that rendered the image.
pub const ATTR_DEVICE: &str = "imsynth.device";
/// Header attribute naming the device's driver.
pub const ATTR_DRIVER: &str = "imsynth.driver";
/// Header attribute with the scene file's hash, `fnv1a64:<16 hex digits>`
/// (see [`crate::format::source_hash`]).
pub const ATTR_SCENE_HASH: &str = "imsynth.scene_hash";
/// Header attribute with the imsynth version that wrote the file.
pub const ATTR_VERSION: &str = "imsynth.version";

/// The f32 channels, in the order they are stored in a [`Framebuffer`] pixel.
const FLOAT_CHANNELS: [&str; 8] = ["R", "G", "B", "A", "Z", "normal.X", "normal.Y", "normal.Z"];
/// The u32 channels.
const UINT_CHANNELS: [&str; 2] = ["id", "prim"];
/// Bytes per pixel over all channels (every channel is 32 bits).
const BYTES_PER_PIXEL: u64 = 4 * (FLOAT_CHANNELS.len() + UINT_CHANNELS.len()) as u64;

/// What the header records about where an image came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExrMetadata {
    /// Device name (`imsynth.device`).
    pub device: String,
    /// Driver name and version (`imsynth.driver`).
    pub driver: String,
    /// FNV-1a 64 hash of the scene file bytes (`imsynth.scene_hash`).
    pub scene_hash: u64,
    /// Program version (`imsynth.version`).
    pub version: String,
}

impl ExrMetadata {
    /// The four attributes as (name, text) pairs; the hash as `fnv1a64:` and 16 hex digits.
    #[must_use]
    pub fn attributes(&self) -> [(&'static str, String); 4] {
        [
            (ATTR_DEVICE, self.device.clone()),
            (ATTR_DRIVER, self.driver.clone()),
            (ATTR_SCENE_HASH, format!("fnv1a64:{:016x}", self.scene_hash)),
            (ATTR_VERSION, self.version.clone()),
        ]
    }
}

/// An EXR file read back: the framebuffer and every text attribute of its header.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrImage {
    /// The channels.
    pub framebuffer: Framebuffer,
    /// Text attributes by name (the `imsynth.*` ones and any others).
    pub attributes: BTreeMap<String, String>,
}

/// EXR text is Latin-1: characters outside it become `?`.
fn latin1(s: &str) -> Text {
    let bytes = s
        .chars()
        .map(|c| u8::try_from(u32::from(c)).unwrap_or(b'?'))
        .collect();
    Text::from_bytes_unchecked(bytes)
}

/// Checks that every channel array of `fb` has `width * height` entries and the size is not 0.
fn check_framebuffer(fb: &Framebuffer) -> Result<(), String> {
    let n = fb.width as usize * fb.height as usize;
    let lens = [
        fb.color.len(),
        fb.depth.len(),
        fb.normal.len(),
        fb.id.len(),
        fb.prim.len(),
    ];
    if n == 0 || lens.iter().any(|&l| l != n) {
        return Err(format!(
            "framebuffer {}x{} has channel lengths {lens:?} (colour, depth, normal, id, prim)",
            fb.width, fb.height
        ));
    }
    Ok(())
}

/// The layer holding `fb`'s ten channels and `meta`'s attributes.
fn layer(fb: &Framebuffer, meta: &ExrMetadata) -> Layer<AnyChannels<FlatSamples>> {
    // pLinear off for every channel (OpenEXR's default; only a hint for lossy compressors).
    let channel = |name: &str, sample_data| AnyChannel {
        name: latin1(name),
        sample_data,
        quantize_linearly: false,
        sampling: Vec2(1, 1),
    };
    let f32_channel = |name: &str, get: &dyn Fn(usize) -> f32| {
        channel(name, FlatSamples::F32((0..fb.len()).map(get).collect()))
    };
    let mut channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (k, name) in FLOAT_CHANNELS.iter().enumerate() {
        let channel = match k {
            0..=3 => f32_channel(name, &|i| fb.color[i][k]),
            4 => f32_channel(name, &|i| fb.depth[i]),
            _ => f32_channel(name, &|i| fb.normal[i][k - 5]),
        };
        channels.push(channel);
    }
    channels.push(channel("id", FlatSamples::U32(fb.id.clone())));
    channels.push(channel("prim", FlatSamples::U32(fb.prim.clone())));
    let mut attributes = LayerAttributes::default();
    for (name, value) in meta.attributes() {
        attributes
            .other
            .insert(latin1(name), AttributeValue::Text(latin1(&value)));
    }
    let size = (fb.width as usize, fb.height as usize);
    Layer::new(
        size,
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    )
}

/// Writes `framebuffer` to `path` as an imsynth EXR (see the module docs), atomically.
///
/// # Errors
/// As [`encode_exr`], or [`ImageIoError::File`] when the file cannot be created or written. On
/// error no partial file or temporary file remains.
pub fn write_exr(
    path: &Path,
    framebuffer: &Framebuffer,
    meta: &ExrMetadata,
) -> Result<(), ImageIoError> {
    let bytes = encode_exr(path, framebuffer, meta)?;
    Ok(write_bytes_atomically(path, &bytes)?)
}

/// The bytes of the imsynth EXR of `framebuffer` (see the module docs); `path` names the file
/// in errors. The same framebuffer and metadata give the same bytes.
///
/// # Errors
/// [`ImageIoError::Encode`] for an empty or inconsistent framebuffer or an encoder failure.
pub fn encode_exr(
    path: &Path,
    framebuffer: &Framebuffer,
    meta: &ExrMetadata,
) -> Result<Vec<u8>, ImageIoError> {
    let encode = |reason: String| ImageIoError::Encode {
        path: path.to_path_buf(),
        reason,
    };
    check_framebuffer(framebuffer).map_err(encode)?;
    let image = Image::from_layer(layer(framebuffer, meta));
    let mut bytes = Cursor::new(Vec::new());
    image
        .write()
        .to_buffered(&mut bytes)
        .map_err(|e| encode(e.to_string()))?;
    let mut bytes = bytes.into_inner();
    sort_header_attributes(&mut bytes).map_err(encode)?;
    Ok(bytes)
}

/// Puts the attributes of a single-part EXR header in name order, in place, so the file's
/// bytes do not depend on the order the `exr` crate takes them from its `HashMap` (random per
/// process). The header keeps its length, so the offset table after it stays right; OpenEXR
/// itself writes attributes in name order.
///
/// A header is the magic number and version (8 bytes), then attributes, each `name\0
/// type\0 size(i32 LE) value[size]`, and an empty name (one zero byte) after the last.
fn sort_header_attributes(bytes: &mut [u8]) -> Result<(), String> {
    let broken = || "the encoder wrote a header that does not parse".to_string();
    let zero_after = |from: usize| -> Result<usize, String> {
        let rest = bytes.get(from..).ok_or_else(broken)?;
        rest.iter()
            .position(|&b| b == 0)
            .map(|i| from + i)
            .ok_or_else(broken)
    };
    let mut attributes: Vec<(usize, usize)> = Vec::new();
    let mut at = 8;
    while *bytes.get(at).ok_or_else(broken)? != 0 {
        let name_end = zero_after(at)?;
        let size_at = zero_after(name_end + 1)? + 1;
        let size = bytes
            .get(size_at..size_at + 4)
            .and_then(|b| <[u8; 4]>::try_from(b).ok())
            .map(i32::from_le_bytes)
            .and_then(|s| usize::try_from(s).ok())
            .ok_or_else(broken)?;
        let end = size_at + 4 + size;
        if end > bytes.len() {
            return Err(broken());
        }
        attributes.push((at, end));
        at = end;
    }
    let name = |&(start, _): &(usize, usize)| {
        let n = &bytes[start..];
        n[..n.iter().position(|&b| b == 0).unwrap_or(0)].to_vec()
    };
    attributes.sort_by_key(name);
    let sorted: Vec<u8> = attributes
        .iter()
        .flat_map(|&(start, end)| bytes[start..end].iter().copied())
        .collect();
    bytes[8..at].copy_from_slice(&sorted);
    Ok(())
}

/// Reads an imsynth EXR file (see [`decode_exr`]).
///
/// # Errors
/// [`ImageIoError::File`] when the file cannot be read or is not a regular file,
/// [`ImageIoError::Invalid`] over
/// [`MAX_IMAGE_FILE_BYTES`](crate::io::input::MAX_IMAGE_FILE_BYTES), else as [`decode_exr`].
pub fn read_exr(path: &Path) -> Result<ExrImage, ImageIoError> {
    let bytes = read_input(path, InputKind::Image, "read")?;
    decode_exr(&bytes, path)
}

/// Largest compression ratio we believe for a lossless EXR compression, to reject tiny corrupt
/// files whose header claims a huge image before allocating for it (zlib's maximum ratio is
/// about 1032:1, RLE's 64:1; 4096 leaves room for PIZ's run codes).
fn max_ratio(compression: Compression) -> Option<u64> {
    match compression {
        Compression::Uncompressed => Some(1),
        Compression::RLE => Some(64),
        Compression::ZIP1 | Compression::ZIP16 | Compression::PIZ => Some(4096),
        _ => None,
    }
}

/// Checks the channel list: exactly our ten channels, with our sample types, full resolution.
fn check_channels(channels: &ChannelList) -> Result<(), String> {
    let expected = FLOAT_CHANNELS
        .iter()
        .map(|&n| (n, SampleType::F32))
        .chain(UINT_CHANNELS.iter().map(|&n| (n, SampleType::U32)));
    let mut expected: Vec<(String, SampleType)> =
        expected.map(|(n, t)| (n.to_string(), t)).collect();
    expected.sort_by(|a, b| a.0.as_bytes().cmp(b.0.as_bytes()));
    let found: Vec<(String, SampleType)> = channels
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_type))
        .collect();
    if found != expected {
        let show = |v: &[(String, SampleType)]| {
            v.iter()
                .map(|(n, t)| format!("{n}:{t:?}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        return Err(format!(
            "channels are [{}], expected [{}]",
            show(&found),
            show(&expected)
        ));
    }
    if let Some(c) = channels.list.iter().find(|c| c.sampling != Vec2(1, 1)) {
        return Err(format!("channel {} is subsampled {:?}", c.name, c.sampling));
    }
    Ok(())
}

/// Validates the header before any pixel is decoded; returns the image size.
fn check_header(bytes: &[u8]) -> Result<(u32, u32), String> {
    let meta =
        MetaData::read_from_buffered(Cursor::new(bytes), false).map_err(|e| e.to_string())?;
    let [header] = meta.headers.as_slice() else {
        return Err(format!("{} parts, expected 1", meta.headers.len()));
    };
    if header.deep {
        return Err("deep data is not supported".into());
    }
    let Vec2(w, h) = header.layer_size;
    let side = |s: usize| {
        u32::try_from(s)
            .ok()
            .filter(|&s| (1..=MAX_IMAGE_SIDE).contains(&s))
    };
    let (Some(width), Some(height)) = (side(w), side(h)) else {
        return Err(format!(
            "image size {w}x{h} is outside 1..={MAX_IMAGE_SIDE} per side"
        ));
    };
    check_channels(&header.channels)?;
    let ratio = max_ratio(header.compression).ok_or_else(|| {
        format!(
            "compression {} is not a lossless one imsynth reads",
            header.compression
        )
    })?;
    let claimed = u64::from(width) * u64::from(height) * BYTES_PER_PIXEL;
    if (bytes.len() as u64) < claimed / ratio {
        return Err(format!(
            "truncated: {width}x{height} pixels need more than the file's {} bytes",
            bytes.len()
        ));
    }
    Ok((width, height))
}

/// The samples of channel `name` as `T`, checked for length `n`.
fn samples<'a, T>(
    channels: &'a AnyChannels<FlatSamples>,
    name: &str,
    n: usize,
    get: impl Fn(&'a FlatSamples) -> Option<&'a Vec<T>>,
) -> Result<&'a [T], String> {
    let channel = channels
        .list
        .iter()
        .find(|c| c.name.to_string() == name)
        .ok_or_else(|| format!("channel {name} is missing"))?;
    let v =
        get(&channel.sample_data).ok_or_else(|| format!("channel {name} has the wrong type"))?;
    if v.len() != n {
        return Err(format!(
            "channel {name} has {} samples, expected {n}",
            v.len()
        ));
    }
    Ok(v)
}

/// Decodes and checks the pixels after [`check_header`] accepted the header.
fn decode_checked(bytes: &[u8], width: u32, height: u32) -> Result<ExrImage, String> {
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .non_parallel()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| e.to_string())?;
    let [layer] = image.layer_data.as_slice() else {
        return Err(format!("{} layers, expected 1", image.layer_data.len()));
    };
    let n = width as usize * height as usize;
    let f = |name| {
        samples(&layer.channel_data, name, n, |s| {
            if let FlatSamples::F32(v) = s {
                Some(v)
            } else {
                None
            }
        })
    };
    let u = |name| {
        samples(&layer.channel_data, name, n, |s| {
            if let FlatSamples::U32(v) = s {
                Some(v)
            } else {
                None
            }
        })
    };
    let [r, g, b, a, z, nx, ny, nz] = FLOAT_CHANNELS;
    let (r, g, b, a, z) = (f(r)?, f(g)?, f(b)?, f(a)?, f(z)?);
    let (nx, ny, nz) = (f(nx)?, f(ny)?, f(nz)?);
    let framebuffer = Framebuffer {
        width,
        height,
        color: (0..n).map(|i| [r[i], g[i], b[i], a[i]]).collect(),
        depth: z.to_vec(),
        normal: (0..n).map(|i| [nx[i], ny[i], nz[i]]).collect(),
        id: u("id")?.to_vec(),
        prim: u("prim")?.to_vec(),
    };
    let mut attributes = BTreeMap::new();
    let others = image.attributes.other.iter().chain(&layer.attributes.other);
    for (name, value) in others {
        if let AttributeValue::Text(text) = value {
            attributes.insert(name.to_string(), text.to_string());
        }
    }
    Ok(ExrImage {
        framebuffer,
        attributes,
    })
}

/// Decodes an imsynth EXR from memory; `path` only names the file in errors. Never panics: a
/// panic inside the `exr` crate is caught and reported as corrupt data.
///
/// # Errors
/// [`ImageIoError::Invalid`] when the bytes are not an EXR, are truncated or corrupt, or are an
/// EXR without exactly imsynth's channels (names and types as in the module docs).
pub fn decode_exr(bytes: &[u8], path: &Path) -> Result<ExrImage, ImageIoError> {
    let invalid = |reason: String| ImageIoError::Invalid {
        path: path.to_path_buf(),
        reason,
    };
    /// The decoder's verdict: its reason, or a caught panic (the exr crate can panic on
    /// corrupt input), as "not a readable imsynth EXR".
    fn unreadable<T>(decoded: std::thread::Result<Result<T, String>>) -> Result<T, String> {
        match decoded {
            Ok(Ok(value)) => Ok(value),
            Ok(Err(reason)) => Err(format!("not a readable imsynth EXR: {reason}")),
            Err(_) => {
                Err("not a readable imsynth EXR: corrupt data (the EXR decoder panicked)".into())
            }
        }
    }
    let (width, height) = unreadable(catch_unwind(|| check_header(bytes))).map_err(invalid)?;
    // The decoded channels and the framebuffer made of them: ten 4-byte samples a pixel each.
    let pixels = u128::from(width) * u128::from(height);
    imsynth_kernel::memory::check(
        || format!("decoding its {width}x{height} pixels"),
        pixels * 80,
    )
    .map_err(|e| invalid(e.to_string()))?;
    unreadable(catch_unwind(AssertUnwindSafe(|| {
        decode_checked(bytes, width, height)
    })))
    .map_err(invalid)
}
