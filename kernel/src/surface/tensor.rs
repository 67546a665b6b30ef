//! Tensor-product Bezier and B-spline surfaces (course III.4.2, III.4.3).

use glam::DVec3;

use super::{ParameterDomain, ParametricSurface, SurfaceError, SurfacePoint};
use crate::curve::{bernstein_basis, KnotVector};

/// Checks a control grid: `count_s * count_t` finite points, both counts at least 1.
pub(super) fn check_grid(
    points: &[DVec3],
    count_s: usize,
    count_t: usize,
) -> Result<(), SurfaceError> {
    let expected = count_s.saturating_mul(count_t);
    if count_s == 0 || count_t == 0 || points.len() != expected {
        return Err(SurfaceError::ControlGrid {
            count_s,
            count_t,
            expected,
            found: points.len(),
        });
    }
    if points.iter().any(|p| !p.is_finite()) {
        return Err(SurfaceError::NonFinite {
            what: "a control point",
        });
    }
    Ok(())
}

/// `sum_(i,j) P_(first_s + i, first_t + j) a_i b_j` over the grid stored row by row
/// (`count_t` points per row).
fn tensor_sum(
    points: &[DVec3],
    count_t: usize,
    (first_s, a): (usize, &[f64]),
    (first_t, b): (usize, &[f64]),
) -> DVec3 {
    let mut sum = DVec3::ZERO;
    for (i, &ai) in a.iter().enumerate() {
        let row = &points[(first_s + i) * count_t + first_t..];
        let inner = b
            .iter()
            .zip(row)
            .fold(DVec3::ZERO, |acc, (&bj, &p)| acc + p * bj);
        sum += inner * ai;
    }
    sum
}

/// The Bernstein polynomials of degree `n` at `x` and their first derivatives
/// `B'_(i,n) = n (B_(i-1,n-1) - B_(i,n-1))` (zero for `n = 0`).
fn bernstein_with_derivative(n: usize, x: f64) -> (Vec<f64>, Vec<f64>) {
    let values = bernstein_basis(n, x);
    if n == 0 {
        return (values, vec![0.0]);
    }
    let lower = bernstein_basis(n - 1, x);
    let at = |i: usize| lower.get(i).copied().unwrap_or(0.0);
    let derivative = (0..=n)
        .map(|i| n as f64 * ((if i == 0 { 0.0 } else { at(i - 1) }) - at(i)))
        .collect();
    (values, derivative)
}

/// A tensor-product Bezier surface (course III.4.2):
/// `p(s, t) = sum_(i=0..n) sum_(j=0..m) P_ij B_(i,n)(s) B_(j,m)(t)`, `(s, t) in [0, 1]^2`, with
/// `(n + 1) (m + 1)` control points, `P_ij` at index `i * (m + 1) + j`. It interpolates its four
/// corner control points.
#[derive(Clone, Debug, PartialEq)]
pub struct BezierSurface {
    points: Vec<DVec3>,
    count_s: usize,
    count_t: usize,
}

impl BezierSurface {
    /// The surface of a `count_s x count_t` control grid (degrees `count_s - 1`, `count_t - 1`).
    ///
    /// # Errors
    /// [`SurfaceError::ControlGrid`], [`SurfaceError::NonFinite`].
    pub fn new(points: Vec<DVec3>, count_s: usize, count_t: usize) -> Result<Self, SurfaceError> {
        check_grid(&points, count_s, count_t)?;
        Ok(Self {
            points,
            count_s,
            count_t,
        })
    }

    /// The control points, `P_ij` at `i * count_t + j`.
    #[must_use]
    pub fn control_points(&self) -> &[DVec3] {
        &self.points
    }

    /// Degrees `(n, m)` in `s` and `t`.
    #[must_use]
    pub fn degrees(&self) -> (usize, usize) {
        (self.count_s - 1, self.count_t - 1)
    }
}

impl ParametricSurface for BezierSurface {
    fn domain(&self) -> ParameterDomain {
        ParameterDomain {
            s: (0.0, 1.0),
            t: (0.0, 1.0),
        }
    }

    /// `p`, `dp/ds = sum P_ij B'_(i,n)(s) B_(j,m)(t)`, `dp/dt = sum P_ij B_(i,n)(s) B'_(j,m)(t)`.
    fn evaluate(&self, s: f64, t: f64) -> Result<SurfacePoint, SurfaceError> {
        self.domain().check(s, t)?;
        let (bs, ds) = bernstein_with_derivative(self.count_s - 1, s);
        let (bt, dt) = bernstein_with_derivative(self.count_t - 1, t);
        let sum = |a: &[f64], b: &[f64]| tensor_sum(&self.points, self.count_t, (0, a), (0, b));
        Ok(SurfacePoint {
            position: sum(&bs, &bt),
            ds: sum(&ds, &bt),
            dt: sum(&bs, &dt),
        })
    }
}

