//! Sutherland-Hodgman polygon clipping (course VII.5: the polygon primitive against a
//! rectangular or convex fence; VII.6.1.1: against the parallelepiped).
//!
//! The polygon is clipped by one half-plane (half-space) after the other. For each edge `S -> E`
//! with signed distances `dS`, `dE` (inside where `>= 0`):
//! - `E` inside: emit the crossing point if `S` is strictly outside and `E` strictly inside,
//!   then emit `E`;
//! - `E` outside: emit the crossing point if `S` is strictly inside.
//!
//! The crossing point is computed from the inside end `I` towards the outside end `O`:
//! `t = dI / (dI - dO)`, `I + t (O - I)`, so the edge gives the same bits in either direction and
//! `0 < t < 1`. A vertex exactly on the plane is its own crossing point and is emitted once.

use super::{towards, AxisPoint, ClipBox, ClipRect};
use glam::{DVec2, DVec3};
use std::f64::consts::TAU;

/// One Sutherland-Hodgman pass: clips the closed polygon `polygon` by the half-space
/// `distance(v) >= 0`, calling `emit` for each output vertex in order. `intersect(inside,
/// outside, t)` returns the point at parameter `t` from `inside`. Vertices must be finite.
pub(super) fn sutherland_hodgman_pass<V: Copy>(
    polygon: &[V],
    distance: impl Fn(&V) -> f64,
    intersect: impl Fn(&V, &V, f64) -> V,
    mut emit: impl FnMut(V),
) {
    let Some(last) = polygon.last() else {
        return;
    };
    let (mut s, mut d_s) = (last, distance(last));
    for e in polygon {
        let d_e = distance(e);
        if d_e >= 0.0 {
            if d_s < 0.0 && d_e > 0.0 {
                emit(intersect(e, s, d_e / (d_e - d_s)));
            }
            emit(*e);
        } else if d_s > 0.0 {
            emit(intersect(s, e, d_s / (d_s - d_e)));
        }
        (s, d_s) = (e, d_e);
    }
}

/// The signed area of a closed polygon (shoelace formula) `A = 1/2 sum x_i y_(i+1) - x_(i+1) y_i`:
/// positive for counter-clockwise vertices (y up). 0 for fewer than three vertices.
#[must_use]
pub fn signed_area(polygon: &[DVec2]) -> f64 {
    let n = polygon.len();
    0.5 * (0..n)
        .map(|i| polygon[i].perp_dot(polygon[(i + 1) % n]))
        .sum::<f64>()
}

/// Sutherland-Hodgman clipping of `subject` (a closed polygon, any orientation, convex or not)
/// to `window`, against the edges in the course's rank order: left `x >= xmin`, right
/// `x <= xmax`, bottom `y >= ymin`, top `y <= ymax`.
///
/// Crossing points get the edge coordinate exactly and stay in the bounding box of their edge,
/// so every output vertex is inside the window exactly. A concave subject may come back with
/// degenerate edges along the window boundary (zero area, as usual for Sutherland-Hodgman).
/// Empty when nothing is visible or a vertex is not finite.
#[must_use]
pub fn sutherland_hodgman_rect(subject: &[DVec2], window: &ClipRect) -> Vec<DVec2> {
    clip_axis_aligned(subject, window.min(), window.max())
}

/// Sutherland-Hodgman clipping of a planar polygon in space to the parallelepiped `volume`
/// (course VII.6.1.1), planes in rank order: left, right, bottom, top, back `z >= zmin`,
/// front `z <= zmax`. Same guarantees as [`sutherland_hodgman_rect`].
#[must_use]
pub fn sutherland_hodgman_box(subject: &[DVec3], volume: &ClipBox) -> Vec<DVec3> {
    clip_axis_aligned(subject, volume.min(), volume.max())
}

fn clip_axis_aligned<P: AxisPoint>(subject: &[P], min: P, max: P) -> Vec<P> {
    if !subject.iter().all(|p| p.all_finite()) {
        return Vec::new();
    }
    let mut polygon = subject.to_vec();
    for rank in 0..2 * P::DIM {
        let (axis, upper) = (rank / 2, rank % 2 == 1);
        let bound = if upper { max[axis] } else { min[axis] };
        let distance = |p: &P| {
            if upper {
                bound - p[axis]
            } else {
                p[axis] - bound
            }
        };
        let intersect = |inside: &P, outside: &P, t| {
            let mut hit = towards(*inside, *outside, t)
                .max_per_axis(inside.min_per_axis(*outside))
                .min_per_axis(inside.max_per_axis(*outside));
            hit[axis] = bound;
            hit
        };
        let mut clipped = Vec::with_capacity(polygon.len() + 1);
        sutherland_hodgman_pass(&polygon, distance, intersect, |v| clipped.push(v));
        polygon = clipped;
        if polygon.is_empty() {
            break;
        }
    }
    polygon
}

