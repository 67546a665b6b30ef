//! Industrial Data Matrix codes on spheres and cylinders: the method of Dita, Otesteanu,
//! Quint and Annamdevula, "A Scanning Method for Industrial Data Matrix Codes marked on
//! Spherical Surfaces" (the third seed document), one module per step of its Fig. 2, plus
//! the generator of test images with ground truth.
//!
//! - [`encode`] / [`decode`]: text <-> ECC 200 module matrix (`datamatrix` crate).
//! - [`grid`]: the surfaces and the imaginary grid of module centres (§2, §6).
//! - [`dlt`]: the 3x4 projection by DLT with Hartley normalisation and SVD (§6, eqs. 4-5).

pub mod decode;
pub mod dlt;
pub mod encode;
pub mod grid;

pub use encode::Shape;

/// A Data Matrix as modules: `rows x cols`, row-major, row 0 at the top (the clock track),
/// `true` for a dark module.
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ModuleMatrix {
    /// Rows of modules.
    pub rows: usize,
    /// Columns of modules.
    pub cols: usize,
    /// `rows * cols` modules, row-major; `true` = dark.
    pub dark: Vec<bool>,
}

/// Width of the quiet zone ISO/IEC 16022 requires around a symbol, in modules.
pub const QUIET_ZONE: usize = 1;

impl ModuleMatrix {
    /// Module `(r, c)`; `false` (light, the quiet zone) outside the matrix.
    #[must_use]
    pub fn get(&self, r: isize, c: isize) -> bool {
        if r < 0 || c < 0 || r as usize >= self.rows || c as usize >= self.cols {
            return false;
        }
        self.dark[r as usize * self.cols + c as usize]
    }

    /// The matrix surrounded by `q` light modules on every side.
    #[must_use]
    pub fn with_quiet_zone(&self, q: usize) -> ModuleMatrix {
        let (rows, cols) = (self.rows + 2 * q, self.cols + 2 * q);
        let dark = (0..rows * cols)
            .map(|i| {
                self.get(
                    (i / cols) as isize - q as isize,
                    (i % cols) as isize - q as isize,
                )
            })
            .collect();
        ModuleMatrix { rows, cols, dark }
    }

    /// Modules that differ from `other` (`None` when the sizes differ).
    #[must_use]
    pub fn differences(&self, other: &ModuleMatrix) -> Option<usize> {
        ((self.rows, self.cols) == (other.rows, other.cols)).then(|| {
            self.dark
                .iter()
                .zip(&other.dark)
                .filter(|(a, b)| a != b)
                .count()
        })
    }
}

/// What went wrong, with the step of the method that failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DmcError {
    /// Nothing to encode.
    #[error("encode: the text is empty")]
    EmptyText,
    /// The text does not fit the largest allowed symbol.
    #[error("encode: text of {len} bytes is too long for the largest {shape:?} symbol (it holds at least {capacity} bytes of any kind)")]
    TextTooLong {
        /// Bytes of text.
        len: usize,
        /// Shapes allowed.
        shape: Shape,
        /// Guaranteed capacity in bytes.
        capacity: usize,
    },
    /// A parameter is out of its range.
    #[error("{step}: {what} must be {requirement}, got {value}")]
    InvalidParameter {
        /// The step.
        step: &'static str,
        /// Which parameter.
        what: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// The projection could not be estimated.
    #[error("dlt: {0}")]
    Dlt(String),
    /// The module matrix does not decode.
    #[error("decode: {0}")]
    Decode(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quiet_zone_and_differences() {
        let m = ModuleMatrix {
            rows: 2,
            cols: 3,
            dark: vec![true, false, true, true, true, false],
        };
        let q = m.with_quiet_zone(2);
        assert_eq!((q.rows, q.cols), (6, 7));
        assert_eq!(q.dark.iter().filter(|d| **d).count(), 4);
        assert!(q.get(2, 2) && !q.get(2, 3) && q.get(3, 3) && !q.get(0, 0));
        assert_eq!(m.differences(&m), Some(0));
        assert_eq!(m.differences(&q), None);
    }
}
