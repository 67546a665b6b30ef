//! Layouts the image kernels share with `shaders/image/` (DESIGN §10): the push-constant block,
//! sample formats, the device row pitch and the instruction set of the pointwise interpreter
//! (`shaders/image/pointwise.comp`), whose per-pixel functions are the CPU functions of
//! [`super::colour`], [`super::arith`], [`super::segment`], [`super::histogram`] and
//! [`super::noise`].
//!
//! On the device an image is rows of [`pitch`] pixels (the width rounded up to 4) of
//! interleaved samples; 8-bit samples are packed four to a `u32`, little end first, so a group
//! of 4 pixels of `c` channels is exactly `c` words.

/// Push constants of every image kernel (GLSL twin: `Push` in `shaders/image/image.glsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ImagePush {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Channels of the source.
    pub channels: u32,
    /// Pixels per device row (multiple of 4).
    pub pitch: u32,
    /// Source sample format ([`format`]).
    pub src_format: u32,
    /// Destination sample format.
    pub dst_format: u32,
    /// Destination channels.
    pub dst_channels: u32,
    /// Kernel-specific mode.
    pub mode: u32,
    /// Kernel size (filters).
    pub ksize: u32,
    /// Border code ([`super::Border::code`]).
    pub border: u32,
    /// Constant border value.
    pub border_value: f32,
    /// A count (instructions, taps, chunks).
    pub count: u32,
    /// Invocations per dispatch row of 2D grids.
    pub row_width: u32,
    /// Kernel-specific words (floats as bits).
    pub p: [u32; 19],
}

/// Sample formats on the device.
pub mod format {
    /// 8-bit, four per word.
    pub const U8: u32 = 0;
    /// 32-bit float.
    pub const F32: u32 = 1;
    /// 32-bit unsigned (labels).
    pub const U32: u32 = 2;
}

/// Pixels per device row: the width rounded up to a multiple of 4.
#[must_use]
pub fn pitch(width: u32) -> u32 {
    width.div_ceil(4) * 4
}

/// Words of the pointwise interpreter's instructions.
pub const INSTR_WORDS: usize = 16;

/// Opcodes of `shaders/image/pointwise.comp`; the arguments of each are listed in the shader.
pub mod opcode {
    /// RGB(A) to grey.
    pub const GRAY: u32 = 1;
    /// RGB(A) to HSV.
    pub const HSV: u32 = 2;
    /// RGB(A) to YUV.
    pub const YUV: u32 = 3;
    /// HSV to RGB.
    pub const RGB_FROM_HSV: u32 = 4;
    /// YUV to RGB.
    pub const RGB_FROM_YUV: u32 = 5;
    /// Grey to RGB.
    pub const RGB_FROM_GRAY: u32 = 6;
    /// add, sub, mul, div.
    pub const ARITH: u32 = 7;
    /// and, or, xor.
    pub const LOGIC: u32 = 8;
    /// not.
    pub const NOT: u32 = 9;
    /// Fixed threshold.
    pub const THRESHOLD: u32 = 10;
    /// Multi-threshold.
    pub const MULTI: u32 = 11;
    /// Per-channel lookup table from the values buffer (equalisation).
    pub const LUT: u32 = 12;
    /// Binary threshold at a threshold from the values buffer (Otsu).
    pub const OTSU: u32 = 13;
    /// `fma(v, scale, shift)` with coefficients from the values buffer (normalisation).
    pub const NORMALIZE: u32 = 14;
    /// Adaptive threshold against the operand image (the local mean).
    pub const ADAPTIVE: u32 = 15;
    /// Gaussian noise.
    pub const NOISE_GAUSS: u32 = 16;
    /// Salt-and-pepper noise.
    pub const NOISE_SP: u32 = 17;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_block_is_128_bytes() {
        // The push-constant limit every Vulkan device guarantees; std430 packs the 32 words.
        assert_eq!(std::mem::size_of::<ImagePush>(), 128);
        assert_eq!(std::mem::offset_of!(ImagePush, row_width), 48);
        assert_eq!(std::mem::offset_of!(ImagePush, p), 52);
        assert_eq!(pitch(1), 4);
        assert_eq!(pitch(8), 8);
    }
}
