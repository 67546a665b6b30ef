//! Shared proptest strategies and geometric checks for the clipping tests.

use super::{towards, AxisPoint, ClipBox, ClipRect};
use glam::{DVec2, DVec3};
use proptest::prelude::*;
use std::f64::consts::TAU;

/// A multiple of 1/4 in [-4, 4]: segments between such points often touch the (grid) window
/// boundary exactly, at an edge or a corner.
pub fn grid_coord() -> impl Strategy<Value = f64> {
    (-16i32..=16).prop_map(|k| f64::from(k) / 4.0)
}

/// A coordinate in [-4, 4], one time in four on the 1/4 grid.
pub fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![3 => -4.0..4.0f64, 1 => grid_coord()]
}

pub fn point2() -> impl Strategy<Value = DVec2> {
    (coord(), coord()).prop_map(|(x, y)| DVec2::new(x, y))
}

pub fn point3() -> impl Strategy<Value = DVec3> {
    (coord(), coord(), coord()).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// A grid-aligned extent `[lo, lo + size]` with `lo` in [-2, 0] and size in [0, 3] (zero sizes
/// included, so degenerate windows are exercised).
fn extent() -> impl Strategy<Value = (f64, f64)> {
    (-8i32..=0, 0i32..=12).prop_map(|(lo, size)| (f64::from(lo) / 4.0, f64::from(lo + size) / 4.0))
}

pub fn clip_rect() -> impl Strategy<Value = ClipRect> {
    (extent(), extent()).prop_map(|((x0, x1), (y0, y1))| {
        ClipRect::new(DVec2::new(x0, y0), DVec2::new(x1, y1)).expect("ordered grid bounds")
    })
}

pub fn clip_box() -> impl Strategy<Value = ClipBox> {
    (extent(), extent(), extent()).prop_map(|((x0, x1), (y0, y1), (z0, z1))| {
        ClipBox::new(DVec3::new(x0, y0, z0), DVec3::new(x1, y1, z1)).expect("ordered grid bounds")
    })
}

/// A window with positive width and height, in [-2, 2]^2.
pub fn solid_rect() -> impl Strategy<Value = ClipRect> {
    (-2.0..0.0f64, -2.0..0.0f64, 0.25..2.0f64, 0.25..2.0f64).prop_map(|(x, y, w, h)| {
        ClipRect::new(DVec2::new(x, y), DVec2::new(x + w, y + h)).expect("positive size")
    })
}

/// 3 to 9 increasing angles around the circle with every gap below pi (a random rotation, then
/// the i-th of n at `(i + j) 2 pi / n` with `j < 0.45`), so the polygons built on them are
/// star-shaped about their centre (simple) and counter-clockwise.
pub fn angles() -> impl Strategy<Value = Vec<f64>> {
    (0.0..TAU, prop::collection::vec(0.0..0.45f64, 3..10)).prop_map(|(rotation, jitter)| {
        let n = jitter.len() as f64;
        jitter
            .iter()
            .enumerate()
            .map(|(i, j)| rotation + (i as f64 + j) * TAU / n)
            .collect()
    })
}

/// A convex polygon, counter-clockwise: points at sorted angles on a circle around a centre in
/// [-3, 3]^2 (so many cross a window near the origin).
pub fn convex_polygon() -> impl Strategy<Value = Vec<DVec2>> {
    (-3.0..3.0f64, -3.0..3.0f64, 0.2..3.0f64, angles()).prop_map(|(cx, cy, r, angles)| {
        angles
            .iter()
            .map(|a| DVec2::new(cx + r * a.cos(), cy + r * a.sin()))
            .collect()
    })
}

/// A star-shaped (simple, usually non-convex) polygon, counter-clockwise.
pub fn star_polygon() -> impl Strategy<Value = Vec<DVec2>> {
    (
        -3.0..3.0f64,
        -3.0..3.0f64,
        angles(),
        prop::collection::vec(0.2..3.0f64, 9),
    )
        .prop_map(|(cx, cy, angles, radii)| {
            angles
                .iter()
                .zip(radii)
                .map(|(a, r)| DVec2::new(cx + r * a.cos(), cy + r * a.sin()))
                .collect()
        })
}

pub fn distance<P: AxisPoint>(a: P, b: P) -> f64 {
    let d = a - b;
    (0..P::DIM).map(|k| d[k] * d[k]).sum::<f64>().sqrt()
}

/// The parameter of the projection of `x` on the line `p + t (q - p)`; 0 when `p == q`.
pub fn parameter_on<P: AxisPoint>(p: P, q: P, x: P) -> f64 {
    let (d, e) = (q - p, x - p);
    let len2: f64 = (0..P::DIM).map(|k| d[k] * d[k]).sum();
    if len2 == 0.0 {
        0.0
    } else {
        (0..P::DIM).map(|k| d[k] * e[k]).sum::<f64>() / len2
    }
}

pub fn distance_to_segment<P: AxisPoint>(p: P, q: P, x: P) -> f64 {
    distance(x, towards(p, q, parameter_on(p, q, x).clamp(0.0, 1.0)))
}

/// The largest distance from a point of `a` to the nearest point of `b`, and back: 0 for equal
/// vertex sets, small for sets equal up to rounding and near-duplicate vertices.
pub fn hausdorff<P: AxisPoint>(a: &[P], b: &[P]) -> f64 {
    let one_way = |a: &[P], b: &[P]| {
        a.iter()
            .map(|&x| {
                b.iter()
                    .map(|&y| distance(x, y))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    };
    one_way(a, b).max(one_way(b, a))
}

/// The area of a planar polygon in space: half the length of its vector area
/// `sum p_i x p_(i+1)`.
pub fn area3(polygon: &[DVec3]) -> f64 {
    let n = polygon.len();
    (0..n)
        .map(|i| polygon[i].cross(polygon[(i + 1) % n]))
        .sum::<DVec3>()
        .length()
        * 0.5
}
