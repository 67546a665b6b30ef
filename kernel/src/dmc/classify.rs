//! Surface classification (paper §5, Fig. 4, Table 1): the module centres found along each
//! edge are put into the equation of the line `L` joining the edge's two corners; points on
//! the line give `L(P) ~ 0`, points on either side give residuals of either sign. An edge whose
//! points lie on the line is worth +1; one whose points lie on one side is worth +2 or -2 by
//! the sign. "If the surface is a cylinder then irrespective of the camera view every time two
//! of the DMC edges will be linear", and on a sphere "all the edges are curved. Furthermore
//! opposite sides are curved in opposite directions", so the sum is 4 for a plane, 6 for a
//! cylinder (5 when one arc is seen edge-on) and 0 for a sphere (Table 1, whose numbers are
//! lost in the extracted text except "Planar +4" and the sphere's zero sum).
//!
//! The paper writes the line as `y = m x + c`, whose sign flips for steep lines; we use one
//! normal per pair of opposite edges (perpendicular to their mean direction, both directed
//! top-left to top-right / bottom-left to bottom-right, or top to bottom), so "opposite
//! directions" is well defined at any rotation, and sign the pair so its first curved edge is
//! positive (the paper's "+2 ... the same with the fourth edge" for the cylinder). An edge is
//! curved when the mean residual of the middle half of its points exceeds
//! `CURVED_PX + CURVED_PITCH * pitch`; the decision:
//!
//! - no curved edge: planar;
//! - curved edges in one pair only, bent the same way: a cylinder whose axis runs along the
//!   straight pair;
//! - otherwise (curved edges in both pairs, or bent in opposite directions): a sphere.

use glam::DVec2;

use super::grid::CylinderAxis;
use super::scan::Scanned;
use super::SurfaceKind;

/// Residual (pixels) always allowed to a straight edge.
pub const CURVED_PX: f64 = 0.4;
/// Residual per pixel of module pitch allowed to a straight edge.
pub const CURVED_PITCH: f64 = 0.04;

/// The classification of a scanned symbol.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Classification {
    /// The surface.
    pub kind: SurfaceKind,
    /// For a cylinder, the axis direction in the symbol.
    pub axis: CylinderAxis,
    /// Table 1's values of the edges top, bottom, left, right (+1 straight, +-2 curved).
    pub values: [i32; 4],
    /// Their sum (4 planar, 5 or 6 cylindrical, 0 spherical).
    pub sum: i32,
    /// Mean residual of the middle half of each edge, pixels, in the pair's common normal.
    pub residuals: [f64; 4],
}

/// Mean signed distance from the line `a b` (normal `n`) of the middle half of `pts`.
fn middle_residual(pts: &[DVec2], n: DVec2) -> f64 {
    let (a, b) = (pts[0], pts[pts.len() - 1]);
    let lo = pts.len() / 4;
    let hi = (3 * pts.len()).div_ceil(4).max(lo + 1);
    let mid = &pts[lo..hi.min(pts.len())];
    // The line through a and b: signed distance along n of p from it, n made perpendicular.
    let t = (b - a).normalize_or_zero();
    let n = (n - t * n.dot(t)).normalize_or_zero();
    mid.iter().map(|p| (*p - a).dot(n)).sum::<f64>() / mid.len() as f64
}

/// Classifies from the edge points (module docs).
#[must_use]
pub fn classify(s: &Scanned) -> Classification {
    let pts = |e: &[super::scan::EdgeModule]| e.iter().map(|m| m.p()).collect::<Vec<_>>();
    let top = pts(&s.top);
    let bottom = pts(&s.bottom);
    let left = pts(&s.left);
    let mut right = pts(&s.right);
    right.reverse(); // top to bottom, like `left`
    let tol = CURVED_PX + CURVED_PITCH * s.pitch;
    let pair = |a: &[DVec2], b: &[DVec2]| -> ([i32; 2], [f64; 2]) {
        let da = (a[a.len() - 1] - a[0]).normalize_or_zero();
        let db = (b[b.len() - 1] - b[0]).normalize_or_zero();
        let n = (da + db).normalize_or_zero().perp();
        let r = [middle_residual(a, n), middle_residual(b, n)];
        let first = r.iter().copied().find(|x| x.abs() > tol).unwrap_or(1.0);
        let v = r.map(|x| {
            if x.abs() <= tol {
                1
            } else if (x > 0.0) == (first > 0.0) {
                2
            } else {
                -2
            }
        });
        (v, r)
    };
    let (tb, rtb) = pair(&top, &bottom);
    let (lr, rlr) = pair(&left, &right);
    let values = [tb[0], tb[1], lr[0], lr[1]];
    let curved = |v: [i32; 2]| v.iter().filter(|x| x.abs() == 2).count();
    let opposite = |v: [i32; 2]| v.contains(&-2);
    let (kind, axis) = match (curved(tb), curved(lr)) {
        (0, 0) => (SurfaceKind::Plane, CylinderAxis::AlongColumns),
        // The top and bottom edges are arcs: the rows wrap, the axis runs along the columns.
        (_, 0) if !opposite(tb) => (SurfaceKind::Cylinder, CylinderAxis::AlongColumns),
        (0, _) if !opposite(lr) => (SurfaceKind::Cylinder, CylinderAxis::AlongRows),
        _ => (SurfaceKind::Sphere, CylinderAxis::AlongColumns),
    };
    Classification {
        kind,
        axis,
        values,
        sum: values.iter().sum(),
        residuals: [rtb[0], rtb[1], rlr[0], rlr[1]],
    }
}
