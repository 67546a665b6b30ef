//! Industrial Data Matrix codes on spheres and cylinders: the method of Dita, Otesteanu,
//! Quint and Annamdevula, "A Scanning Method for Industrial Data Matrix Codes marked on
//! Spherical Surfaces" (the third seed document), one module per step of its Fig. 2, plus
//! the generator of test images with ground truth.
//!
//! - [`encode`] / [`decode`]: text <-> ECC 200 module matrix (`datamatrix` crate).
//! - [`grid`]: the surfaces and the imaginary grid of module centres (§2, §6).
//! - [`dlt`]: the 3x4 projection by DLT with Hartley normalisation and SVD (§6, eqs. 4-5).
//! - [`mark`]: test images: the symbol on a surface as a [`crate::scene::Scene`] with ground
//!   truth, and the degradations.
//! - [`localise`]: coarse localisation (§2) on the image front end ([`FrontEnd`]).
//! - [`scan`]: scanning along the four edges, eqs. 1-3 (§3).
//! - [`control_points`]: the fifteen control points (§4).
//! - [`classify`]: planar / cylindrical / spherical from the edge residuals (§5, Table 1).
//! - [`relocate`]: the grid projected with `P` and the modules relocated (§7).
//! - [`overlay`]: the debug pictures (Figs. 5-7).
//! - [`read_with`]: every step in order, with timings, into a [`Reading`].

pub mod classify;
pub mod control_points;
pub mod decode;
pub mod dlt;
pub mod encode;
pub mod grid;
pub mod localise;
pub mod mark;
pub mod overlay;
#[cfg(test)]
mod pipeline_tests;
pub mod relocate;
pub mod scan;
pub mod study;

use std::time::Instant;

use glam::DVec2;

pub use classify::Classification;
pub use control_points::ControlPoint;
pub use dlt::{Matrix34, Method};
pub use encode::Shape;
pub use grid::{CylinderAxis, ModuleGrid, Surface};
pub use localise::{Cpu, FrontEnd, Mask};
pub use mark::{generate, mark, Degradations, GenerateOptions, Marked, Style, Truth};

/// A grey 8-bit image, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GreyImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` grey levels.
    pub pixels: Vec<u8>,
}

/// The kind of surface a symbol is on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum SurfaceKind {
    /// Flat.
    Plane,
    /// A cylinder.
    Cylinder,
    /// A sphere.
    #[default]
    Sphere,
}

/// Which surface model the reader uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum SurfaceChoice {
    /// The one the classification gives (the others are tried after it if it fails).
    #[default]
    Auto,
    /// A plane.
    Plane,
    /// A cylinder of the given radius (axis from the classification).
    Cylinder,
    /// A sphere of the given radius.
    Sphere,
}

/// The reader's inputs besides the image (`imsynth dmc read`'s options).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ReadOptions {
    /// Radius of the surface (needed for cylinders and spheres).
    pub radius: Option<f64>,
    /// Real symbol width, same unit.
    pub symbol_size: f64,
    /// Surface model.
    pub surface: SurfaceChoice,
    /// Adaptive-threshold block size (odd); `None`: a quarter of the smaller image side.
    pub threshold_block: Option<u32>,
    /// Adaptive-threshold offset in grey levels.
    pub threshold_c: f64,
    /// Standard deviation (pixels) of the Gaussian smoothing before the threshold of the
    /// second attempt, made when the reading of the image as it is fails; 0 for no second
    /// attempt. Sensor noise of sigma 8 grey levels crosses the offset `threshold_c` and the
    /// closing joins it into one region, so no noisy case of a 24-case study (plane, cylinder
    /// and sphere at arc/R 0.2 to 1.6, view 0 to 45 degrees, noise 0 and 8) was read without
    /// smoothing; smoothing alone (every reading) read 13 of them at 0.7, 11 at 1.0 and 1.4, 9
    /// at 2.0, but lost cases the unsmoothed image reads (module counts off by one in the edge
    /// scan), hence the second attempt (docs/dmc.md, `imsynth dmc study`).
    pub smooth_sigma: f64,
    /// Whether relocation applies the correction between assumed and computed centres.
    pub correct: bool,
}

