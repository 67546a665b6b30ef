//! Decoding (paper §7, the end of Fig. 2: "DMC Matrix" to text): the module matrix read by
//! relocation is decoded by the `datamatrix` crate (module placement, Reed-Solomon error
//! correction, data decodation), the same crate that encodes.
//!
//! The fixed modules (finder L, clock tracks, alignment patterns) carry no data but the crate
//! refuses a matrix where any of them is wrong, so they are counted and restored first: their
//! layout is known from the size alone ([`super::encode::fixed_module`]).
//!
//! Module errors before error correction are measured without knowing what was encoded: the
//! codewords read from the matrix are corrected by the crate's Reed-Solomon decoder, and every
//! bit that correction flipped is one data module read wrong.

use datamatrix::placement::MatrixMap;
use datamatrix::{errorcode, DataMatrix};

use super::encode::{data_regions, fixed_module};
use super::{DmcError, ModuleMatrix};

/// A decoded symbol.
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Decoded {
    /// The text (the decoded bytes as UTF-8).
    pub text: String,
    /// Fixed modules (finder, clock tracks, alignment) that were read wrong and restored.
    pub fixed_errors: usize,
    /// Data modules that Reed-Solomon correction flipped (module errors before correction).
    pub data_errors: usize,
}

/// Decodes a module matrix (no quiet zone).
///
/// # Errors
/// [`DmcError::Decode`] naming the reason: a size that is not an allowed symbol, too many
/// errors for Reed-Solomon, undecodable data or text that is not UTF-8.
pub fn decode(matrix: &ModuleMatrix) -> Result<Decoded, DmcError> {
    let (rows, cols) = (matrix.rows, matrix.cols);
    if data_regions(rows, cols).is_none() || matrix.dark.len() != rows * cols {
        return Err(DmcError::Decode(format!(
            "{rows}x{cols} is not an allowed Data Matrix size"
        )));
    }
    let mut bits = matrix.dark.clone();
    let mut fixed_errors = 0;
    for r in 0..rows {
        for c in 0..cols {
            if let Some(d) = fixed_module(rows, cols, r, c) {
                if bits[r * cols + c] != d {
                    fixed_errors += 1;
                    bits[r * cols + c] = d;
                }
            }
        }
    }
    let (map, size) = MatrixMap::<bool>::try_from_bits(&bits, cols)
        .map_err(|e| DmcError::Decode(format!("module placement: {e:?}")))?;
    let read = map.codewords();
    let mut corrected = read.clone();
    errorcode::decode_error(&mut corrected, size)
        .map_err(|e| DmcError::Decode(format!("error correction failed: {e:?}")))?;
    let data_errors = read
        .iter()
        .zip(&corrected)
        .map(|(a, b)| (a ^ b).count_ones() as usize)
        .sum();
    let bytes = DataMatrix::decode(&bits, cols)
        .map_err(|e| DmcError::Decode(format!("data decodation: {e:?}")))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| DmcError::Decode(format!("decoded bytes are not UTF-8: {e}")))?;
    Ok(Decoded {
        text,
        fixed_errors,
        data_errors,
    })
}

#[cfg(test)]
mod tests {
    use super::super::encode::{encode, Shape};
    use super::*;

    #[test]
    fn round_trip_every_shape() {
        for (text, shape) in [
            ("HELLO", Shape::Square),
            ("imsynth DMC 0123456789", Shape::Square),
            ("RECT-42", Shape::Rectangular),
            (&"x".repeat(140), Shape::Square),
            ("\u{e9}t\u{e9}", Shape::Any),
        ] {
            let m = encode(text, shape).expect("fits");
            let d = decode(&m).expect("decodes");
            assert_eq!(d.text, text);
            assert_eq!((d.fixed_errors, d.data_errors), (0, 0));
        }
    }

    #[test]
    fn flipped_modules_are_counted_and_corrected() {
        let m = encode("COUNT THE FLIPS 2024", Shape::Square).expect("fits");
        let mut bad = m.clone();
        // Three data modules (not fixed) and one finder module.
        let mut flipped = 0;
        for r in 0..m.rows {
            for c in 0..m.cols {
                if fixed_module(m.rows, m.cols, r, c).is_none() && flipped < 3 && (r + c) % 7 == 3 {
                    bad.dark[r * m.cols + c] ^= true;
                    flipped += 1;
                }
            }
        }
        bad.dark[(m.rows - 1) * m.cols + 3] ^= true;
        let d = decode(&bad).expect("correctable");
        assert_eq!(d.text, "COUNT THE FLIPS 2024");
        assert_eq!((d.fixed_errors, d.data_errors), (1, 3));
    }

    #[test]
    fn wrong_size_and_garbage_are_errors() {
        let m = ModuleMatrix {
            rows: 11,
            cols: 11,
            dark: vec![false; 121],
        };
        assert!(matches!(decode(&m), Err(DmcError::Decode(_))));
        let mut m = encode("GARBAGE IN", Shape::Square).expect("fits");
        for (i, d) in m.dark.iter_mut().enumerate() {
            *d = (i * 7919) % 3 == 0;
        }
        assert!(matches!(decode(&m), Err(DmcError::Decode(_))));
    }
}
