//! Images of course chapter I.2 (the pixels every operation reads and writes) and the rounding,
//! saturation and border rules shared by all operations.
//!
//! An [`Image<T>`] is `width x height` pixels of `channels` interleaved samples, row 0 at the
//! top, pixel `(x, y)` channel `c` at `data[(y * width + x) * channels + c]`. Three sample
//! types are used: `u8` (8-bit PNG), `f32` (EXR channels; colour in `[0, 1]`) and `u32`
//! (labels of connected components). Conversions:
//!
//! - [`Image::<u8>::to_f32`]: `v / 255` (OpenCV's `convertTo(CV_32F, 1/255.)`);
//! - [`Image::<f32>::to_u8`]: `saturate(round_half_even(v * 255))`, NaN to 0 (OpenCV's
//!   `convertTo(CV_8U, 255)`: `saturate_cast<uchar>` rounds half to even with `cvRound`);
//! - [`Image::<f32>::from_u16`]: `v / 65535` for 16-bit PNG samples;
//! - [`split`](Image::split) and [`merge`](Image::merge) of channels.

use super::error::{ImageError, Result};

/// A sample type an image can hold.
pub trait Sample: Copy + Default + PartialEq + std::fmt::Debug + Send + Sync + 'static {
    /// Its [`SampleType`].
    const TYPE: SampleType;
}

impl Sample for u8 {
    const TYPE: SampleType = SampleType::U8;
}
impl Sample for f32 {
    const TYPE: SampleType = SampleType::F32;
}
impl Sample for u32 {
    const TYPE: SampleType = SampleType::U32;
}

/// The sample type of an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SampleType {
    /// 8-bit unsigned.
    U8,
    /// 32-bit float.
    F32,
    /// 32-bit unsigned (labels).
    U32,
}

impl std::fmt::Display for SampleType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::U8 => "u8",
            Self::F32 => "f32",
            Self::U32 => "u32",
        })
    }
}

/// `width x height` pixels of `channels` interleaved samples, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image<T> {
    width: u32,
    height: u32,
    channels: u32,
    data: Vec<T>,
}

/// An 8-bit image.
pub type ImageU8 = Image<u8>;
/// A 32-bit float image.
pub type ImageF32 = Image<f32>;
/// A label image (0 = background, components 1..=n).
pub type LabelImage = Image<u32>;

/// `width * height * channels`, or `None` past `usize`.
fn sample_count(width: u32, height: u32, channels: u32) -> Option<usize> {
    (width as usize)
        .checked_mul(height as usize)?
        .checked_mul(channels as usize)
}

impl<T: Sample> Image<T> {
    /// An image over `data` (interleaved, row 0 at the top).
    ///
    /// # Errors
    /// Channels outside 1..=4, or `data` not `width * height * channels` long.
    pub fn new(width: u32, height: u32, channels: u32, data: Vec<T>) -> Result<Self> {
        if !(1..=4).contains(&channels) {
            return Err(ImageError::Channels {
                what: format!("{width}x{height} image"),
                channels,
            });
        }
        match sample_count(width, height, channels) {
            Some(n) if n == data.len() => Ok(Self {
                width,
                height,
                channels,
                data,
            }),
            needed => Err(ImageError::DataSize {
                width,
                height,
                channels,
                needed: needed.map_or_else(|| "more than usize::MAX".into(), |n| n.to_string()),
                got: data.len(),
            }),
        }
    }

    /// An image with every sample `value`: the one constructor that allocates a new image, so
    /// every operation's output is checked here against the host memory budget
    /// ([`crate::memory`]) before its samples are allocated.
    ///
    /// # Errors
    /// Channels outside 1..=4, a size past `usize`, or [`ImageError::Memory`].
    pub fn filled(width: u32, height: u32, channels: u32, value: T) -> Result<Self> {
        let n = sample_count(width, height, channels).ok_or_else(|| ImageError::DataSize {
            width,
            height,
            channels,
            needed: "more than usize::MAX".into(),
            got: 0,
        })?;
        crate::memory::check(
            || format!("a {width}x{height} image of {channels} channels"),
            crate::memory::bytes_of::<T>(n as u128),
        )?;
        Self::new(width, height, channels, vec![value; n])
    }