impl ReadOptions {
    /// The options with the defaults for everything but the three the paper needs.
    #[must_use]
    pub fn new(radius: Option<f64>, symbol_size: f64, surface: SurfaceChoice) -> Self {
        Self {
            radius,
            symbol_size,
            surface,
            threshold_block: None,
            threshold_c: 8.0,
            smooth_sigma: 0.7,
            correct: true,
        }
    }
}

/// Time spent in one step.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct StepTime {
    /// The step.
    pub step: &'static str,
    /// Milliseconds.
    pub ms: f64,
}

/// Everything the reader found (`imsynth dmc read --json`).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Reading {
    /// The decoded text.
    pub text: String,
    /// Corner module centres: top-left, top-right, bottom-right, bottom-left (the L corner).
    pub corners: [[f64; 2]; 4],
    /// Module rows and columns read from the clock tracks.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Module pitch along the edges, pixels.
    pub pitch_px: f64,
    /// Every module found along the edges.
    pub edge_modules: Vec<[f64; 2]>,
    /// The fifteen control points.
    pub control_points: Vec<ControlPoint>,
    /// The surface classification.
    pub classification: Classification,
    /// The surface model used.
    pub surface: Surface,
    /// The 3x4 projection of the code's local frame into the image.
    pub p: Matrix34,
    /// DLT or, for coplanar control points, a homography.
    pub method: Method,
    /// RMS reprojection error of the control points, pixels.
    pub reprojection_rms: f64,
    /// The module matrix read (before the fixed patterns are restored).
    pub modules: ModuleMatrix,
    /// The predicted grid (projections), row-major.
    pub predicted: Vec<[f64; 2]>,
    /// Where each module was read (predicted plus correction), row-major.
    pub module_centres: Vec<[f64; 2]>,
    /// Fixed modules read wrong.
    pub fixed_errors: usize,
    /// Data modules corrected by Reed-Solomon.
    pub data_errors: usize,
    /// Time per step.
    pub timings: Vec<StepTime>,
}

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
    /// No symbol in the image.
    #[error("localise: no symbol found: {0}")]
    NotFound(String),
    /// The symbol touches the image border.
    #[error("localise: the symbol is partly outside the image (region corners {corners:?})")]
    PartlyOutside {
        /// Corners of the region that touches the border.
        corners: [[f64; 2]; 4],
    },
    /// The edges could not be scanned.
    #[error("scan: {0}")]
    Scan(String),
    /// The control points do not fit the surface of the given radius.
    #[error("dlt: the control points do not fit a {surface} of radius {radius}: reprojection RMS {rms_px:.2} px for modules of {pitch_px:.1} px (wrong radius or surface?)")]
    RadiusMismatch {
        /// The surface tried.
        surface: &'static str,
        /// The radius given.
        radius: f64,
        /// RMS of the control points.
        rms_px: f64,
        /// Module pitch.
        pitch_px: f64,
    },
    /// The input image is unusable.
    #[error("image: {0}")]
    Image(String),
    /// The renderer or the image front end failed.
    #[error("render: {0}")]
    Render(String),
}

/// Largest control-point RMS, in module pitches, for which the surface model is accepted.
pub const MAX_CONTROL_RMS: f64 = 0.3;

fn surface_name(s: &Surface) -> &'static str {
    match s {
        Surface::Plane => "plane",
        Surface::Cylinder { .. } => "cylinder",
        Surface::Sphere { .. } => "sphere",
    }
}

