//! B-spline curves (course III.3.4): evaluation by de Boor's algorithm and by the basis sum,
//! derivatives and knot insertion (Boehm). Conventions: see [`crate::curve`].

use glam::{DVec2, DVec3};

use super::knots::KnotVector;
use super::{check_control_points, check_in_domain, ControlPoint, CurveError};

/// A B-spline curve `p(u) = sum_(i=0..n) P_i N_(i,k)(u)` on `u in [t_(k-1), t_(n+1)]` (course
/// III.3.4.1): `n + 1` control points, order `k` (degree `k - 1`), `n + k + 1` knots. It lies in
/// the convex hull of its control points, and moving `P_i` changes it only on
/// `[t_i, t_(i+k))`.
#[derive(Clone, Debug, PartialEq)]
pub struct BSplineCurve<P> {
    points: Vec<P>,
    knots: KnotVector,
}

/// A plane B-spline curve.
pub type BSplineCurve2 = BSplineCurve<DVec2>;
/// A space B-spline curve.
pub type BSplineCurve3 = BSplineCurve<DVec3>;

impl<P: ControlPoint> BSplineCurve<P> {
    /// The curve with these control points and this (validated) knot vector.
    ///
    /// # Errors
    /// [`CurveError::NoControlPoints`], [`CurveError::NonFiniteControlPoint`], and
    /// [`CurveError::KnotCount`] if the knot vector was built for another number of points.
    pub fn new(points: Vec<P>, knots: KnotVector) -> Result<Self, CurveError> {
        check_control_points(&points)?;
        if knots.control_point_count() != points.len() {
            let order = knots.order();
            return Err(CurveError::KnotCount {
                found: knots.knots().len(),
                expected: points.len() + order,
                control_points: points.len(),
                order,
            });
        }
        Ok(Self { points, knots })
    }

    /// The curve with an explicit (non-uniform) knot vector `knots` of `points.len() + order`
    /// values (see [`KnotVector::new`] for the rules).
    ///
    /// # Errors
    /// Those of [`KnotVector::new`] and [`BSplineCurve::new`].
    pub fn with_knots(points: Vec<P>, order: usize, knots: Vec<f64>) -> Result<Self, CurveError> {
        check_control_points(&points)?;
        let knots = KnotVector::new(knots, order, points.len())?;
        Self::new(points, knots)
    }

    /// The curve on the uniform knot vector `t_j = j` ([`KnotVector::uniform`]; domain
    /// `[k - 1, n + 1]`).
    ///
    /// # Errors
    /// [`CurveError::NoControlPoints`], [`CurveError::NonFiniteControlPoint`],
    /// [`CurveError::InvalidOrder`].
    pub fn uniform(points: Vec<P>, order: usize) -> Result<Self, CurveError> {
        check_control_points(&points)?;
        let knots = KnotVector::uniform(order, points.len())?;
        Self::new(points, knots)
    }

    /// The clamped curve on the open uniform knot vector ([`KnotVector::open_uniform`]; domain
    /// `[0, n - k + 2]`), which starts at `P_0` and ends at `P_n`.
    ///
    /// # Errors
    /// [`CurveError::NoControlPoints`], [`CurveError::NonFiniteControlPoint`],
    /// [`CurveError::InvalidOrder`].
    pub fn open_uniform(points: Vec<P>, order: usize) -> Result<Self, CurveError> {
        check_control_points(&points)?;
        let knots = KnotVector::open_uniform(order, points.len())?;
        Self::new(points, knots)
    }