/// A tensor-product B-spline surface (course III.4.3; the thesis' `SBSPLINE`):
/// `p(s, t) = sum_i sum_j P_ij N_(i,ks)(s) N_(j,kt)(t)` on the product of the two knot vectors'
/// domains, `P_ij` at index `i * count_t + j`.
#[derive(Clone, Debug, PartialEq)]
pub struct BSplineSurface {
    points: Vec<DVec3>,
    knots_s: KnotVector,
    knots_t: KnotVector,
}

impl BSplineSurface {
    /// The surface of a `count_s x count_t` control grid with a knot vector for each direction
    /// (built for `count_s` and `count_t` control points: [`KnotVector::uniform`],
    /// [`KnotVector::open_uniform`] or [`KnotVector::new`]).
    ///
    /// # Errors
    /// [`SurfaceError::ControlGrid`] (also when a knot vector is for another count),
    /// [`SurfaceError::NonFinite`].
    pub fn new(
        points: Vec<DVec3>,
        knots_s: KnotVector,
        knots_t: KnotVector,
    ) -> Result<Self, SurfaceError> {
        let (count_s, count_t) = (knots_s.control_point_count(), knots_t.control_point_count());
        check_grid(&points, count_s, count_t)?;
        Ok(Self {
            points,
            knots_s,
            knots_t,
        })
    }

    /// The control points, `P_ij` at `i * count_t + j`.
    #[must_use]
    pub fn control_points(&self) -> &[DVec3] {
        &self.points
    }

    /// The knot vectors in `s` and `t`.
    #[must_use]
    pub fn knot_vectors(&self) -> (&KnotVector, &KnotVector) {
        (&self.knots_s, &self.knots_t)
    }
}

impl ParametricSurface for BSplineSurface {
    fn domain(&self) -> ParameterDomain {
        ParameterDomain {
            s: self.knots_s.domain(),
            t: self.knots_t.domain(),
        }
    }

