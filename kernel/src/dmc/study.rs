//! The accuracy study of the reader (issue 17 §3, `imsynth dmc study`): symbols generated on
//! planes, cylinders and spheres over a grid of arc/R, view angles and noise levels, read back,
//! and scored against their ground truth: decoded or not (and the step that failed), module
//! errors before error correction, the predicted grid's RMS distance to the true module
//! centres, and whether the surface was classified right.

use glam::DVec2;

use super::{
    generate, read_with, Degradations, FrontEnd, GenerateOptions, ReadOptions, Reading,
    SurfaceChoice, SurfaceKind, Truth,
};

/// The text every study symbol encodes (a 16x16 symbol).
pub const STUDY_TEXT: &str = "IMSYNTH-17";

/// One generated case.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct StudyCase {
    /// The surface.
    pub surface: SurfaceKind,
    /// Symbol width over radius (1 on a plane, where it has no effect).
    pub arc: f64,
    /// Camera angle from the surface normal at the symbol centre, degrees.
    pub view_angle_deg: f64,
    /// Gaussian sensor noise, grey levels.
    pub noise: f64,
}

/// The score of one case.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct StudyRow {
    /// The case.
    pub case: StudyCase,
    /// Whether the exact text was read.
    pub decoded: bool,
    /// The reader's error, where it failed.
    pub failure: Option<String>,
    /// Modules read wrong before error correction (against the true matrix); `None` without a
    /// reading or with a matrix of another size.
    pub module_errors: Option<usize>,
    /// RMS distance in pixels of the predicted grid to the true module centres.
    pub reprojection_rms_px: Option<f64>,
    /// Whether the surface was classified as the one it is on.
    pub classified_right: Option<bool>,
    /// True module pitch in pixels.
    pub pitch_px: f64,
}

/// The RMS distance in pixels of a reading's predicted module centres to the true ones.
#[must_use]
pub fn gt_rms(reading: &Reading, truth: &Truth) -> f64 {
    let n = truth.centres.len().max(1) as f64;
    (reading
        .predicted
        .iter()
        .zip(&truth.centres)
        .map(|(p, q)| (DVec2::from_array(*p) - *q).length_squared())
        .sum::<f64>()
        / n)
        .sqrt()
}

/// The cases of every combination of the given surfaces, arcs (ignored for planes: one case
/// per view and noise), view angles and noise levels.
#[must_use]
pub fn cases(
    surfaces: &[SurfaceKind],
    arcs: &[f64],
    views: &[f64],
    noises: &[f64],
) -> Vec<StudyCase> {
    let mut out = Vec::new();
    for &surface in surfaces {
        let arcs: &[f64] = if surface == SurfaceKind::Plane {
            &[1.0]
        } else {
            arcs
        };
        for &arc in arcs {
            for &view_angle_deg in views {
                for &noise in noises {
                    out.push(StudyCase {
                        surface,
                        arc,
                        view_angle_deg,
                        noise,
                    });
                }
            }
        }
    }
    out
}

/// Generates `case` (480x480, printed squares, [`STUDY_TEXT`]), reads it with `front` and
/// scores the reading. A case that cannot be generated is scored as not decoded, with the
/// generator's error.
#[must_use]
pub fn run_case(case: StudyCase, front: &dyn FrontEnd) -> StudyRow {
    let opts = GenerateOptions {
        text: STUDY_TEXT.into(),
        surface: case.surface,
        arc: case.arc,
        view_angle_deg: case.view_angle_deg,
        degrade: Degradations {
            noise: case.noise,
            ..Degradations::default()
        },
        ..GenerateOptions::default()
    };
    let failed = |failure: String, pitch_px: f64| StudyRow {
        case,
        decoded: false,
        failure: Some(failure),
        module_errors: None,
        reprojection_rms_px: None,
        classified_right: None,
        pitch_px,
    };
    let (image, truth) = match generate(&opts) {
        Ok(g) => g,
        Err(e) => return failed(format!("generate: {e}"), f64::NAN),
    };
    let read = ReadOptions::new(truth.radius, truth.symbol_size, SurfaceChoice::Auto);
    match read_with(&image, &read, front) {
        Ok(r) => StudyRow {
            case,
            decoded: r.text == truth.text,
            failure: (r.text != truth.text).then(|| format!("read {:?}", r.text)),
            module_errors: r.modules.differences(&truth.modules),
            reprojection_rms_px: Some(gt_rms(&r, &truth)),
            classified_right: Some(r.classification.kind == case.surface),
            pitch_px: truth.pitch_px,
        },
        Err(e) => failed(e.to_string(), truth.pitch_px),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dmc::Cpu;

    #[test]
    fn the_grid_has_one_plane_case_per_view_and_noise() {
        let c = cases(
            &[SurfaceKind::Plane, SurfaceKind::Sphere],
            &[0.2, 0.4, 0.8],
            &[20.0, 40.0],
            &[0.0, 8.0],
        );
        assert_eq!(c.len(), 4 + 3 * 4);
        assert!(c
            .iter()
            .filter(|k| k.surface == SurfaceKind::Plane)
            .all(|k| k.arc == 1.0));
    }

    #[test]
    fn a_case_the_reader_reads_is_scored_right_and_one_it_fails_names_the_step() {
        let good = run_case(
            StudyCase {
                surface: SurfaceKind::Sphere,
                arc: 0.4,
                view_angle_deg: 20.0,
                noise: 0.0,
            },
            &Cpu,
        );
        assert!(good.decoded, "{good:?}");
        assert_eq!(good.module_errors, Some(0));
        assert_eq!(good.classified_right, Some(true));
        let rms = good.reprojection_rms_px.expect("a reading");
        assert!(
            rms > 0.0 && rms < good.pitch_px / 3.0,
            "{rms} at pitch {}",
            good.pitch_px
        );
        let bad = run_case(
            StudyCase {
                surface: SurfaceKind::Sphere,
                arc: 1.3,
                view_angle_deg: 20.0,
                noise: 8.0,
            },
            &Cpu,
        );
        assert!(!bad.decoded);
        assert!(
            bad.failure
                .as_deref()
                .is_some_and(|f| f.starts_with("scan")),
            "{bad:?}"
        );
    }
}
