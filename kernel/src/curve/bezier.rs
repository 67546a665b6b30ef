//! Bezier curves (course III.3.3): evaluation by the Bernstein sum and by de Casteljau,
//! hodographs, subdivision and degree elevation.

use glam::{DVec2, DVec3};

use super::bernstein::bernstein_basis;
use super::{check_control_points, check_in_domain, ControlPoint, CurveError};

/// A Bezier curve of degree `d` with control points `P_0 .. P_d` (course III.3.3.1):
/// `p(t) = sum_(i=0..d) P_i B_(i,d)(t)`, `t in [0, 1]`. It passes through `P_0` (at `t = 0`)
/// and `P_d` (at `t = 1`) and lies in the convex hull of its control points.
#[derive(Clone, Debug, PartialEq)]
pub struct BezierCurve<P> {
    points: Vec<P>,
}

/// A plane Bezier curve.
pub type BezierCurve2 = BezierCurve<DVec2>;
/// A space Bezier curve.
pub type BezierCurve3 = BezierCurve<DVec3>;

/// Runs de Casteljau's triangle on `points` at `t`, calling `visit(r, column)` with the points
/// `b_i^r, i = 0 .. d - r` of each column `r = 0 .. d` (`b_i^0 = P_i`,
/// `b_i^r = (1 - t) b_i^(r-1) + t b_(i+1)^(r-1)`), and returns `b_0^d = p(t)`.
fn de_casteljau<P: ControlPoint>(points: &[P], t: f64, mut visit: impl FnMut(usize, &[P])) -> P {
    let mut b = points.to_vec();
    let s = 1.0 - t;
    visit(0, &b);
    for r in 1..b.len() {
        for i in 0..b.len() - r {
            b[i] = b[i] * s + b[i + 1] * t;
        }
        visit(r, &b[..b.len() - r]);
    }
    b[0]
}

impl<P: ControlPoint> BezierCurve<P> {
    /// The Bezier curve with these control points (`d + 1` points give degree `d`).
    ///
    /// # Errors
    /// [`CurveError::NoControlPoints`], [`CurveError::NonFiniteControlPoint`].
    pub fn new(points: Vec<P>) -> Result<Self, CurveError> {
        check_control_points(&points)?;
        Ok(Self { points })
    }

    /// The control points `P_0 .. P_d`.
    #[must_use]
    pub fn control_points(&self) -> &[P] {
        &self.points
    }

    /// The degree `d` (number of control points minus one; the course's "order" of a Bezier
    /// curve, III.3.3.1).
    #[must_use]
    pub fn degree(&self) -> usize {
        self.points.len() - 1
    }

    /// `p(t)` by de Casteljau's algorithm: repeated linear interpolation
    /// `b_i^r = (1 - t) b_i^(r-1) + t b_(i+1)^(r-1)`, `p(t) = b_0^d`. Numerically stable for
    /// `t in [0, 1]`; outside it, the polynomial's extrapolation.
    #[must_use]
    pub fn point(&self, t: f64) -> P {
        de_casteljau(&self.points, t, |_, _| ())
    }

    /// `p(t)` by the Bernstein sum of course III.3.3.1, `sum_i P_i B_(i,d)(t)`.
    #[must_use]
    pub fn point_bernstein(&self, t: f64) -> P {
        bernstein_basis(self.degree(), t)
            .iter()
            .zip(&self.points)
            .fold(P::ZERO, |acc, (&b, &p)| acc + p * b)
    }

    /// The hodograph `p'(t)`, a Bezier curve of degree `d - 1` with control points
    /// `d (P_(i+1) - P_i)`. The derivative of a constant (degree 0) is the zero curve of degree 0.
    #[must_use]
    pub fn hodograph(&self) -> Self {
        let d = self.degree();
        if d == 0 {
            return Self {
                points: vec![P::ZERO],
            };
        }
        let points = self
            .points
            .windows(2)
            .map(|w| (w[1] - w[0]) * d as f64)
            .collect();
        Self { points }
    }

    /// The `r`-th derivative as a curve: the hodograph applied `r` times (degree `d - r`; the
    /// zero curve when `r > d`).
    #[must_use]
    pub fn derivative_curve(&self, r: usize) -> Self {
        (0..r).fold(self.clone(), |c, _| c.hodograph())
    }

    /// The `r`-th derivative `d^r p / dt^r` at `t`: `d! / (d - r)! sum_i Delta^r P_i B_(i,d-r)(t)`
    /// with forward differences `Delta^r P_i`, evaluated by de Casteljau on the `r`-th
    /// hodograph. Zero for `r > d`.
    #[must_use]
    pub fn derivative(&self, t: f64, r: usize) -> P {
        self.derivative_curve(r).point(t)
    }

    /// Splits the curve at `t in [0, 1]` into the Bezier curves of `[0, t]` and `[t, 1]`, each
    /// reparametrised over `[0, 1]`, of the same degree: the left one has the control points
    /// `b_0^0, b_0^1, .., b_0^d` of de Casteljau's triangle, the right one `b_0^d, b_1^(d-1),
    /// .., b_d^0`.
    ///
    /// # Errors
    /// [`CurveError::ParameterOutOfDomain`] if `t` is not in `[0, 1]`.
    pub fn subdivide(&self, t: f64) -> Result<(Self, Self), CurveError> {
        check_in_domain(t, (0.0, 1.0))?;
        let mut left = Vec::with_capacity(self.points.len());
        let mut right = Vec::with_capacity(self.points.len());
        de_casteljau(&self.points, t, |_, column| {
            left.push(column[0]);
            right.push(column[column.len() - 1]);
        });
        right.reverse();
        Ok((Self { points: left }, Self { points: right }))
    }