/// Reads the Data Matrix in `image` with the given front end, every step of the paper in
/// order (module docs).
///
/// # Errors
/// A [`DmcError`] that names the step: bad options or image, no symbol, symbol partly
/// outside, edges not scanned, control points that do not fit the surface (wrong radius),
/// a matrix that does not decode.
pub fn read_with(
    image: &GreyImage,
    opts: &ReadOptions,
    front: &dyn FrontEnd,
) -> Result<Reading, DmcError> {
    let bad = |what: &'static str, requirement: &'static str, value: f64| {
        Err(DmcError::InvalidParameter {
            step: "read",
            what,
            requirement,
            value,
        })
    };
    if !(opts.symbol_size > 0.0) || !opts.symbol_size.is_finite() {
        return bad("symbol_size", "finite and > 0", opts.symbol_size);
    }
    if let Some(r) = opts.radius {
        if !(r > 0.0) || !r.is_finite() {
            return bad("radius", "finite and > 0", r);
        }
    }
    let needs_radius = matches!(
        opts.surface,
        SurfaceChoice::Cylinder | SurfaceChoice::Sphere
    );
    if needs_radius && opts.radius.is_none() {
        return bad("radius", "given for a cylinder or a sphere", f64::NAN);
    }
    let (w, h) = (image.width as usize, image.height as usize);
    if w < 16 || h < 16 || image.pixels.len() != w * h {
        return Err(DmcError::Image(format!(
            "{}x{} image with {} pixels (at least 16x16, one byte per pixel)",
            image.width,
            image.height,
            image.pixels.len()
        )));
    }
    if !(opts.smooth_sigma >= 0.0) || !opts.smooth_sigma.is_finite() {
        return bad("smooth_sigma", "finite and >= 0", opts.smooth_sigma);
    }
    // The image as it is first; a reading that fails is tried again on the smoothed image,
    // and where both fail the first error stands.
    match read_once(image, opts, front, 0.0) {
        Err(first) if opts.smooth_sigma > 0.0 => {
            read_once(image, opts, front, opts.smooth_sigma).map_err(|_| first)
        }
        result => result,
    }
}

