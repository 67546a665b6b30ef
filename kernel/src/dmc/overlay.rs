//! Debug pictures like the paper's Figs. 5-7 ("(b) Predicted grid", "(c) Detected modules"):
//! the grey image in an RGB buffer with the reader's geometry drawn over it.
//!
//! Colours: the scanned edge modules in cyan, the predicted grid (projections of the
//! imaginary grid with `P`) as yellow dots, the detected dark modules as green squares at
//! their relocated centres (light ones as small blue dots), the control points as red rings
//! (orange for the line-type ones inside a solid bar), the corners as magenta crosses.

use glam::DVec2;

use super::{GreyImage, Reading};

/// An RGB image, row-major, 3 bytes per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// `3 * width * height` bytes.
    pub rgb: Vec<u8>,
}

impl RgbImage {
    /// The grey image as RGB.
    #[must_use]
    pub fn from_grey(g: &GreyImage) -> Self {
        Self {
            width: g.width,
            height: g.height,
            rgb: g.pixels.iter().flat_map(|&v| [v, v, v]).collect(),
        }
    }

    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            let i = 3 * (y as usize * self.width as usize + x as usize);
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A line from `a` to `b` (continuous pixel coordinates), one pixel wide.
    pub fn line(&mut self, a: DVec2, b: DVec2, c: [u8; 3]) {
        if !a.is_finite() || !b.is_finite() {
            return;
        }
        let n = (b - a).abs().max_element().ceil().clamp(1.0, 1e5) as usize;
        for k in 0..=n {
            let p = a.lerp(b, k as f64 / n as f64);
            self.put(p.x.floor() as i64, p.y.floor() as i64, c);
        }
    }

    /// A filled square of side `2 r + 1` pixels centred on `p`.
    pub fn dot(&mut self, p: DVec2, r: i64, c: [u8; 3]) {
        if !p.is_finite() {
            return;
        }
        let (x, y) = (p.x.floor() as i64, p.y.floor() as i64);
        for dy in -r..=r {
            for dx in -r..=r {
                self.put(x + dx, y + dy, c);
            }
        }
    }

    /// A circle of radius `r` around `p`.
    pub fn ring(&mut self, p: DVec2, r: f64, c: [u8; 3]) {
        let n = (r * 8.0).ceil().max(8.0) as usize;
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            let b = std::f64::consts::TAU * (k + 1) as f64 / n as f64;
            self.line(
                p + DVec2::new(a.cos(), a.sin()) * r,
                p + DVec2::new(b.cos(), b.sin()) * r,
                c,
            );
        }
    }
}

/// Draws the reading over the image (module docs).
#[must_use]
pub fn overlay(image: &GreyImage, reading: &Reading) -> RgbImage {
    let mut out = RgbImage::from_grey(image);
    let pitch = reading.pitch_px.max(2.0);
    let half = pitch * 0.35;
    for m in &reading.edge_modules {
        out.dot(DVec2::from_array(*m), 0, [0, 230, 230]);
    }
    for (i, c) in reading.module_centres.iter().enumerate() {
        let c = DVec2::from_array(*c);
        if reading.modules.dark[i] {
            let q = [
                c + DVec2::new(-half, -half),
                c + DVec2::new(half, -half),
                c + DVec2::new(half, half),
                c + DVec2::new(-half, half),
            ];
            for k in 0..4 {
                out.line(q[k], q[(k + 1) % 4], [40, 220, 40]);
            }
        } else {
            out.dot(c, 0, [60, 120, 255]);
        }
    }
    for p in &reading.predicted {
        out.dot(DVec2::from_array(*p), 0, [255, 230, 0]);
    }
    for cp in &reading.control_points {
        let colour = if cp.line.is_some() {
            [255, 150, 0]
        } else {
            [255, 40, 40]
        };
        out.ring(cp.p(), pitch * 0.5, colour);
    }
    for c in &reading.corners {
        let c = DVec2::from_array(*c);
        let r = pitch * 0.6;
        out.line(c - DVec2::splat(r), c + DVec2::splat(r), [255, 0, 255]);
        out.line(c + DVec2::new(-r, r), c + DVec2::new(r, -r), [255, 0, 255]);
    }
    out
}