    /// The same curve with degree `d + 1`: `Q_0 = P_0`, `Q_(d+1) = P_d`,
    /// `Q_i = (i / (d + 1)) P_(i-1) + (1 - i / (d + 1)) P_i` for `1 <= i <= d`.
    #[must_use]
    pub fn elevate_degree(&self) -> Self {
        let n = self.points.len(); // d + 1
        let mut points = Vec::with_capacity(n + 1);
        points.push(self.points[0]);
        for i in 1..n {
            let a = i as f64 / n as f64;
            points.push(self.points[i - 1] * a + self.points[i] * (1.0 - a));
        }
        points.push(self.points[n - 1]);
        Self { points }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::test_support::*;
    use proptest::prelude::*;

    fn curve3(max: usize) -> impl Strategy<Value = BezierCurve3> {
        proptest::collection::vec(point3(), 1..max).prop_map(|p| BezierCurve::new(p).unwrap())
    }

    #[test]
    fn quadratic_example() {
        // p(t) = (1-t)^2 P0 + 2 t (1-t) P1 + t^2 P2; at t = 1/2: (P0 + 2 P1 + P2) / 4.
        let c = BezierCurve2::new(vec![
            DVec2::ZERO,
            DVec2::new(1.0, 2.0),
            DVec2::new(2.0, 0.0),
        ])
        .unwrap();
        assert_eq!(c.point(0.5), DVec2::new(1.0, 1.0));
        assert_eq!(c.point_bernstein(0.5), DVec2::new(1.0, 1.0));
        assert_eq!(c.derivative(0.0, 1), DVec2::new(2.0, 4.0));
        assert_eq!(c.derivative(0.3, 2), DVec2::new(0.0, -8.0));
        assert_eq!(c.derivative(0.3, 3), DVec2::ZERO);
    }

    #[test]
    fn rejects_bad_control_points() {
        assert_eq!(BezierCurve2::new(vec![]), Err(CurveError::NoControlPoints));
        assert_eq!(
            BezierCurve::new(vec![0.0, f64::NAN]),
            Err(CurveError::NonFiniteControlPoint { index: 1 })
        );
        let c = BezierCurve::new(vec![0.0, 1.0]).unwrap();
        assert!(c.subdivide(1.5).is_err());
        assert!(c.subdivide(f64::NAN).is_err());
    }

    proptest! {
        #[test]
        fn bezier_endpoint_interpolation(c in curve3(10)) {
            let p = c.control_points();
            prop_assert_eq!(c.point(0.0), p[0]);
            prop_assert_eq!(c.point(1.0), p[p.len() - 1]);
        }

        #[test]
        fn de_casteljau_equals_bernstein_sum(c in curve3(12), t in unit_param()) {
            assert_close3(c.point(t), c.point_bernstein(t), 1e-12, "de Casteljau vs Bernstein");
        }

        #[test]
        fn bezier_convex_hull(points in proptest::collection::vec(point2(), 1..9), t in unit_param()) {
            // The point is a convex combination of the control points: on the inner side of
            // every supporting line of the control polygon's hull (checked against all lines
            // through two control points that have every control point on one side).
            let c = BezierCurve2::new(points.clone()).unwrap();
            let q = c.point(t);
            for &a in &points {
                for &b in &points {
                    let e = b - a;
                    if e.length() < 1e-9 { continue; }
                    let sides: Vec<f64> = points.iter().map(|&p| e.perp_dot(p - a)).collect();
                    let scale = e.length() * 20.0;
                    if sides.iter().all(|&s| s >= -1e-12 * scale) {
                        prop_assert!(e.perp_dot(q - a) >= -1e-9 * scale, "point {q} outside hull");
                    }
                }
            }
        }

        #[test]
        fn bezier_affine_invariance(c in curve3(9), m in rotation(), shift in point3(), scale in 0.2..3.0f64, t in unit_param()) {
            let map = |p: DVec3| m * (p * DVec3::new(scale, 1.0, 2.0 - scale * 0.5)) + shift;
            let mapped = BezierCurve::new(c.control_points().iter().map(|&p| map(p)).collect()).unwrap();
            assert_close3(mapped.point(t), map(c.point(t)), 1e-11, "affine invariance");
        }

        #[test]
        fn bezier_derivatives_equal_central_differences(c in curve3(8), t in 0.05..0.95f64, r in 1usize..4) {
            let h = 1e-4;
            let fd = (c.derivative(t + h, r - 1) - c.derivative(t - h, r - 1)) / (2.0 * h);
            let exact = c.derivative(t, r);
            // Central difference error h^2/6 |p'''|; the control points are bounded by 10.
            let tol = 1e-5 * 8f64.powi(r as i32 + 2);
            prop_assert!((fd - exact).length() <= tol, "r = {r}: {fd} vs {exact}");
        }

        #[test]
        fn bezier_subdivision_reproduces_curve(c in curve3(9), split in unit_param(), t in unit_param()) {
            let (left, right) = c.subdivide(split).unwrap();
            assert_close3(left.point(t), c.point(split * t), 1e-11, "left part");
            assert_close3(right.point(t), c.point(split + (1.0 - split) * t), 1e-11, "right part");
        }

        #[test]
        fn degree_elevation_keeps_curve(c in curve3(9), t in unit_param()) {
            let e = c.elevate_degree();
            prop_assert_eq!(e.degree(), c.degree() + 1);
            assert_close3(e.point(t), c.point(t), 1e-12, "elevated");
        }
    }
}