/// One reading of the image smoothed by a Gaussian of `sigma` pixels (none for 0), every step
/// of the paper in order, the options already checked.
fn read_once(
    image: &GreyImage,
    opts: &ReadOptions,
    front: &dyn FrontEnd,
    sigma: f64,
) -> Result<Reading, DmcError> {
    let (w, h) = (image.width as usize, image.height as usize);
    let mut timings = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |step: &'static str, timings: &mut Vec<StepTime>| {
        timings.push(StepTime {
            step,
            ms: clock.elapsed().as_secs_f64() * 1e3,
        });
        clock = Instant::now();
    };

    // Coarse localisation.
    let block = opts
        .threshold_block
        .unwrap_or(((w.min(h) / 4) | 1).max(3) as u32);
    let mask = localise::threshold(front, image, sigma, block, opts.threshold_c)?;
    lap("threshold", &mut timings);
    let region = |mask: &Mask,
                  lap: &mut dyn FnMut(&'static str, &mut Vec<StepTime>),
                  timings: &mut Vec<StepTime>| {
        let run = localise::run_pitch(mask)
            .ok_or_else(|| DmcError::NotFound("no dark structure after thresholding".into()))?;
        let size = (2.0 * run.round() + 1.0).clamp(3.0, 255.0) as u32;
        let closed = localise::close(front, mask, size)?;
        lap("close", timings);
        let labels = localise::label(front, &closed)?;
        lap("label", timings);
        let located = localise::locate(&labels, w, h, (w * h / 400).max(100));
        lap("corners", timings);
        Ok::<_, DmcError>((closed, located?))
    };
    // Dark background that reaches the image border (past the limb of a curved part, the
    // part's shaded side) can join the symbol in the closing, which then touches the border
    // too. Then the dark structures that touch the border are dropped from the mask and the
    // region is looked for again; a symbol that really is partly outside still is, and the
    // first error stands.
    let (mask, closed, located) = match region(&mask, &mut lap, &mut timings) {
        Ok((closed, located)) => (mask, closed, located),
        Err(first @ DmcError::PartlyOutside { .. }) => {
            let inner = localise::clear_border(front, &mask)?;
            lap("clear_border", &mut timings);
            match region(&inner, &mut lap, &mut timings) {
                Ok((closed, located)) => (inner, closed, located),
                Err(_) => return Err(first),
            }
        }
        Err(e) => return Err(e),
    };

    // Edges, control points, classification.
    let scanned = scan::scan(&mask, &closed, &located.corners)?;
    lap("scan", &mut timings);
    let control = control_points::control_points(&scanned);
    lap("control_points", &mut timings);
    let classification = classify::classify(&scanned);
    lap("classify", &mut timings);

    let grid = ModuleGrid::new(scanned.rows, scanned.cols, opts.symbol_size);
    let axis = classification.axis;
    let model = |kind: SurfaceKind| match (kind, opts.radius) {
        (SurfaceKind::Plane, _) | (_, None) => Surface::Plane,
        (SurfaceKind::Cylinder, Some(radius)) => Surface::Cylinder { radius, axis },
        (SurfaceKind::Sphere, Some(radius)) => Surface::Sphere { radius },
    };
    let candidates: Vec<Surface> = match opts.surface {
        SurfaceChoice::Plane => vec![Surface::Plane],
        SurfaceChoice::Cylinder => vec![model(SurfaceKind::Cylinder)],
        SurfaceChoice::Sphere => vec![model(SurfaceKind::Sphere)],
        SurfaceChoice::Auto => {
            let mut c = vec![model(classification.kind)];
            for k in [
                SurfaceKind::Sphere,
                SurfaceKind::Cylinder,
                SurfaceKind::Plane,
            ] {
                let s = model(k);
                if !c.contains(&s) {
                    c.push(s);
                }
            }
            c
        }
    };
    let image_pts: Vec<DVec2> = control.iter().map(ControlPoint::p).collect();
    let lines: Vec<Option<DVec2>> = control
        .iter()
        .map(|c| c.line.map(DVec2::from_array))
        .collect();
    let mut first_error = None;
    for surface in candidates {
        let world: Vec<_> = control
            .iter()
            .map(|c| grid.centre(&surface, c.row as f64, c.col as f64))
            .collect();
        let attempt = (|| {
            let est = dlt::estimate_lines(&world, &image_pts, &lines)?;
            if est.rms > MAX_CONTROL_RMS * scanned.pitch {
                return Err(DmcError::RadiusMismatch {
                    surface: surface_name(&surface),
                    radius: surface.radius().unwrap_or(f64::INFINITY),
                    rms_px: est.rms,
                    pitch_px: scanned.pitch,
                });
            }
            let rel = relocate::relocate(&mask, &est.p, &grid, &surface, opts.correct);
            let dec = decode::decode(&rel.modules)?;
            Ok((est, rel, dec))
        })();
        match attempt {
            Ok((est, rel, dec)) => {
                lap("dlt_relocate_decode", &mut timings);
                let arr = |v: &[DVec2]| v.iter().map(|p| p.to_array()).collect::<Vec<_>>();
                return Ok(Reading {
                    text: dec.text,
                    corners: scanned.corners().map(|c| c.to_array()),
                    rows: scanned.rows,
                    cols: scanned.cols,
                    pitch_px: scanned.pitch,
                    edge_modules: scanned.modules().iter().map(|(_, m)| m.pos).collect(),
                    control_points: control,
                    classification,
                    surface,
                    p: est.p,
                    method: est.method,
                    reprojection_rms: est.rms,
                    modules: rel.modules,
                    predicted: arr(&rel.predicted),
                    module_centres: arr(&rel.centres),
                    fixed_errors: dec.fixed_errors,
                    data_errors: dec.data_errors,
                    timings,
                });
            }
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    Err(first_error.unwrap_or_else(|| DmcError::Scan("no surface model to try".into())))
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