    /// An image whose sample `(x, y, c)` is `f(x, y, c)`.
    ///
    /// # Errors
    /// As [`Image::filled`].
    pub fn from_fn(
        width: u32,
        height: u32,
        channels: u32,
        mut f: impl FnMut(u32, u32, u32) -> T,
    ) -> Result<Self> {
        let mut image = Self::filled(width, height, channels, T::default())?;
        for y in 0..height {
            for x in 0..width {
                for c in 0..channels {
                    let i = image.index(x, y, c);
                    image.data[i] = f(x, y, c);
                }
            }
        }
        Ok(image)
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Samples per pixel (1 to 4).
    #[must_use]
    pub fn channels(&self) -> u32 {
        self.channels
    }

    /// Number of pixels.
    #[must_use]
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The samples, interleaved, row 0 first.
    #[must_use]
    pub fn data(&self) -> &[T] {
        &self.data
    }

    /// The samples, mutable (the shape is fixed).
    #[must_use]
    pub fn data_mut(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// The samples, by value.
    #[must_use]
    pub fn into_data(self) -> Vec<T> {
        self.data
    }

    /// Index of sample `(x, y, c)` in [`Image::data`].
    #[must_use]
    pub fn index(&self, x: u32, y: u32, c: u32) -> usize {
        (y as usize * self.width as usize + x as usize) * self.channels as usize + c as usize
    }

    /// Sample `(x, y, c)`. Panics out of range (callers index inside the image).
    #[must_use]
    pub fn get(&self, x: u32, y: u32, c: u32) -> T {
        self.data[self.index(x, y, c)]
    }

    /// Sets sample `(x, y, c)`. Panics out of range.
    pub fn set(&mut self, x: u32, y: u32, c: u32, value: T) {
        let i = self.index(x, y, c);
        self.data[i] = value;
    }

    /// An image of the same shape with every sample mapped by `f`.
    #[must_use]
    pub fn map<U: Sample>(&self, f: impl Fn(T) -> U) -> Image<U> {
        Image {
            width: self.width,
            height: self.height,
            channels: self.channels,
            data: self.data.iter().map(|&v| f(v)).collect(),
        }
    }

    /// An image of this width and height with `channels` channels and `data`, for results of
    /// the operations (which keep the shape consistent by construction).
    pub(crate) fn with_data<U: Sample>(&self, channels: u32, data: Vec<U>) -> Image<U> {
        debug_assert_eq!(data.len(), self.pixel_count() * channels as usize);
        Image {
            width: self.width,
            height: self.height,
            channels,
            data,
        }
    }

    /// The channels as single-channel images.
    #[must_use]
    pub fn split(&self) -> Vec<Image<T>> {
        let n = self.channels as usize;
        (0..n)
            .map(|c| self.with_data(1, self.data.iter().skip(c).step_by(n).copied().collect()))
            .collect()
    }

    /// Interleaves single-channel images of one size into one image.
    ///
    /// # Errors
    /// No image or more than 4, an image with several channels, or sizes that differ.
    pub fn merge(planes: &[Image<T>]) -> Result<Self> {
        let first = planes.first().ok_or_else(|| ImageError::Channels {
            what: "merge".into(),
            channels: 0,
        })?;
        let n = u32::try_from(planes.len()).unwrap_or(u32::MAX);
        if n > 4 {
            return Err(ImageError::Channels {
                what: "merge".into(),
                channels: n,
            });
        }
        for p in planes {
            if p.channels != 1 || p.width != first.width || p.height != first.height {
                return Err(ImageError::ShapeMismatch {
                    op: "merge",
                    expected: shape_of(first),
                    got: shape_of(p),
                });
            }
        }
        let mut data = Vec::with_capacity(first.pixel_count() * planes.len());
        for i in 0..first.pixel_count() {
            data.extend(planes.iter().map(|p| p.data[i]));
        }
        Ok(first.with_data(n, data))
    }

    /// Whether `other` has the same width, height and channels.
    #[must_use]
    pub fn same_shape<U>(&self, other: &Image<U>) -> bool {
        (self.width, self.height, self.channels) == (other.width, other.height, other.channels)
    }
}

/// `WxH, C channels, type` for messages.
pub(crate) fn shape_of<T: Sample>(image: &Image<T>) -> String {
    format!(
        "{}x{}, {} channel{}, {}",
        image.width,
        image.height,
        image.channels,
        if image.channels == 1 { "" } else { "s" },
        T::TYPE
    )
}

impl Image<u8> {
    /// `v / 255` per sample.
    #[must_use]
    pub fn to_f32(&self) -> Image<f32> {
        self.map(|v| f32::from(v) / 255.0)
    }
}

impl Image<f32> {
    /// `saturate(round_half_even(v * 255))` per sample (NaN to 0).
    #[must_use]
    pub fn to_u8(&self) -> Image<u8> {
        self.map(|v| saturate_u8(v * 255.0))
    }

    /// 16-bit samples (PNG) as `v / 65535`.
    ///
    /// # Errors
    /// As [`Image::new`].
    pub fn from_u16(width: u32, height: u32, channels: u32, data: &[u16]) -> Result<Self> {
        Self::new(
            width,
            height,
            channels,
            data.iter().map(|&v| f32::from(v) / 65535.0).collect(),
        )
    }
}

/// An image of any sample type: what a chain of operations passes along.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyImage {
    /// 8-bit samples.
    U8(ImageU8),
    /// 32-bit float samples.
    F32(ImageF32),
    /// Labels.
    U32(LabelImage),
}

impl AnyImage {
    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        match self {
            Self::U8(i) => i.width(),
            Self::F32(i) => i.width(),
            Self::U32(i) => i.width(),
        }
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        match self {
            Self::U8(i) => i.height(),
            Self::F32(i) => i.height(),
            Self::U32(i) => i.height(),
        }
    }