    /// The closed (periodic) uniform B-spline of the closed control polygon `Q_0 .. Q_(m-1)`:
    /// control points `Q_0 .. Q_(m-1), Q_0 .. Q_(k-2)` on the uniform knots `t_j = j`, domain
    /// `[k - 1, m + k - 1]`; `p(k - 1) = p(m + k - 1)` and the curve is `C^(k-2)` there too.
    ///
    /// # Errors
    /// [`CurveError::NoControlPoints`], [`CurveError::NonFiniteControlPoint`],
    /// [`CurveError::InvalidOrder`] if `order` is 0 or more than `m` (a span would repeat a
    /// point; checked before the polygon is wrapped, so a huge order is not allocated).
    pub fn periodic(points: &[P], order: usize) -> Result<Self, CurveError> {
        check_control_points(points)?;
        if order == 0 || order > points.len() {
            return Err(CurveError::InvalidOrder {
                order,
                control_points: points.len(),
            });
        }
        let wrapped: Vec<P> = points
            .iter()
            .chain(points.iter().cycle().take(order - 1))
            .copied()
            .collect();
        Self::uniform(wrapped, order)
    }

    /// The control points `P_0 .. P_n`.
    #[must_use]
    pub fn control_points(&self) -> &[P] {
        &self.points
    }

    /// The knot vector.
    #[must_use]
    pub fn knot_vector(&self) -> &KnotVector {
        &self.knots
    }

    /// The order `k` (degree + 1).
    #[must_use]
    pub fn order(&self) -> usize {
        self.knots.order()
    }

    /// The degree `k - 1`.
    #[must_use]
    pub fn degree(&self) -> usize {
        self.knots.degree()
    }

    /// The parameter domain `[t_(k-1), t_(n+1)]`.
    #[must_use]
    pub fn domain(&self) -> (f64, f64) {
        self.knots.domain()
    }

    /// `p(u)` by de Boor's algorithm: on the span `j` ([`KnotVector::span`]), start from
    /// `d_r = P_(j-k+1+r)`, `r = 0 .. k - 1`, and for `r = 1 .. k - 1` replace, from the top,
    /// `d_i = (1 - a) d_(i-1) + a d_i` with `a = (u - t_(i+j-k+1)) / (t_(i+1+j-r) - t_(i+j-k+1))`;
    /// `p(u) = d_(k-1)`.
    ///
    /// # Errors
    /// [`CurveError::ParameterOutOfDomain`] outside the domain or for NaN.
    pub fn point(&self, u: f64) -> Result<P, CurveError> {
        let j = self.span(u)?;
        let p = self.degree();
        let t = self.knots.knots();
        let mut d: Vec<P> = self.points[j - p..=j].to_vec();
        for r in 1..=p {
            for i in (r..=p).rev() {
                let lo = t[i + j - p];
                let a = (u - lo) / (t[i + 1 + j - r] - lo);
                d[i] = d[i - 1] * (1.0 - a) + d[i] * a;
            }
        }
        Ok(d[p])
    }

    /// `p(u)` by the basis sum `sum_i P_i N_(i,k)(u)` with the course's Cox-de Boor recursion
    /// ([`KnotVector::basis`]); slower than [`BSplineCurve::point`], same value up to rounding.
    ///
    /// # Errors
    /// [`CurveError::ParameterOutOfDomain`].
    pub fn point_basis_sum(&self, u: f64) -> Result<P, CurveError> {
        check_in_domain(u, self.domain())?;
        Ok(self
            .points
            .iter()
            .enumerate()
            .fold(P::ZERO, |acc, (i, &p)| acc + p * self.knots.basis(i, u)))
    }

    /// The `r`-th derivative `d^r p / du^r = sum_i P_i N^(r)_(i,k)(u)` with the basis derivatives
    /// of [`KnotVector::nonzero_basis`] (right derivatives at knots, left ones at the right end
    /// of the domain; zero for `r >= k`). `r = 0` is the point.
    ///
    /// # Errors
    /// [`CurveError::ParameterOutOfDomain`].
    pub fn derivative(&self, u: f64, r: usize) -> Result<P, CurveError> {
        let basis = self.basis_at(u, r)?;
        Ok(basis
            .row(r)
            .iter()
            .zip(&self.points[basis.first..])
            .fold(P::ZERO, |acc, (&n, &p)| acc + p * n))
    }