    /// `p` and its partials from the non-zero basis functions and their derivatives in each
    /// direction ([`KnotVector::nonzero_basis`]).
    fn evaluate(&self, s: f64, t: f64) -> Result<SurfacePoint, SurfaceError> {
        let basis = self
            .knots_s
            .nonzero_basis(s, 1)
            .zip(self.knots_t.nonzero_basis(t, 1));
        let Some((bs, bt)) = basis else {
            return Err(self.domain().out_of_domain(s, t));
        };
        let count_t = self.knots_t.control_point_count();
        let sum =
            |a: &[f64], b: &[f64]| tensor_sum(&self.points, count_t, (bs.first, a), (bt.first, b));
        Ok(SurfacePoint {
            position: sum(bs.row(0), bt.row(0)),
            ds: sum(bs.row(1), bt.row(0)),
            dt: sum(bs.row(0), bt.row(1)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::test_support::{assert_close3, point3};
    use crate::curve::{BSplineCurve, BezierCurve};
    use crate::surface::tessellate;
    use crate::surface::test_support::*;
    use proptest::prelude::*;

    fn grid(max: usize) -> impl Strategy<Value = (Vec<DVec3>, usize, usize)> {
        (1..max, 1..max)
            .prop_flat_map(|(a, b)| (proptest::collection::vec(point3(), a * b), Just(a), Just(b)))
    }

    /// A control grid with orders `(ka, kb)` in `orders`, at most 3 more points than the order
    /// in each direction: `(points, a, b, ka, kb)`.
    fn grid_with_orders(
        orders: std::ops::Range<usize>,
    ) -> impl Strategy<Value = (Vec<DVec3>, usize, usize, usize, usize)> {
        (orders.clone(), orders, 0usize..4, 0usize..4).prop_flat_map(|(ka, kb, ea, eb)| {
            let (a, b) = (ka + ea, kb + eb);
            (
                proptest::collection::vec(point3(), a * b),
                Just(a),
                Just(b),
                Just(ka),
                Just(kb),
            )
        })
    }

    #[test]
    fn bezier_surface_rows_are_bezier_curves() {
        // At s = 0 the surface is the Bezier curve of the first row.
        let points: Vec<DVec3> = (0..12)
            .map(|i| DVec3::new(i as f64, (i * i % 7) as f64, (i % 3) as f64))
            .collect();
        let surface = BezierSurface::new(points.clone(), 3, 4).unwrap();
        let row = BezierCurve::new(points[..4].to_vec()).unwrap();
        for t in [0.0, 0.3, 1.0] {
            assert_close3(
                surface.evaluate(0.0, t).unwrap().position,
                row.point(t),
                1e-13,
                "row",
            );
        }
        assert!(BezierSurface::new(points, 5, 2).is_err());
        assert!(surface.evaluate(1.5, 0.0).is_err());
    }

    proptest! {
        #[test]
        fn bezier_surface_interpolates_corners((points, a, b) in grid(6)) {
            let surface = BezierSurface::new(points.clone(), a, b).unwrap();
            let p = |s, t| surface.evaluate(s, t).unwrap().position;
            assert_close3(p(0.0, 0.0), points[0], 1e-13, "corner 00");
            assert_close3(p(0.0, 1.0), points[b - 1], 1e-13, "corner 01");
            assert_close3(p(1.0, 0.0), points[(a - 1) * b], 1e-13, "corner 10");
            assert_close3(p(1.0, 1.0), points[a * b - 1], 1e-13, "corner 11");
        }

        #[test]
        fn bezier_surface_partials_equal_central_differences((points, a, b) in grid(6)) {
            let surface = BezierSurface::new(points, a, b).unwrap();
            assert_partials_match_differences(&surface, 3, 1e-5);
        }

        #[test]
        fn bspline_surface_partials_equal_central_differences((points, a, b, ka, kb) in grid_with_orders(3..5)) {
            // (Orders 1 and 2 have kinks at knots, where central differences do not converge.)
            let surface = BSplineSurface::new(points, KnotVector::open_uniform(ka, a).unwrap(), KnotVector::uniform(kb, b).unwrap()).unwrap();
            assert_partials_match_differences(&surface, 3, 1e-5);
        }

        #[test]
        fn surface_normals_perpendicular_to_partials((points, a, b, ka, kb) in grid_with_orders(2..5)) {
            let bspline = BSplineSurface::new(points.clone(), KnotVector::open_uniform(ka, a).unwrap(), KnotVector::open_uniform(kb, b).unwrap()).unwrap();
            assert_normals_perpendicular(&bspline, 4);
            assert_normals_perpendicular(&BezierSurface::new(points, a, b).unwrap(), 4);
        }

        #[test]
        fn bspline_surface_isoline_is_bspline_curve((points, a, b, ka, kb) in grid_with_orders(1..5), s in 0.0..=1.0f64, t in 0.0..=1.0f64) {
            let (knots_s, knots_t) = (KnotVector::open_uniform(ka, a).unwrap(), KnotVector::uniform(kb, b).unwrap());
            let surface = BSplineSurface::new(points.clone(), knots_s.clone(), knots_t.clone()).unwrap();
            let d = surface.domain();
            let (s, t) = (d.s.0 + (d.s.1 - d.s.0) * s, d.t.0 + (d.t.1 - d.t.0) * t);
            // p(s, t) = sum_i N_i(s) Q_i(t) with Q_i the B-spline curve of row i.
            let q: Vec<DVec3> = (0..a).map(|i| BSplineCurve::new(points[i * b..(i + 1) * b].to_vec(), knots_t.clone()).unwrap().point(t).unwrap()).collect();
            let column = BSplineCurve::new(q, knots_s).unwrap();
            assert_close3(surface.evaluate(s, t).unwrap().position, column.point(s).unwrap(), 1e-11, "isoline");
        }
    }

    #[test]
    fn tessellation_has_the_grid_layout() {
        let points: Vec<DVec3> = (0..9)
            .map(|i| DVec3::new((i / 3) as f64, (i % 3) as f64, 0.0))
            .collect();
        let surface = BSplineSurface::new(
            points,
            KnotVector::open_uniform(3, 3).unwrap(),
            KnotVector::open_uniform(3, 3).unwrap(),
        )
        .unwrap();
        let mesh = tessellate(&surface, 4, 5).unwrap();
        mesh.validate().unwrap();
        assert_eq!(mesh.positions.len(), 30);
        assert_eq!(mesh.triangles.len(), 40);
        assert_eq!(mesh.uvs[29], glam::Vec2::new(1.0, 1.0));
        assert_eq!(mesh.positions[29], glam::Vec3::new(2.0, 2.0, 0.0));
        // The plane x-y with s along x and t along y: normal +z, triangles counter-clockwise.
        assert!(mesh.normals.iter().all(|n| (n.z - 1.0).abs() < 1e-6));
        assert_winding_matches_normals(&mesh);
        assert!(tessellate(&surface, 0, 5).is_err());
        assert!(tessellate(&surface, 1 << 14, 1 << 14).is_err());
    }

    #[test]
    fn collapsed_edge_has_a_normal() {
        // A Bezier patch whose first row collapses to a point (a degenerate corner edge): the
        // normal at s = 0 is the limit, here the plane's +z.
        let mut points = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                let r = i as f64;
                let a = j as f64 * 0.5;
                points.push(DVec3::new(r * a.cos(), r * a.sin(), 0.0));
            }
        }
        let surface = BezierSurface::new(points, 3, 3).unwrap();
        assert!(surface.evaluate(0.0, 0.5).unwrap().normal().is_none());
        let n = surface.normal(0.0, 0.5).unwrap().unwrap();
        assert!((n - DVec3::Z).length() < 1e-6, "{n}");
    }
}