/// A convex clipping polygon (the course's convex fence, VII.5), stored counter-clockwise.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexWindow {
    vertices: Vec<DVec2>,
}

impl ConvexWindow {
    /// A convex window from its vertices in either orientation: a clockwise polygon (negative
    /// [`signed_area`]) is reversed. Repeated consecutive vertices are dropped. `None` unless
    /// the vertices are finite, at least three distinct, of non-zero area and convex: every turn
    /// `e_i x e_(i+1)` is non-negative (up to `1e-12 |e_i| |e_(i+1)|`) and the turns add up to
    /// one revolution (which rules out star polygons such as a pentagram).
    #[must_use]
    pub fn new(vertices: &[DVec2]) -> Option<Self> {
        if !vertices.iter().all(|v| v.is_finite()) {
            return None;
        }
        let mut v: Vec<DVec2> = Vec::with_capacity(vertices.len());
        for &p in vertices {
            if v.last() != Some(&p) {
                v.push(p);
            }
        }
        while v.len() > 1 && v.first() == v.last() {
            v.pop();
        }
        let area = signed_area(&v);
        if v.len() < 3 || area == 0.0 {
            return None;
        }
        if area < 0.0 {
            v.reverse();
        }
        let n = v.len();
        let mut turning = 0.0;
        for i in 0..n {
            let e0 = v[(i + 1) % n] - v[i];
            let e1 = v[(i + 2) % n] - v[(i + 1) % n];
            let cross = e0.perp_dot(e1);
            if cross < -1e-12 * e0.length() * e1.length() {
                return None;
            }
            turning += cross.atan2(e0.dot(e1));
        }
        ((turning - TAU).abs() < 1e-6).then_some(Self { vertices: v })
    }

    /// The rectangle as a convex window, corners counter-clockwise from `(xmin, ymin)`; `None`
    /// for a rectangle of zero width or height.
    #[must_use]
    pub fn from_rect(rect: &ClipRect) -> Option<Self> {
        let (lo, hi) = (rect.min(), rect.max());
        Self::new(&[lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)])
    }

    /// The vertices, counter-clockwise.
    #[must_use]
    pub fn vertices(&self) -> &[DVec2] {
        &self.vertices
    }

    /// The edges `(a, b)` in order; the inside is on their left.
    fn edges(&self) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |i| (self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// Point clipping: `p` is inside (boundary included) iff `(b - a) x (p - a) >= 0` for every
    /// edge `(a, b)`.
    #[must_use]
    pub fn contains(&self, p: DVec2) -> bool {
        self.edges().all(|(a, b)| edge_distance(a, b, p) >= 0.0)
    }
}

/// `(b - a) x (p - a)`: positive left of the edge `a -> b`, `|b - a|` times the distance.
fn edge_distance(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    (b - a).perp_dot(p - a)
}