    /// `[p(u), p'(u), .., p^(r)(u)]` from one basis evaluation.
    ///
    /// # Errors
    /// [`CurveError::ParameterOutOfDomain`].
    pub fn derivatives(&self, u: f64, r: usize) -> Result<Vec<P>, CurveError> {
        let basis = self.basis_at(u, r)?;
        let points = &self.points[basis.first..];
        Ok((0..basis.rows())
            .map(|r| basis.row(r))
            .map(|row| {
                row.iter()
                    .zip(points)
                    .fold(P::ZERO, |acc, (&n, &p)| acc + p * n)
            })
            .collect())
    }

    fn basis_at(&self, u: f64, r: usize) -> Result<super::knots::BasisDerivatives, CurveError> {
        self.knots
            .nonzero_basis(u, r)
            .ok_or_else(|| self.out_of_domain(u))
    }

    /// The derivative as a B-spline of order `k - 1` on the knots `t_1 .. t_(n+k-1)` (same
    /// domain), with control points `Q_i = (k - 1) (P_(i+1) - P_i) / (t_(i+k) - t_(i+1))`,
    /// `i = 0 .. n - 1` (`0/0 = 0`). For `k = 1` (piecewise constant) the zero curve on the same
    /// knots.
    #[must_use]
    pub fn derivative_curve(&self) -> Self {
        let k = self.order();
        if k == 1 {
            return Self {
                points: vec![P::ZERO; self.points.len()],
                knots: self.knots.clone(),
            };
        }
        let t = self.knots.knots();
        let points = (0..self.points.len() - 1)
            .map(|i| {
                let den = t[i + k] - t[i + 1];
                if den == 0.0 {
                    P::ZERO
                } else {
                    (self.points[i + 1] - self.points[i]) * ((k - 1) as f64 / den)
                }
            })
            .collect();
        Self {
            points,
            knots: self.knots.derivative(),
        }
    }

    /// Inserts the knot `u` once (Boehm's algorithm): on the span `j` of `u`, with `p = k - 1`,
    /// `Q_i = P_i` for `i <= j - p`, `Q_i = (1 - a_i) P_(i-1) + a_i P_i` with
    /// `a_i = (u - t_i) / (t_(i+p) - t_i)` for `j - p < i <= j`, `Q_i = P_(i-1)` for `i > j`. The
    /// curve (as a function of `u`) is unchanged; it gains one control point.
    ///
    /// # Errors
    /// [`CurveError::ParameterOutOfDomain`]; [`CurveError::InsertionMultiplicity`] if `u` is
    /// already a knot of multiplicity `k`.
    pub fn insert_knot(&self, u: f64) -> Result<Self, CurveError> {
        let j = self.span(u)?;
        let k = self.order();
        let multiplicity = self.knots.multiplicity(u) + 1;
        if multiplicity > k {
            return Err(CurveError::InsertionMultiplicity {
                value: u,
                multiplicity,
                order: k,
            });
        }
        let p = k - 1;
        let t = self.knots.knots();
        let points = (0..=self.points.len())
            .map(|i| {
                if i + p <= j {
                    self.points[i]
                } else if i > j {
                    self.points[i - 1]
                } else {
                    let a = (u - t[i]) / (t[i + p] - t[i]);
                    self.points[i - 1] * (1.0 - a) + self.points[i] * a
                }
            })
            .collect();
        Ok(Self {
            points,
            knots: self.knots.inserted(u)?,
        })
    }

    fn span(&self, u: f64) -> Result<usize, CurveError> {
        self.knots.span(u).ok_or_else(|| self.out_of_domain(u))
    }