    /// Channels per pixel.
    #[must_use]
    pub fn channels(&self) -> u32 {
        match self {
            Self::U8(i) => i.channels(),
            Self::F32(i) => i.channels(),
            Self::U32(i) => i.channels(),
        }
    }

    /// The sample type.
    #[must_use]
    pub fn sample_type(&self) -> SampleType {
        match self {
            Self::U8(_) => SampleType::U8,
            Self::F32(_) => SampleType::F32,
            Self::U32(_) => SampleType::U32,
        }
    }

    /// `WxH, C channels, type` for messages.
    #[must_use]
    pub fn shape(&self) -> String {
        match self {
            Self::U8(i) => shape_of(i),
            Self::F32(i) => shape_of(i),
            Self::U32(i) => shape_of(i),
        }
    }
}

impl From<ImageU8> for AnyImage {
    fn from(i: ImageU8) -> Self {
        Self::U8(i)
    }
}
impl From<ImageF32> for AnyImage {
    fn from(i: ImageF32) -> Self {
        Self::F32(i)
    }
}
impl From<LabelImage> for AnyImage {
    fn from(i: LabelImage) -> Self {
        Self::U32(i)
    }
}

/// OpenCV's `saturate_cast<uchar>(float)`: round half to even (`cvRound`), clamp to
/// `[0, 255]`; NaN gives 0 (`cvRound(NaN)` is `INT_MIN`, saturated to 0).
#[must_use]
pub fn saturate_u8(v: f32) -> u8 {
    if v.is_nan() {
        return 0;
    }
    v.round_ties_even().clamp(0.0, 255.0) as u8
}

/// [`saturate_u8`] for `f64` (`saturate_cast<uchar>(double)`).
#[must_use]
pub fn saturate_u8_f64(v: f64) -> u8 {
    if v.is_nan() {
        return 0;
    }
    v.round_ties_even().clamp(0.0, 255.0) as u8
}

/// `saturate_cast<uchar>(int)`: clamp to `[0, 255]`.
#[must_use]
pub fn saturate_u8_i32(v: i32) -> u8 {
    v.clamp(0, 255) as u8
}

/// How a neighbourhood reads past the image edge (OpenCV's `BorderTypes`), with `abcdefgh` the
/// row and `|` the edge.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Border {
    /// `gfedcb|abcdefgh|gfedcba` (OpenCV's `BORDER_REFLECT_101`, its default and ours).
    #[default]
    Reflect101,
    /// `fedcba|abcdefgh|hgfedcb` (`BORDER_REFLECT`).
    Reflect,
    /// `aaaaaa|abcdefgh|hhhhhhh` (`BORDER_REPLICATE`).
    Replicate,
    /// `iiiiii|abcdefgh|iiiiiii` with `i` the value (`BORDER_CONSTANT`; saturated for 8-bit).
    Constant(f32),
}