/// Sutherland-Hodgman clipping of `subject` (closed, any orientation) to the convex `window`,
/// one edge after the other in the window's counter-clockwise order, with the half-plane
/// `(b - a) x (p - a) >= 0` of each edge `(a, b)`. Output vertices may lie outside an edge by
/// rounding (about 1e-16 relative). Empty when nothing is visible or a vertex is not finite.
#[must_use]
pub fn sutherland_hodgman_convex(subject: &[DVec2], window: &ConvexWindow) -> Vec<DVec2> {
    if !subject.iter().all(|p| p.is_finite()) {
        return Vec::new();
    }
    let mut polygon = subject.to_vec();
    for (a, b) in window.edges() {
        let mut clipped = Vec::with_capacity(polygon.len() + 1);
        sutherland_hodgman_pass(
            &polygon,
            |p| edge_distance(a, b, *p),
            |i, o, t| towards(*i, *o, t),
            |v| clipped.push(v),
        );
        polygon = clipped;
        if polygon.is_empty() {
            break;
        }
    }
    polygon
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::test_support::*;
    use proptest::prelude::*;

    /// A planar convex polygon in space: a 2D one placed by `o + x u + y v`, with its area.
    fn planar_polygon() -> impl Strategy<Value = (Vec<DVec3>, f64)> {
        let vector =
            || (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z));
        (convex_polygon(), point3(), vector(), vector()).prop_map(|(poly, o, u, v)| {
            let area = signed_area(&poly).abs() * u.cross(v).length();
            (poly.iter().map(|p| o + p.x * u + p.y * v).collect(), area)
        })
    }

    /// `polygon` scaled about the centre of its bounding box into the middle of `[min, max]`.
    fn squeeze_into<P: AxisPoint>(polygon: &[P], min: P, max: P) -> Vec<P> {
        let centre = towards(min, max, 0.5);
        let mut lo = polygon[0];
        let mut hi = polygon[0];
        for &p in polygon {
            lo = lo.min_per_axis(p);
            hi = hi.max_per_axis(p);
        }
        let mid = towards(lo, hi, 0.5);
        let room = (0..P::DIM)
            .map(|k| max[k] - min[k])
            .fold(f64::INFINITY, f64::min);
        let size = (0..P::DIM)
            .map(|k| hi[k] - lo[k])
            .fold(0.0, f64::max)
            .max(1e-300);
        polygon
            .iter()
            .map(|&p| centre + (p - mid) * (0.45 * room / size))
            .collect()
    }

    fn rect_distances(w: &ClipRect, p: DVec2) -> [f64; 4] {
        [
            p.x - w.min().x,
            w.max().x - p.x,
            p.y - w.min().y,
            w.max().y - p.y,
        ]
    }

    fn convex_window() -> impl Strategy<Value = ConvexWindow> {
        (0.5..2.5f64, angles()).prop_map(|(r, angles)| {
            let v: Vec<DVec2> = angles
                .iter()
                .map(|a| DVec2::new(r * a.cos(), 0.7 * r * a.sin()))
                .collect();
            ConvexWindow::new(&v).expect("points on an ellipse at increasing angles")
        })
    }

    #[test]
    fn triangle_clipped_by_the_unit_square() {
        let w = ClipRect::new(DVec2::ZERO, DVec2::ONE).unwrap();
        let triangle = [
            DVec2::new(-1.0, 0.5),
            DVec2::new(2.0, 0.5),
            DVec2::new(0.5, 2.0),
        ];
        let clipped = sutherland_hodgman_rect(&triangle, &w);
        // The triangle's sides y = x + 1.5 and y = 2.5 - x leave the square at y = 1 outside
        // x in [0, 1], so the visible part is [0, 1] x [0.5, 1].
        let expected = [
            DVec2::new(0.0, 0.5),
            DVec2::new(1.0, 0.5),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        assert!(hausdorff(&clipped, &expected) < 1e-15, "{clipped:?}");
        assert!((signed_area(&clipped) - 0.5).abs() < 1e-15);
        let convex = sutherland_hodgman_convex(&triangle, &ConvexWindow::from_rect(&w).unwrap());
        assert!(hausdorff(&convex, &expected) < 1e-15, "{convex:?}");
    }

    #[test]
    fn non_convex_or_degenerate_windows_are_refused() {
        let p = |x, y| DVec2::new(x, y);
        assert!(ConvexWindow::new(&[
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(1.0, 0.5),
            p(2.0, 2.0),
            p(0.0, 2.0)
        ])
        .is_none());
        assert!(
            ConvexWindow::new(&[p(0.0, 0.0), p(1.0, 1.0), p(2.0, 2.0)]).is_none(),
            "collinear"
        );
        assert!(ConvexWindow::new(&[p(0.0, 0.0), p(1.0, 0.0)]).is_none());
        assert!(ConvexWindow::new(&[p(0.0, 0.0), p(1.0, 0.0), p(f64::NAN, 1.0)]).is_none());
        let pentagram: Vec<DVec2> = (0..5)
            .map(|i| f64::from(i * 2) * TAU / 5.0)
            .map(|a| p(a.cos(), a.sin()))
            .collect();
        assert!(
            ConvexWindow::new(&pentagram).is_none(),
            "turns twice around"
        );
        let square = [
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 1.0),
            p(0.5, 1.0),
            p(0.0, 1.0),
            p(0.0, 0.0),
        ];
        let w = ConvexWindow::new(&square).expect("repeated and collinear vertices are fine");
        assert_eq!(w.vertices().len(), 5);
        let clockwise: Vec<DVec2> = square.iter().rev().copied().collect();
        assert_eq!(
            ConvexWindow::new(&clockwise).map(|w| signed_area(w.vertices()) > 0.0),
            Some(true)
        );
        assert!(ConvexWindow::from_rect(
            &ClipRect::new(DVec2::ZERO, DVec2::new(1.0, 0.0)).unwrap()
        )
        .is_none());
    }

    #[test]
    fn degenerate_polygons_do_not_panic() {
        let w = ClipRect::new(DVec2::ZERO, DVec2::ONE).unwrap();
        let cw = ConvexWindow::from_rect(&w).unwrap();
        let b = ClipBox::new(DVec3::ZERO, DVec3::ONE).unwrap();
        assert!(sutherland_hodgman_rect(&[], &w).is_empty());
        assert!(sutherland_hodgman_convex(&[], &cw).is_empty());
        assert!(sutherland_hodgman_box(&[], &b).is_empty());
        let one = [DVec2::splat(0.5)];
        assert_eq!(sutherland_hodgman_rect(&one, &w), one);
        assert_eq!(sutherland_hodgman_convex(&one, &cw), one);
        assert!(sutherland_hodgman_rect(&[DVec2::splat(2.0)], &w).is_empty());
        let with_nan = [DVec2::ZERO, DVec2::new(f64::NAN, 1.0), DVec2::ONE];
        assert!(sutherland_hodgman_rect(&with_nan, &w).is_empty());
        assert!(sutherland_hodgman_convex(&with_nan, &cw).is_empty());
        assert!(sutherland_hodgman_box(
            &[DVec3::ZERO, DVec3::splat(f64::INFINITY), DVec3::ONE],
            &b
        )
        .is_empty());
        // A segment (two vertices) across the window is cut like a flat polygon.
        let cut = sutherland_hodgman_rect(&[DVec2::new(-1.0, 0.5), DVec2::new(2.0, 0.5)], &w);
        assert!(
            hausdorff(&cut, &[DVec2::new(0.0, 0.5), DVec2::new(1.0, 0.5)]) < 1e-15,
            "{cut:?}"
        );
    }

    /// The distance of `p` to the line of the edge `(a, b)`, positive inside.
    fn unit_edge_distance(a: DVec2, b: DVec2, p: DVec2) -> f64 {
        edge_distance(a, b, p) / (b - a).length()
    }

    proptest! {
        #[test]
        fn sutherland_hodgman_output_satisfies_every_plane_rect(
            w in solid_rect(), subject in star_polygon(),
        ) {
            for p in sutherland_hodgman_rect(&subject, &w) {
                let inside = rect_distances(&w, p).iter().all(|&d| d >= 0.0);
                prop_assert!(inside, "{} outside {:?}", p, w);
            }
        }

        #[test]
        fn sutherland_hodgman_output_satisfies_every_plane_convex(
            w in convex_window(), subject in star_polygon(),
        ) {
            for p in sutherland_hodgman_convex(&subject, &w) {
                for (a, b) in w.edges() {
                    let d = unit_edge_distance(a, b, p);
                    prop_assert!(d >= -1e-12, "{} outside {} {} by {}", p, a, b, d);
                }
            }
        }

        #[test]
        fn sutherland_hodgman_output_satisfies_every_plane_box(
            b in clip_box(), (subject, _) in planar_polygon(),
        ) {
            for p in sutherland_hodgman_box(&subject, &b) {
                prop_assert!(b.contains(p), "{} outside {:?}", p, b);
            }
        }

        #[test]
        fn sutherland_hodgman_never_grows_area(
            w in solid_rect(), cw in convex_window(), subject in star_polygon(), b in clip_box(),
            (planar, planar_area) in planar_polygon(),
        ) {
            let area = signed_area(&subject);
            let rect = signed_area(&sutherland_hodgman_rect(&subject, &w));
            let convex = signed_area(&sutherland_hodgman_convex(&subject, &cw));
            prop_assert!(rect >= -1e-12 && rect <= area + 1e-12, "rect {} of {}", rect, area);
            let kept = convex >= -1e-12 && convex <= area + 1e-12;
            prop_assert!(kept, "convex {} of {}", convex, area);
            let in_box = area3(&sutherland_hodgman_box(&planar, &b));
            prop_assert!(in_box <= planar_area + 1e-12, "box {} of {}", in_box, planar_area);
        }

        #[test]
        fn sutherland_hodgman_keeps_area_when_fully_inside(
            w in solid_rect(), cw in convex_window(), subject in star_polygon(),
            (planar, _) in planar_polygon(),
        ) {
            let inside = squeeze_into(&subject, w.min(), w.max());
            prop_assert_eq!(&sutherland_hodgman_rect(&inside, &w), &inside);
            // The window contains the disc around the origin of radius its smallest edge
            // distance, and that disc the square of half its radius.
            let inradius = cw
                .edges()
                .map(|(a, b)| unit_edge_distance(a, b, DVec2::ZERO))
                .fold(f64::INFINITY, f64::min);
            let half = DVec2::splat(0.5 * inradius);
            let inside_convex = squeeze_into(&subject, -half, half);
            prop_assert_eq!(&sutherland_hodgman_convex(&inside_convex, &cw), &inside_convex);
            let b = ClipBox::new(DVec3::new(-1.0, -2.0, -3.0), DVec3::new(2.0, 1.0, 0.5)).unwrap();
            let inside_box = squeeze_into(&planar, b.min(), b.max());
            prop_assert_eq!(&sutherland_hodgman_box(&inside_box, &b), &inside_box);
        }

        #[test]
        fn sutherland_hodgman_convex_clip_matches_rectangle_clip(
            w in solid_rect(), convex in convex_polygon(), star in star_polygon(),
        ) {
            let window = ConvexWindow::from_rect(&w).unwrap();
            let by_rect = sutherland_hodgman_rect(&convex, &w);
            let by_convex = sutherland_hodgman_convex(&convex, &window);
            prop_assert!((signed_area(&by_rect) - signed_area(&by_convex)).abs() <= 1e-12);
            prop_assert_eq!(by_rect.is_empty(), by_convex.is_empty());
            let same_vertices = by_rect.is_empty() || hausdorff(&by_rect, &by_convex) <= 1e-12;
            prop_assert!(same_vertices, "{:?} vs {:?}", by_rect, by_convex);
            // A concave subject may get different degenerate edges; its area must still agree.
            let star_rect = signed_area(&sutherland_hodgman_rect(&star, &w));
            let star_convex = signed_area(&sutherland_hodgman_convex(&star, &window));
            prop_assert!((star_rect - star_convex).abs() <= 1e-12);
        }

        #[test]
        fn sutherland_hodgman_area_is_additive_over_split_windows(
            w in solid_rect(), cut in 0.0..1.0f64, subject in star_polygon(),
        ) {
            let x = w.min().x + cut * (w.max().x - w.min().x);
            let left = ClipRect::new(w.min(), DVec2::new(x, w.max().y)).unwrap();
            let right = ClipRect::new(DVec2::new(x, w.min().y), w.max()).unwrap();
            let area = |r: &ClipRect| signed_area(&sutherland_hodgman_rect(&subject, r));
            prop_assert!((area(&left) + area(&right) - area(&w)).abs() <= 1e-12);
        }

        #[test]
        fn clockwise_convex_window_clips_like_counter_clockwise(
            w in convex_window(), subject in convex_polygon(),
        ) {
            let reversed: Vec<DVec2> = w.vertices().iter().rev().copied().collect();
            let cw = ConvexWindow::new(&reversed).unwrap();
            let a = sutherland_hodgman_convex(&subject, &w);
            let b = sutherland_hodgman_convex(&subject, &cw);
            prop_assert!((signed_area(&a) - signed_area(&b)).abs() <= 1e-12);
            prop_assert_eq!(a.is_empty(), b.is_empty());
            prop_assert!(a.is_empty() || hausdorff(&a, &b) <= 1e-12);
            // A clockwise subject is clipped too; its area keeps its (negative) sign.
            let subject_cw: Vec<DVec2> = subject.iter().rev().copied().collect();
            let c = sutherland_hodgman_convex(&subject_cw, &w);
            prop_assert!((signed_area(&c) + signed_area(&a)).abs() <= 1e-12);
        }
    }
}
