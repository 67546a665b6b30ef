//! Image processing and analysis (course chapter I.2): the CPU reference of every image
//! operation, one module per family, and the [`Op`] chain the command line and the GPU run.
//!
//! Conventions (details in each module and in `docs/image.md`):
//! - [`Image<T>`]: `u8`, `f32` or `u32` (labels) samples, 1 to 4 interleaved channels, row 0
//!   at the top; colour is RGB(A) (OpenCV's `COLOR_RGB2*` codes; OpenCV's own images are BGR).
//! - Where OpenCV 4 defines an operation, 8-bit results are bit-equal to OpenCV 4.6 (Debian 12's
//!   `python3-opencv`, the oracle of `tests/tests/image_opencv.rs`) and f32 results agree
//!   within a stated tolerance; the module docs say where and why we depart.
//! - Borders: reflect-101 (`gfedcb|abcdefgh|gfedcba`) unless an operation says otherwise.
//! - Rounding: `saturate(round_half_even(v))` into 8 bits (OpenCV's `saturate_cast`).

pub mod arith;
pub mod colour;
pub mod contour;
mod error;
pub mod filter;
pub mod gpu;
pub mod histogram;
pub mod label;
pub mod morphology;
pub mod noise;
pub mod op;
pub mod segment;
pub mod types;

pub use error::{ImageError, Result};
pub use label::{Component, Connectivity, Labels};
pub use op::{run_chain, run_chain_with, ChainOutput, Op, OpOutput};
pub use types::{AnyImage, Border, Image, ImageF32, ImageU8, LabelImage, SampleType};
