//! Relocating the module positions (paper §7): the imaginary grid is projected into the
//! image with `P`; "using a frame, one searches in rows and columns for each dot creating a
//! matrix of coordinates of the dotted and un-dotted modules. The size of the frame is equal
//! with the distance between the modules. The center of the frame follows the predicted grid".
//! A module whose frame holds an object is a one, an empty frame a zero.
//!
//! The correction between assumed and computed centres (§1: "if the surface considered is not
//! a perfect sphere then the results are not accurate. To overcome this using an error
//! correction based on the assumed centers and the computed centers a better approximation is
//! obtained"): the text gives no formula. We carry the error forward in the scanning order:
//! module `(r, c)` is looked for at its projection plus the mean offset (computed minus
//! assumed centre) of its already scanned neighbours `(r, c-1)`, `(r-1, c-1)`, `(r-1, c)`,
//! `(r-1, c+1)` that held an object, so a grid that drifts from the real modules (a surface
//! that is not the model's, an inexact `P`) is followed module by module. The computed centre
//! is the frame's iterative centroid ([`super::scan::measure_frame`]); an offset larger than
//! 0.4 module is not trusted.
//!
//! The module's value: set when at least half of the central half of its frame is set.

use glam::DVec2;

use super::dlt::{project, Matrix34};
use super::grid::{ModuleGrid, Surface};
use super::localise::Mask;
use super::scan::{central_fill, measure_frame};
use super::ModuleMatrix;

/// The relocated symbol.
#[derive(Clone, Debug, PartialEq)]
pub struct Relocated {
    /// The module matrix read.
    pub modules: ModuleMatrix,
    /// Where each module was looked at (projection plus correction), row-major.
    pub centres: Vec<DVec2>,
    /// The projections of the imaginary grid, row-major (the predicted grid).
    pub predicted: Vec<DVec2>,
}

/// Relocates every module of `grid` on `surface` seen through `p` (module docs).
#[must_use]
pub fn relocate(
    mask: &Mask,
    p: &Matrix34,
    grid: &ModuleGrid,
    surface: &Surface,
    correct: bool,
) -> Relocated {
    let (rows, cols) = (grid.rows, grid.cols);
    let proj =
        |r: f64, c: f64| project(p, grid.centre(surface, r, c)).unwrap_or(DVec2::splat(f64::NAN));
    let predicted: Vec<DVec2> = (0..rows * cols)
        .map(|i| proj((i / cols) as f64, (i % cols) as f64))
        .collect();
    let mut offset: Vec<Option<DVec2>> = vec![None; rows * cols];
    let mut centres = vec![DVec2::ZERO; rows * cols];
    let mut dark = vec![false; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let i = r * cols + c;
            let (rf, cf) = (r as f64, c as f64);
            // Local module axes from the projected grid.
            let du = proj(rf, cf + 0.5) - proj(rf, cf - 0.5);
            let dv = proj(rf + 0.5, cf) - proj(rf - 0.5, cf);
            let pitch = 0.5 * (du.length() + dv.length());
            let u = du.normalize_or(DVec2::X);
            let v = dv.normalize_or(DVec2::Y);
            let mut corr = DVec2::ZERO;
            if correct {
                let near: Vec<DVec2> = [(0, -1), (-1, -1), (-1, 0), (-1, 1)]
                    .iter()
                    .filter_map(|(dr, dc)| {
                        let (rr, cc) = (r as isize + dr, c as isize + dc);
                        (rr >= 0 && cc >= 0 && (cc as usize) < cols)
                            .then(|| offset[rr as usize * cols + cc as usize])
                            .flatten()
                    })
                    .collect();
                if !near.is_empty() {
                    corr = near.iter().copied().sum::<DVec2>() / near.len() as f64;
                }
            }
            let assumed = predicted[i] + corr;
            centres[i] = assumed;
            if !assumed.is_finite() || !(pitch > 0.0) {
                continue;
            }
            dark[i] = central_fill(mask, assumed, u, v, 0.5 * pitch) >= 0.5;
            if dark[i] && correct {
                let m = measure_frame(mask, assumed, u, pitch, 2);
                let total = m.centre - predicted[i];
                if m.found && !m.spans_along && total.length() < 0.4 * pitch {
                    offset[i] = Some(total);
                } else if m.found {
                    offset[i] = Some(corr);
                }
            }
        }
    }
    Relocated {
        modules: ModuleMatrix { rows, cols, dark },
        centres,
        predicted,
    }
}
