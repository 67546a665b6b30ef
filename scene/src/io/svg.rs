//! SVG files of line drawings: the chains as polylines, visible and hidden runs in separate
//! groups (the text from `imsynth_kernel::line_drawing::svg`), written atomically.

use std::path::Path;

use crate::error::FileError;
use crate::io::atomic_write::write_bytes_atomically;

/// Writes the SVG `text` to `path`, whole or not at all.
///
/// # Errors
/// The file cannot be written.
pub fn write_svg(path: &Path, text: &str) -> Result<(), FileError> {
    write_bytes_atomically(path, text.as_bytes())
}
