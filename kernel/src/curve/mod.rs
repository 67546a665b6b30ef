//! Parametric curves of course chapter III.3: Bernstein polynomials and Bezier curves
//! (III.3.3) and B-splines with the Cox-de Boor recursion (III.3.4), in 2D and 3D, in `f64`.
//!
//! # Conventions (read these before comparing with another library)
//!
//! - A curve is generic over its control point type [`ControlPoint`]: `f64` (a scalar
//!   function, as the thesis' B-spline control functions), [`glam::DVec2`] and
//!   [`glam::DVec3`]. Aliases: [`BezierCurve2`], [`BezierCurve3`], [`BSplineCurve2`],
//!   [`BSplineCurve3`].
//! - Bezier curves (course III.3.3.1): `d + 1` control points `P_0 .. P_d` define a curve of
//!   degree `d`, `p(t) = sum_i P_i B_(i,d)(t)` with the Bernstein polynomials
//!   `B_(i,d)(t) = C(d, i) t^i (1 - t)^(d - i)`, `C(d, i) = d! / (i! (d - i)!)`, on `t in [0, 1]`.
//!   Outside `[0, 1]` the same polynomial is evaluated (extrapolation).
//! - B-splines (course III.3.4.1) use the ORDER `k = degree + 1`, as the course does
//!   ("`N_(i,k)` are polynomials of degree `k - 1`"). `n + 1` control points `P_0 .. P_n` need a
//!   knot vector of `n + k + 1` knots `t_0 <= .. <= t_(n+k)` ("count = control points +
//!   order"). The curve is `p(u) = sum_i P_i N_(i,k)(u)` on the domain `[t_(k-1), t_(n+1)]`,
//!   where the basis is a partition of unity. (In scipy's `BSpline(t, c, k)` notation, `k` is
//!   the degree: scipy's `k` is our `k - 1`, and its base interval `[t[k], t[n]]` with `n =
//!   len(c)` is the same as ours.)
//! - The basis is the Cox-de Boor recursion of the course, with order index:
//!   `N_(i,1)(u) = 1 if t_i <= u < t_(i+1), else 0`;
//!   `N_(i,k)(u) = (u - t_i) / (t_(i+k-1) - t_i) N_(i,k-1)(u)
//!              + (t_(i+k) - u) / (t_(i+k) - t_(i+1)) N_(i+1,k-1)(u)`, a term whose denominator
//!   is zero being zero (`0/0 = 0`). (The extracted course text writes the recursion with the
//!   degree-style index `N_(i,0)`; the order convention above is the one its text states and
//!   the one of Rogers and Adams' "Mathematical Elements for Computer Graphics".)
//! - Intervals are half-open, `[t_j, t_(j+1))`, except the last non-empty interval of the
//!   domain, which is closed at the right end `t_(n+1)`: at `u = t_(n+1)` the curve takes its
//!   limit from the left, so a clamped curve ends exactly at `P_n` (as scipy, geomdl and The
//!   NURBS Book do). At an interior knot of multiplicity `k` (a discontinuity) the curve takes
//!   the value from the right. One case differs from scipy: when `t_n = t_(n+1)` (an unclamped
//!   vector whose last interval inside the domain is empty), scipy evaluates on that empty
//!   interval and returns 0 at `u = t_(n+1)`; we return the left limit. Everywhere else we
//!   agree with scipy 1.17's `BSpline` (cross-checked on 5514 random points, knots, interior
//!   multiplicities and both domain ends included: values and two derivatives within `4e-15`).
//! - Knot vector constructors ([`KnotVector`]): uniform `t_j = j` (`j = 0 .. n + k`, domain
//!   `[k - 1, n + 1]`); open uniform (clamped) `t_j = 0` for `j < k`, `j - k + 1` for
//!   `k <= j <= n`, `n - k + 2` for `j > n` (Rogers and Adams; domain `[0, n - k + 2]`, so a
//!   clamped curve of order `n + 1` on `n + 1` points has domain `[0, 1]` and is the Bezier
//!   curve); non-uniform: any validated vector. [`KnotVector::normalized`] maps a domain
//!   affinely onto `[0, 1]` (geomdl's convention).
//! - Evaluation outside the domain is an error ([`CurveError::ParameterOutOfDomain`]), never an
//!   extrapolation.