    fn out_of_domain(&self, value: f64) -> CurveError {
        let (start, end) = self.domain();
        CurveError::ParameterOutOfDomain { value, start, end }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::test_support::*;
    use crate::curve::BezierCurve;
    use proptest::prelude::*;

    /// A curve of 1..9 control points with a random valid knot vector.
    fn curve3() -> impl Strategy<Value = BSplineCurve3> {
        (1usize..5, 0usize..5).prop_flat_map(|(order, extra)| {
            let count = order + extra;
            (
                proptest::collection::vec(point3(), count),
                knot_gaps(count + order),
            )
                .prop_filter_map("invalid knots", move |(points, gaps)| {
                    let knots = gaps
                        .iter()
                        .scan(0.0, |t, g| {
                            *t += g;
                            Some(*t)
                        })
                        .collect();
                    BSplineCurve::with_knots(points, order, knots).ok()
                })
        })
    }

    /// `u` in the domain from `s in [0, 1]`, exactly the end at `s = 1`.
    fn param(c: &BSplineCurve3, s: f64) -> f64 {
        let (a, b) = c.domain();
        if s >= 1.0 {
            b
        } else {
            a + (b - a) * s
        }
    }

    #[test]
    fn uniform_cubic_example() {
        // Uniform cubic on four points: p(3) = (P0 + 4 P1 + P2) / 6.
        let pts = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 3.0),
            DVec2::new(3.0, 3.0),
            DVec2::new(4.0, 0.0),
        ];
        let c = BSplineCurve2::uniform(pts.clone(), 4).unwrap();
        assert_eq!(c.domain(), (3.0, 4.0));
        let expected = (pts[0] + pts[1] * 4.0 + pts[2]) / 6.0;
        assert!((c.point(3.0).unwrap() - expected).length() < 1e-14);
        assert!((c.point(4.0).unwrap() - (pts[1] + pts[2] * 4.0 + pts[3]) / 6.0).length() < 1e-14);
        assert!(c.point(2.99).is_err());
        assert!(c.point(f64::NAN).is_err());
    }

    #[test]
    fn scipy_style_example() {
        // scipy.interpolate.BSpline(t=[0,1,2,3,4,5,6], c=[-1,2,0,-1], k=2)(2.5) = 1.375
        // (the example of scipy's documentation; order 3 here).
        let c = BSplineCurve::with_knots(
            vec![-1.0, 2.0, 0.0, -1.0],
            3,
            (0..7).map(f64::from).collect(),
        )
        .unwrap();
        assert!((c.point(2.5).unwrap() - 1.375).abs() < 1e-15);
        assert!((c.point_basis_sum(2.5).unwrap() - 1.375).abs() < 1e-15);
    }

    #[test]
    fn periodic_curve_is_closed() {
        let square = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        let c = BSplineCurve2::periodic(&square, 4).unwrap();
        let (a, b) = c.domain();
        assert_eq!((a, b), (3.0, 7.0));
        for r in 0..3 {
            assert!((c.derivative(a, r).unwrap() - c.derivative(b, r).unwrap()).length() < 1e-12);
        }
    }

    #[test]
    fn insertion_at_full_multiplicity_is_refused() {
        let c = BSplineCurve::open_uniform(vec![0.0, 1.0, 3.0, 2.0], 3).unwrap();
        assert_eq!(
            c.insert_knot(2.0),
            Err(CurveError::InsertionMultiplicity {
                value: 2.0,
                multiplicity: 4,
                order: 3
            })
        );
        assert!(c.insert_knot(2.5).is_err());
        let once = c.insert_knot(1.0).unwrap().insert_knot(1.0).unwrap();
        assert!(once.insert_knot(1.0).is_err());
    }

    proptest! {
        #[test]
        fn clamped_bspline_endpoint_interpolation(points in proptest::collection::vec(point3(), 1..10), order in 1usize..6) {
            prop_assume!(order <= points.len());
            let c = BSplineCurve::open_uniform(points.clone(), order).unwrap();
            let (a, b) = c.domain();
            prop_assert_eq!(c.point(a).unwrap(), points[0]);
            prop_assert_eq!(c.point(b).unwrap(), points[points.len() - 1]);
        }

        #[test]
        fn de_boor_equals_basis_sum(c in curve3(), s in unit_param()) {
            let u = param(&c, s);
            assert_close3(c.point(u).unwrap(), c.point_basis_sum(u).unwrap(), 1e-11, "de Boor vs basis sum");
            assert_close3(c.derivative(u, 0).unwrap(), c.point(u).unwrap(), 1e-11, "A2.3 vs de Boor");
        }

        #[test]
        fn bspline_convex_hull(points in proptest::collection::vec(point2(), 2..9), order in 1usize..5, s in unit_param()) {
            // The point lies in the convex hull of the k control points active on its span,
            // hence of all: checked as a convex combination (non-negative weights summing to 1).
            prop_assume!(order <= points.len());
            let c = BSplineCurve2::uniform(points.clone(), order).unwrap();
            let (a, b) = c.domain();
            let u = if s >= 1.0 { b } else { a + (b - a) * s };
            let k = c.knot_vector();
            let weights: Vec<f64> = (0..points.len()).map(|i| k.basis(i, u)).collect();
            prop_assert!(weights.iter().all(|&w| w >= 0.0));
            prop_assert!((weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let q = c.point(u).unwrap();
            let combo = weights.iter().zip(&points).fold(DVec2::ZERO, |acc, (&w, &p)| acc + p * w);
            prop_assert!((q - combo).length() < 1e-11);
        }

        #[test]
        fn bspline_affine_invariance(c in curve3(), m in rotation(), shift in point3(), s in unit_param()) {
            let map = |p: DVec3| m * (p * DVec3::new(1.5, 0.5, 2.0)) + shift;
            let mapped = BSplineCurve::new(c.control_points().iter().map(|&p| map(p)).collect(), c.knot_vector().clone()).unwrap();
            let u = param(&c, s);
            assert_close3(mapped.point(u).unwrap(), map(c.point(u).unwrap()), 1e-11, "affine invariance");
        }

        #[test]
        fn clamped_bspline_of_full_order_is_bezier(points in proptest::collection::vec(point3(), 1..10), t in unit_param()) {
            let b = BSplineCurve::open_uniform(points.clone(), points.len()).unwrap();
            prop_assert_eq!(b.domain(), (0.0, 1.0));
            let z = BezierCurve::new(points).unwrap();
            assert_close3(b.point(t).unwrap(), z.point(t), 1e-11, "B-spline vs Bezier");
        }

        #[test]
        fn bspline_local_support(c in curve3(), i in 0usize..10, delta in point3(), s in 0.0..1.0f64) {
            let i = i % c.control_points().len();
            let mut moved = c.control_points().to_vec();
            moved[i] += delta;
            let d = BSplineCurve::new(moved, c.knot_vector().clone()).unwrap();
            let t = c.knot_vector().knots();
            let u = param(&c, s);
            if u < t[i] || u >= t[i + c.order()] {
                prop_assert_eq!(c.point(u).unwrap(), d.point(u).unwrap(), "u = {} outside [t_i, t_(i+k))", u);
            }
        }

        #[test]
        fn knot_insertion_leaves_curve_unchanged(c in curve3(), at in unit_param(), s in unit_param()) {
            let u_new = param(&c, at);
            prop_assume!(c.knot_vector().multiplicity(u_new) < c.order());
            let inserted = c.insert_knot(u_new).unwrap();
            prop_assert_eq!(inserted.control_points().len(), c.control_points().len() + 1);
            prop_assert_eq!(inserted.domain(), c.domain());
            let u = param(&c, s);
            assert_close3(inserted.point(u).unwrap(), c.point(u).unwrap(), 1e-11, "after insertion");
        }

        #[test]
        fn bspline_derivatives_equal_central_differences(c in curve3(), s in 0.0..1.0f64, r in 1usize..4) {
            let u = param(&c, s);
            let h = 1e-5;
            let (a, b) = c.domain();
            prop_assume!(u - h > a && u + h < b);
            prop_assume!(c.knot_vector().knots().iter().all(|&t| (t - u).abs() > 3.0 * h));
            let fd = (c.derivative(u + h, r - 1).unwrap() - c.derivative(u - h, r - 1).unwrap()) / (2.0 * h);
            let exact = c.derivative(u, r).unwrap();
            prop_assert!((fd - exact).length() <= 1e-4 * (1.0 + exact.length()) * 10f64.powi(r as i32), "r {r}: {fd} vs {exact}");
            // The derivative curve gives the same first derivative.
            assert_close3(c.derivative_curve().point(u).unwrap(), c.derivative(u, 1).unwrap(), 1e-9, "derivative curve");
        }
    }
}
