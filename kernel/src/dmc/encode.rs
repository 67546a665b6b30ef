//! Encoding (paper §1-2, ISO/IEC 16022 ECC 200): text to a Data Matrix module matrix with
//! the `datamatrix` crate (data encodation, Reed-Solomon and module placement), restricted to
//! the sizes the paper's method is meant for: square 10x10 to 44x44 and the six standard
//! rectangles.

use datamatrix::{DataMatrix, SymbolList, SymbolSize};

use super::{DmcError, ModuleMatrix};

/// Which symbol shapes the encoder may choose from (it takes the smallest that fits).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Shape {
    /// Square 10x10 ... 44x44.
    #[default]
    Square,
    /// 8x18, 8x32, 12x26, 12x36, 16x36, 16x48.
    Rectangular,
    /// Either, whichever is smallest.
    Any,
}

/// The square sizes allowed (ISO 16022 Table 7 up to 44x44: one data region up to 26x26,
/// 2x2 regions from 32x32).
pub const SQUARE_SIZES: [SymbolSize; 13] = [
    SymbolSize::Square10,
    SymbolSize::Square12,
    SymbolSize::Square14,
    SymbolSize::Square16,
    SymbolSize::Square18,
    SymbolSize::Square20,
    SymbolSize::Square22,
    SymbolSize::Square24,
    SymbolSize::Square26,
    SymbolSize::Square32,
    SymbolSize::Square36,
    SymbolSize::Square40,
    SymbolSize::Square44,
];

/// The standard rectangular sizes (ISO 16022 Table 7, rows x columns).
pub const RECTANGULAR_SIZES: [SymbolSize; 6] = [
    SymbolSize::Rect8x18,
    SymbolSize::Rect8x32,
    SymbolSize::Rect12x26,
    SymbolSize::Rect12x36,
    SymbolSize::Rect16x36,
    SymbolSize::Rect16x48,
];

impl Shape {
    fn sizes(self) -> Vec<SymbolSize> {
        match self {
            Shape::Square => SQUARE_SIZES.to_vec(),
            Shape::Rectangular => RECTANGULAR_SIZES.to_vec(),
            Shape::Any => SQUARE_SIZES
                .iter()
                .chain(&RECTANGULAR_SIZES)
                .copied()
                .collect(),
        }
    }

    /// Bytes the largest allowed symbol holds in byte (base 256) encodation, the worst case
    /// (44x44: 144 data codewords, 2 of them for the base-256 latch and length; 16x48: 49).
    #[must_use]
    pub fn byte_capacity(self) -> usize {
        match self {
            Shape::Square | Shape::Any => 142,
            Shape::Rectangular => 47,
        }
    }
}

/// Encodes the bytes of `text` (no character-set conversion: UTF-8 bytes go in as they are)
/// into the smallest allowed symbol. The matrix has no quiet zone; see
/// [`ModuleMatrix::with_quiet_zone`].
///
/// # Errors
/// [`DmcError::TextTooLong`] when no allowed symbol holds the text; [`DmcError::EmptyText`]
/// for an empty text.
pub fn encode(text: &str, shape: Shape) -> Result<ModuleMatrix, DmcError> {
    encode_list(text, shape.sizes(), shape)
}

/// Encodes `text` into the square symbol of `modules x modules` modules.
///
/// # Errors
/// [`DmcError::InvalidParameter`] when `modules` is not an allowed square size (10, 12, ...,
/// 26, 32, 36, 40, 44); [`DmcError::TextTooLong`] when the text does not fit it.
pub fn encode_modules(text: &str, modules: usize) -> Result<ModuleMatrix, DmcError> {
    let size = SQUARE_SIZES
        .iter()
        .zip([10, 12, 14, 16, 18, 20, 22, 24, 26, 32, 36, 40, 44])
        .find(|(_, n)| *n == modules)
        .map(|(s, _)| *s)
        .ok_or(DmcError::InvalidParameter {
            step: "encode",
            what: "modules",
            requirement: "one of 10, 12, ..., 26, 32, 36, 40, 44",
            value: modules as f64,
        })?;
    encode_list(text, vec![size], Shape::Square)
}