mod bernstein;
mod bezier;
mod bspline;
mod knots;

use std::fmt::Debug;
use std::ops::{Add, Mul, Sub};

use glam::{DVec2, DVec3};

pub use bernstein::{bernstein, bernstein_basis, binomial};
pub use bezier::{BezierCurve, BezierCurve2, BezierCurve3};
pub use bspline::{BSplineCurve, BSplineCurve2, BSplineCurve3};
pub use knots::{BasisDerivatives, KnotKind, KnotVector};

/// A point of a curve's control polygon: an element of a real vector space (affine
/// combinations are all a curve needs).
pub trait ControlPoint:
    Copy + Debug + PartialEq + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self>
{
    /// The zero vector (the value of a derivative of order above the degree).
    const ZERO: Self;

    /// Whether every coordinate is finite.
    #[must_use]
    fn all_finite(self) -> bool;
}

impl ControlPoint for f64 {
    const ZERO: Self = 0.0;

    fn all_finite(self) -> bool {
        self.is_finite()
    }
}

impl ControlPoint for DVec2 {
    const ZERO: Self = DVec2::ZERO;

    fn all_finite(self) -> bool {
        self.is_finite()
    }
}

impl ControlPoint for DVec3 {
    const ZERO: Self = DVec3::ZERO;

    fn all_finite(self) -> bool {
        self.is_finite()
    }
}

/// What is wrong with a curve's definition or with a parameter.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CurveError {
    /// A curve needs at least one control point.
    #[error("a curve needs at least one control point")]
    NoControlPoints,
    /// A control point has a NaN or infinite coordinate.
    #[error("control point {index} is not finite")]
    NonFiniteControlPoint {
        /// Index of the control point.
        index: usize,
    },
    /// The B-spline order is not in `1 ..= number of control points`.
    #[error(
        "order {order} is invalid for {control_points} control points: it must be at least 1 and \
         at most the number of control points"
    )]
    InvalidOrder {
        /// The order asked for (degree + 1).
        order: usize,
        /// Number of control points.
        control_points: usize,
    },
    /// The knot vector does not have `control points + order` knots.
    #[error(
        "the knot vector has {found} knots, but {control_points} control points of order {order} \
         need {expected} (control points + order)"
    )]
    KnotCount {
        /// Knots given.
        found: usize,
        /// Knots needed.
        expected: usize,
        /// Number of control points.
        control_points: usize,
        /// The order.
        order: usize,
    },
    /// A knot is NaN or infinite.
    #[error("knot {index} is not finite")]
    NonFiniteKnot {
        /// Index of the knot.
        index: usize,
    },
    /// Knots must be non-decreasing.
    #[error("knots must be non-decreasing, but t[{index}] = {value} > t[{}] = {next}", index + 1)]
    DecreasingKnots {
        /// Index of the first knot of the offending pair.
        index: usize,
        /// Its value.
        value: f64,
        /// The value of the next knot.
        next: f64,
    },
    /// A knot value is repeated more than `order` times.
    #[error("knot value {value} has multiplicity {multiplicity}, more than the order {order}")]
    KnotMultiplicity {
        /// The repeated value.
        value: f64,
        /// How often it occurs.
        multiplicity: usize,
        /// The order (the largest multiplicity allowed).
        order: usize,
    },
    /// The parameter domain `[t_(k-1), t_(n+1)]` has zero length.
    #[error("the parameter domain [t(k-1), t(n+1)] = [{start}, {end}] is empty")]
    EmptyDomain {
        /// `t_(k-1)`.
        start: f64,
        /// `t_(n+1)`.
        end: f64,
    },
    /// A parameter is NaN or outside the curve's domain.
    #[error("parameter {value} is outside the domain [{start}, {end}]")]
    ParameterOutOfDomain {
        /// The parameter given.
        value: f64,
        /// Start of the domain.
        start: f64,
        /// End of the domain.
        end: f64,
    },
    /// Inserting a knot would repeat its value more than `order` times.
    #[error(
        "inserting knot {value} would give it multiplicity {multiplicity}, above the order {order}"
    )]
    InsertionMultiplicity {
        /// The knot value.
        value: f64,
        /// Its multiplicity after insertion.
        multiplicity: usize,
        /// The order.
        order: usize,
    },
}

