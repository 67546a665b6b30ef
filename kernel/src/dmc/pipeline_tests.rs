//! Tests of the reading steps on rendered images, with the ground truth as the oracle for
//! the image front end (a global threshold and the true symbol region instead of closing and
//! labelling), so the geometry is tested apart from `kernel::image`.

use glam::DVec2;

use super::dlt::project;
use super::study::gt_rms;
use super::*;
use crate::image::morphology::MorphOp;
use crate::image::{AnyImage, LabelImage, Op};

/// The front end with oracles: a global threshold halfway between the image's 5th and 95th
/// percentiles, and the true symbol region (the projected outline, quiet zone excluded) as
/// the closed and labelled image.
struct Oracle<'a> {
    truth: &'a Truth,
    width: usize,
    height: usize,
}

fn outline(t: &Truth) -> Vec<DVec2> {
    let (r, c) = (t.modules.rows as f64, t.modules.cols as f64);
    let grid = ModuleGrid::new(t.modules.rows, t.modules.cols, t.symbol_size);
    let steps = 64;
    let mut poly = Vec::new();
    let mut side = |from: (f64, f64), to: (f64, f64)| {
        for k in 0..steps {
            let f = k as f64 / steps as f64;
            let (rr, cc) = (from.0 + (to.0 - from.0) * f, from.1 + (to.1 - from.1) * f);
            if let Some(p) = project(&t.p, grid.centre(&t.surface, rr, cc)) {
                poly.push(p);
            }
        }
    };
    side((-0.5, -0.5), (-0.5, c - 0.5));
    side((-0.5, c - 0.5), (r - 0.5, c - 0.5));
    side((r - 0.5, c - 0.5), (r - 0.5, -0.5));
    side((r - 0.5, -0.5), (-0.5, -0.5));
    poly
}

fn inside(poly: &[DVec2], p: DVec2) -> bool {
    let mut odd = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            odd = !odd;
        }
    }
    odd
}

impl Oracle<'_> {
    /// A global threshold halfway between the 5th and 95th percentiles.
    fn threshold(&self, image: &AnyImage) -> Mask {
        let AnyImage::U8(grey) = image else {
            panic!(
                "the reader thresholds an 8-bit image, not {}",
                image.shape()
            );
        };
        let mut sorted = grey.data().to_vec();
        sorted.sort_unstable();
        let lo = f64::from(sorted[sorted.len() / 20]);
        let hi = f64::from(sorted[sorted.len() * 19 / 20]);
        let level = (lo + hi) / 2.0;
        Mask {
            width: self.width,
            height: self.height,
            set: grey.data().iter().map(|&v| f64::from(v) < level).collect(),
        }
    }

    /// The true symbol region.
    fn region(&self) -> Mask {
        let poly = outline(self.truth);
        Mask {
            width: self.width,
            height: self.height,
            set: (0..self.width * self.height)
                .map(|i| {
                    let p =
                        DVec2::new((i % self.width) as f64 + 0.5, (i / self.width) as f64 + 0.5);
                    inside(&poly, p)
                })
                .collect(),
        }
    }
}

impl FrontEnd for Oracle<'_> {
    fn run(&self, op: &Op, image: &AnyImage) -> Result<AnyImage, DmcError> {
        match op {
            Op::Gaussian(_) => Ok(image.clone()),
            Op::AdaptiveThreshold(_) => self.threshold(image).to_image(),
            Op::Morph(MorphOp::Close, _) => self.region().to_image(),
            Op::Label(_) => {
                let mask = Mask::of_image(image)?;
                let labels = mask.set.iter().map(|&s| u32::from(s)).collect();
                let image = LabelImage::new(self.width as u32, self.height as u32, 1, labels)
                    .map_err(|e| DmcError::Image(e.to_string()))?;
                Ok(AnyImage::U32(image))
            }
            other => panic!("the reader does not ask for {}", other.name()),
        }
    }
}

fn opts(surface: SurfaceKind, arc: f64, style: Style, angle: f64, seed: u64) -> GenerateOptions {
    GenerateOptions {
        text: format!("IMSYNTH-{seed:04}"),
        surface,
        arc,
        style,
        view_angle_deg: angle,
        view_azimuth_deg: 37.0 * seed as f64,
        roll_deg: 23.0 * seed as f64,
        width: 320,
        height: 320,
        supersample: 2,
        seed,
        ..GenerateOptions::default()
    }
}