fn encode_list(text: &str, sizes: Vec<SymbolSize>, shape: Shape) -> Result<ModuleMatrix, DmcError> {
    if text.is_empty() {
        return Err(DmcError::EmptyText);
    }
    let code =
        DataMatrix::encode(text.as_bytes(), SymbolList::with_whitelist(sizes)).map_err(|_| {
            DmcError::TextTooLong {
                len: text.len(),
                shape,
                capacity: shape.byte_capacity(),
            }
        })?;
    let bitmap = code.bitmap();
    Ok(ModuleMatrix {
        rows: bitmap.height(),
        cols: bitmap.width(),
        dark: bitmap.bits().to_vec(),
    })
}

/// Data regions (vertical, horizontal) of an allowed `rows x cols` symbol (ISO 16022
/// Table 7), `None` for any other size.
#[must_use]
pub fn data_regions(rows: usize, cols: usize) -> Option<(usize, usize)> {
    match (rows, cols) {
        (r, c) if r == c && (10..=26).contains(&r) && r % 2 == 0 => Some((1, 1)),
        (32 | 36 | 40 | 44, c) if c == rows => Some((2, 2)),
        (8, 18) | (12, 26) => Some((1, 1)),
        (8, 32) | (12, 36) | (16, 36) | (16, 48) => Some((1, 2)),
        _ => None,
    }
}

/// The fixed modules of an allowed symbol: every data region's finder L (left column and
/// bottom row dark) and clock track (top row dark on even region columns, right column dark
/// on odd region rows). `Some(dark)` for a fixed module, `None` for a data module.
#[must_use]
pub fn fixed_module(rows: usize, cols: usize, r: usize, c: usize) -> Option<bool> {
    let (v, h) = data_regions(rows, cols)?;
    let (hr, wr) = (rows / v, cols / h);
    let (rr, cc) = (r % hr, c % wr);
    if cc == 0 || rr == hr - 1 {
        Some(true)
    } else if rr == 0 {
        Some(cc % 2 == 0)
    } else if cc == wr - 1 {
        Some(rr % 2 == 1)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_fixed_patterns_match_the_crate() {
        for size in SQUARE_SIZES.iter().chain(&RECTANGULAR_SIZES) {
            let code = DataMatrix::encode(b"A", *size).expect("fits");
            let bm = code.bitmap();
            let (rows, cols) = (bm.height(), bm.width());
            assert!(data_regions(rows, cols).is_some(), "{rows}x{cols}");
            for r in 0..rows {
                for c in 0..cols {
                    if let Some(d) = fixed_module(rows, cols, r, c) {
                        assert_eq!(bm.bits()[r * cols + c], d, "{rows}x{cols} at ({r}, {c})");
                    }
                }
            }
        }
    }

    #[test]
    fn smallest_symbol_is_chosen_and_shape_respected() {
        let m = encode("123456", Shape::Square).expect("fits");
        assert_eq!((m.rows, m.cols), (10, 10));
        let m = encode("HELLO", Shape::Rectangular).expect("fits");
        assert!(m.rows < m.cols, "{}x{}", m.rows, m.cols);
        // The documented worst-case capacity (bytes >= 128, base 256) fits, one more byte
        // does not: 71 two-byte characters are 142 bytes, 72 are 144.
        assert!(encode(&"\u{e9}".repeat(71), Shape::Square).is_ok());
        assert!(encode(&"\u{e9}".repeat(72), Shape::Square).is_err());
        assert!(encode(&"\u{e9}".repeat(23), Shape::Rectangular).is_ok());
        assert!(encode(&"\u{e9}".repeat(24), Shape::Rectangular).is_err());
    }

    #[test]
    fn too_long_and_empty_are_errors() {
        let long = "x".repeat(5000);
        assert!(matches!(
            encode(&long, Shape::Square),
            Err(DmcError::TextTooLong { len: 5000, .. })
        ));
        assert!(matches!(encode("", Shape::Any), Err(DmcError::EmptyText)));
    }
}