/// `Err(ParameterOutOfDomain)` unless `start <= value <= end` (NaN is outside).
fn check_in_domain(value: f64, (start, end): (f64, f64)) -> Result<(), CurveError> {
    if value >= start && value <= end {
        Ok(())
    } else {
        Err(CurveError::ParameterOutOfDomain { value, start, end })
    }
}

/// Checks that there is at least one control point and that all are finite.
fn check_control_points<P: ControlPoint>(points: &[P]) -> Result<(), CurveError> {
    if points.is_empty() {
        return Err(CurveError::NoControlPoints);
    }
    match points.iter().position(|p| !p.all_finite()) {
        Some(index) => Err(CurveError::NonFiniteControlPoint { index }),
        None => Ok(()),
    }
}

/// `a + (b - a) * i / n` for `i in 0 ..= n`, exactly `b` at `i = n` (so tessellations reach the
/// end of a domain that is closed there).
#[must_use]
pub(crate) fn lerp_index(a: f64, b: f64, i: usize, n: usize) -> f64 {
    if i >= n {
        b
    } else {
        a + (b - a) * (i as f64 / n as f64)
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    //! Strategies and helpers shared by the curve and surface tests.

    use glam::{DMat3, DVec2, DVec3};
    use proptest::prelude::*;

    /// A parameter in `[0, 1]`, the ends themselves a third of the time.
    pub fn unit_param() -> impl Strategy<Value = f64> {
        prop_oneof![1 => Just(0.0), 1 => Just(1.0), 4 => 0.0..=1.0f64]
    }

    /// A coordinate in a bounded box.
    pub fn coord() -> impl Strategy<Value = f64> {
        -10.0..10.0f64
    }

    /// A 2D point in a box.
    pub fn point2() -> impl Strategy<Value = DVec2> {
        (coord(), coord()).prop_map(|(x, y)| DVec2::new(x, y))
    }

    /// A 3D point in a box.
    pub fn point3() -> impl Strategy<Value = DVec3> {
        (coord(), coord(), coord()).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    /// A random rotation (unit axis from a point on a sphere, angle in [-pi, pi]).
    pub fn rotation() -> impl Strategy<Value = DMat3> {
        (point3(), -std::f64::consts::PI..std::f64::consts::PI).prop_map(|(axis, angle)| {
            let axis = axis.try_normalize().unwrap_or(DVec3::Z);
            DMat3::from_axis_angle(axis, angle)
        })
    }

    /// `count` gaps between consecutive knots, a fifth of them zero (repeated knots); the
    /// multiplicity rule is not enforced here, callers filter invalid vectors out.
    pub fn knot_gaps(count: usize) -> impl Strategy<Value = Vec<f64>> {
        proptest::collection::vec(prop_oneof![1 => Just(0.0), 4 => 0.1..2.0f64], count)
    }

    /// Asserts `|a - b| <= tol * (1 + |b|)` with a message giving both and the difference.
    pub fn assert_close3(a: DVec3, b: DVec3, tol: f64, what: &str) {
        let d = (a - b).length();
        assert!(
            d <= tol * (1.0 + b.length()),
            "{what}: {a} vs {b}, difference {d:e} > {tol:e}"
        );
    }
}