/// The cases the reader is held to: surface, arc/R, style, view angle, seed, and whether the
/// oracle front end is run too. Spheres are not yet read (the edge scan loses the strongly
/// foreshortened finder bars and the dots' rows, and the CPU front end's region joins the
/// dark background past the limb at large arcs); the plane's oracle
/// (a global threshold) reads a matrix Reed-Solomon cannot correct.
const CASES: [(SurfaceKind, f64, Style, f64, u64, bool); 2] = [
    (SurfaceKind::Plane, 1.0, Style::Square, 25.0, 1, false),
    (SurfaceKind::Cylinder, 1.0, Style::Square, 30.0, 2, true),
];

fn check(
    kind: SurfaceKind,
    arc: f64,
    style: Style,
    angle: f64,
    seed: u64,
    with_oracle: bool,
) -> Vec<String> {
    let mut failures = Vec::new();
    let (img, truth) = generate(&opts(kind, arc, style, angle, seed)).expect("generate");
    let oracle = Oracle {
        truth: &truth,
        width: img.width as usize,
        height: img.height as usize,
    };
    let mut fronts: Vec<(&str, &dyn FrontEnd)> = vec![("cpu", &Cpu)];
    if with_oracle {
        fronts.push(("oracle", &oracle));
    }
    for (name, front) in fronts {
        let o = ReadOptions::new(truth.radius, truth.symbol_size, SurfaceChoice::Auto);
        match read_with(&img, &o, front) {
            Ok(r) => {
                let rms = gt_rms(&r, &truth);
                eprintln!(
                    "{kind:?} arc {arc} {name}: {:?} class {:?} {:?} method {:?} ctrl rms {:.2} GT rms {rms:.2} pitch {:.1} diff {:?}",
                    r.text, r.classification.kind, r.classification.values, r.method,
                    r.reprojection_rms, truth.pitch_px, r.modules.differences(&truth.modules)
                );
                if r.text != truth.text
                    || r.classification.kind != kind
                    || r.modules.differences(&truth.modules) != Some(0)
                    || rms > truth.pitch_px / 3.0
                {
                    failures.push(format!(
                        "{kind:?} arc {arc} {name}: read {:?} as {:?}, GT rms {rms:.2}",
                        r.text, r.classification.kind
                    ));
                }
            }
            Err(e) => failures.push(format!("{kind:?} arc {arc} {name}: {e}")),
        }
    }
    failures
}

/// Generate, mark on a plane and a cylinder, render, read back: the exact text, the surface
/// classified right, every module right, the predicted grid within a third of a module of the
/// true centres.
#[test]
fn generated_symbols_read_back_exactly() {
    let failures: Vec<String> = CASES
        .iter()
        .flat_map(|&(k, a, s, v, seed, o)| check(k, a, s, v, seed, o))
        .collect();
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Sensor noise of sigma 8 grey levels: the image as it is is not read (the noise crosses the
/// threshold's offset and the closing joins it into one region), the second attempt on the
/// smoothed image reads every module right.
#[test]
fn noisy_symbols_are_read_on_the_smoothed_image() {
    for (surface, arc, angle) in [
        (SurfaceKind::Plane, 1.0, 25.0),
        (SurfaceKind::Sphere, 0.4, 20.0),
    ] {
        let opts = GenerateOptions {
            text: "IMSYNTH-17".into(),
            surface,
            arc,
            view_angle_deg: angle,
            degrade: Degradations {
                noise: 8.0,
                ..Degradations::default()
            },
            ..GenerateOptions::default()
        };
        let (img, truth) = generate(&opts).expect("generate");
        let mut o = ReadOptions::new(truth.radius, truth.symbol_size, SurfaceChoice::Auto);
        let r = read_with(&img, &o, &Cpu).expect("read on the second attempt");
        assert_eq!(r.text, truth.text);
        assert_eq!(
            r.modules.differences(&truth.modules),
            Some(0),
            "{surface:?}"
        );
        o.smooth_sigma = 0.0;
        assert!(
            read_with(&img, &o, &Cpu).is_err(),
            "{surface:?} read without smoothing"
        );
    }
}