impl Border {
    /// The sample index that position `p` of a row of `len` reads, or `None` for the constant
    /// (OpenCV's `borderInterpolate`; a row of one pixel reflects onto itself).
    #[must_use]
    pub fn index(self, p: i64, len: u32) -> Option<u32> {
        let n = i64::from(len);
        if (0..n).contains(&p) {
            return Some(p as u32);
        }
        match self {
            Self::Constant(_) => None,
            Self::Replicate => Some(if p < 0 { 0 } else { len - 1 }),
            Self::Reflect | Self::Reflect101 => {
                if len == 1 {
                    return Some(0);
                }
                let delta = i64::from(self == Self::Reflect101);
                let mut p = p;
                while !(0..n).contains(&p) {
                    p = if p < 0 {
                        -p - 1 + delta
                    } else {
                        n - 1 - (p - n) - delta
                    };
                }
                Some(p as u32)
            }
        }
    }

    /// The code of this border in the GPU parameter blocks (0 reflect-101, 1 reflect,
    /// 2 replicate, 3 constant).
    #[must_use]
    pub fn code(self) -> u32 {
        match self {
            Self::Reflect101 => 0,
            Self::Reflect => 1,
            Self::Replicate => 2,
            Self::Constant(_) => 3,
        }
    }

    /// The constant's value (0 for the other modes).
    #[must_use]
    pub fn value(self) -> f32 {
        match self {
            Self::Constant(v) => v,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn border_index_matches_opencv_examples() {
        // OpenCV's documentation of BorderTypes on "abcdefgh" (len 8).
        let row = |b: Border| -> Vec<Option<u32>> { (-3..11).map(|p| b.index(p, 8)).collect() };
        let s = |v: &[u32]| v.iter().map(|&i| Some(i)).collect::<Vec<_>>();
        assert_eq!(
            row(Border::Reflect101),
            s(&[3, 2, 1, 0, 1, 2, 3, 4, 5, 6, 7, 6, 5, 4])
        );
        assert_eq!(
            row(Border::Reflect),
            s(&[2, 1, 0, 0, 1, 2, 3, 4, 5, 6, 7, 7, 6, 5])
        );
        assert_eq!(
            row(Border::Replicate),
            s(&[0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7, 7])
        );
        assert_eq!(Border::Constant(9.0).index(-1, 8), None);
        // Reflections fold repeatedly on short rows; one pixel reflects onto itself.
        assert_eq!(Border::Reflect101.index(-5, 3), Some(1));
        assert_eq!(Border::Reflect101.index(7, 1), Some(0));
    }

    #[test]
    fn saturate_rounds_half_to_even_and_clamps() {
        assert_eq!(
            [0.5, 1.5, 2.5, -0.5, 254.5, 255.5, 1e9, -7.0, f32::NAN].map(saturate_u8),
            [0, 2, 2, 0, 254, 255, 255, 0, 0]
        );
    }

    #[test]
    fn new_checks_shape_and_split_merge_round_trip() {
        assert!(ImageU8::new(2, 2, 3, vec![0; 11]).is_err());
        assert!(ImageU8::new(2, 2, 5, vec![0; 20]).is_err());
        let img = ImageU8::from_fn(3, 2, 3, |x, y, c| (x * 10 + y * 100 + c) as u8).unwrap();
        let planes = img.split();
        assert_eq!(planes.len(), 3);
        assert_eq!(planes[2].get(1, 1, 0), 112);
        assert_eq!(ImageU8::merge(&planes).unwrap(), img);
    }

    #[test]
    fn unit_conversions_round_trip_8_bit() {
        let img = ImageU8::from_fn(16, 16, 1, |x, y, _| (y * 16 + x) as u8).unwrap();
        assert_eq!(img.to_f32().to_u8(), img);
        let f = ImageF32::from_u16(1, 1, 1, &[65535]).unwrap();
        assert_eq!(f.data(), &[1.0]);
    }
}
