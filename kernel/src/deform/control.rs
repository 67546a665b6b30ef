//! Control functions (thesis 2.4.1, A.3): the functions `f, g` of Barr's deformations (course
//! V.3.2) and of the thesis' extended non-linear transformations, with their derivatives
//! (needed by the Jacobians).
//!
//! A control function is a [`Shape`] evaluated on a parameter `tau`, and an optional
//! [`Domain`] `[min, max]` (thesis: "defined in an interval which comprises a minimum and a
//! maximum value", e.g. the object's extent along the selection axis):
//!
//! - without a domain, `tau = x`, the raw coordinate, and the shape's formula holds everywhere;
//! - with a domain, `tau = (x - min) / (max - min)`, so `tau` runs over `[0, 1]` across it, and
//!   outside it the function is extended by the domain's [`Extension`]: the thesis' two ways
//!   ("taking the constant values of the extremes or by allowing the function to be valid
//!   outside the extremes") and the linear extension with the end slopes of its hierarchies
//!   (2.4.2 (a)).
//!
//! Shapes: constant, linear `c0 + c1 tau`, polynomial `sum c_i tau^i`, sine
//! `amplitude sin(frequency theta + phase) + shift` with `theta = 2 pi tau` over a domain (the
//! thesis: the sine "is defined between 0 and 2 pi by default", a domain maps linearly onto
//! that) and `theta = x` (radians) without one, and a clamped uniform B-spline of order 2 to 4
//! over control values (the thesis' BSPLINE functions: ordinates are the curve's values, its
//! parameter range is mapped linearly onto the domain).

use std::f64::consts::TAU;

use super::error::{finite, DeformError};

/// How a control function behaves outside its domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Extension {
    /// The value at the nearer end of the domain (thesis 2.4.1: "the constant values of the
    /// extremes"); derivative 0 outside.
    Clamp,
    /// The shape's formula continued beyond the domain (thesis 2.4.1: "valid outside the
    /// extremes"; 2.4.2 (b): the limits are expanded). A B-spline continues its end spans'
    /// polynomials.
    Analytic,
    /// The tangent line at the nearer end: `f(end) + f'(end) (x - end)` (thesis 2.4.2 (a):
    /// "we compute the curve's slope at the extreme points and extend the function linearly").
    Tangent,
}

/// The interval on which a control function is defined and how it extends beyond it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Lower end (maps to `tau = 0`).
    pub min: f64,
    /// Upper end (maps to `tau = 1`); must be greater than `min`.
    pub max: f64,
    /// Behaviour outside `[min, max]`.
    pub extension: Extension,
}

/// A clamped (open) uniform B-spline function of order `k` (degree `k - 1`, `2 <= k <= 4`)
/// over `n >= k` control values `y_0 .. y_{n-1}` (thesis A.3, BSPLINE). Its knots are
/// `t_i = clamp(i - k + 1, 0, n - k + 1)` for `i = 0 .. n + k - 1`, its parameter
/// `u = tau (n - k + 1)` with `tau` in `[0, 1]`, so `f(0) = y_0` and `f(1) = y_{n-1}`; order 2
/// is the polyline through the values at `tau = i / (n - 1)`, and order `k = n` a Bézier
/// function.
#[derive(Clone, Debug, PartialEq)]
pub struct BSpline {
    order: usize,
    values: Vec<f64>,
}

/// Lowest and highest accepted B-spline order.
pub const BSPLINE_ORDERS: std::ops::RangeInclusive<usize> = 2..=4;

impl BSpline {
    /// A B-spline of `order` over `values`.
    ///
    /// # Errors
    /// An order outside 2..=4, fewer values than the order, or a value not finite.
    pub fn new(order: usize, values: Vec<f64>) -> Result<Self, DeformError> {
        if !BSPLINE_ORDERS.contains(&order) {
            return Err(DeformError::InvalidCount {
                what: "B-spline order".into(),
                requirement: "2, 3 or 4".into(),
                value: order,
            });
        }
        if values.len() < order {
            return Err(DeformError::InvalidCount {
                what: "B-spline control values".into(),
                requirement: format!("at least the order {order}"),
                value: values.len(),
            });
        }
        for (i, &v) in values.iter().enumerate() {
            finite(&format!("B-spline value {i}"), v)?;
        }
        Ok(Self { order, values })
    }

    /// The thesis' ordinate range (A.3: "the limit value of the ordinates are defined by the
    /// max values of the bounding box of the curve. If they do not coincide with the user's
    /// ones, there is a linear interpolation"): the B-spline over `values` mapped affinely so
    /// that the curve's range `[lo, hi]` over `tau` in `[0, 1]` (its exact extremes, see
    /// [`BSpline::range`]) becomes `[ordinates[0], ordinates[1]]`. A B-spline is affinely
    /// invariant, so this maps the control values: `y' = o0 + (y - lo) (o1 - o0) / (hi - lo)`.
    /// A flat curve (`hi = lo`) becomes the constant `o0`.
    ///
    /// # Errors
    /// As [`BSpline::new`], or an ordinate not finite.
    pub fn with_ordinates(
        order: usize,
        values: Vec<f64>,
        ordinates: [f64; 2],
    ) -> Result<Self, DeformError> {
        let [o0, o1] = ordinates;
        finite("minimum ordinate", o0)?;
        finite("maximum ordinate", o1)?;
        let raw = Self::new(order, values)?;
        let (lo, hi) = raw.range();
        let values = if hi > lo {
            let scale = (o1 - o0) / (hi - lo);
            raw.values.iter().map(|y| o0 + (y - lo) * scale).collect()
        } else {
            vec![o0; raw.values.len()]
        };
        Self::new(order, values)
    }

    /// The order `k`.
    #[must_use]
    pub fn order(&self) -> usize {
        self.order
    }

    /// The control values.
    #[must_use]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Number of knot spans, `n - k + 1` (the parameter `u` runs over `[0, spans]`).
    #[must_use]
    pub fn spans(&self) -> usize {
        self.values.len() + 1 - self.order
    }

    /// Knot `t_i = clamp(i - k + 1, 0, n - k + 1)`.
    fn knot(&self, i: usize) -> f64 {
        (i.saturating_sub(self.order - 1)).min(self.spans()) as f64
    }

    /// The span index `mu` in `[k - 1, n - 1]` with `t_mu <= u < t_{mu+1}` (the end spans for
    /// `u` outside `[0, spans]`).
    fn span(&self, u: f64) -> usize {
        // `as` saturates (NaN gives 0), so this cannot overflow.
        let whole = u.floor().clamp(0.0, self.spans() as f64 - 1.0) as usize;
        whole + self.order - 1
    }

    /// Value and derivative `d/du` of the polynomial of span `mu` at `u` (The NURBS Book,
    /// A2.2 for the basis; the derivative from the order `k - 1` basis:
    /// `C'(u) = sum p (y_{i+1} - y_i) / (t_{i+p+1} - t_{i+1}) N_{i+1,p-1}(u)`, `p = k - 1`).
    fn span_eval(&self, mu: usize, u: f64) -> (f64, f64) {
        let p = self.order - 1;
        let mut basis = [0.0; 4];
        let mut lower = [0.0; 4];
        let mut left = [0.0; 4];
        let mut right = [0.0; 4];
        basis[0] = 1.0;
        for j in 1..=p {
            if j == p {
                lower = basis;
            }
            left[j] = u - self.knot(mu + 1 - j);
            right[j] = self.knot(mu + j) - u;
            let mut saved = 0.0;
            for r in 0..j {
                let temp = basis[r] / (right[r + 1] + left[j - r]);
                basis[r] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            basis[j] = saved;
        }
        let y = &self.values[mu - p..=mu];
        let value = (0..=p).map(|r| basis[r] * y[r]).sum();
        let slope = (0..p)
            .map(|r| {
                lower[r] * (p as f64) * (y[r + 1] - y[r])
                    / (self.knot(mu + r + 1) - self.knot(mu + r + 1 - p))
            })
            .sum();
        (value, slope)
    }

    /// Value and derivative `d/dtau` at `tau` (`u = tau (n - k + 1)`); outside `[0, 1]` the end
    /// spans' polynomials continue.
    #[must_use]
    pub fn eval(&self, tau: f64) -> (f64, f64) {
        let spans = self.spans() as f64;
        let u = tau * spans;
        let (value, slope) = self.span_eval(self.span(u), u);
        (value, slope * spans)
    }

    /// The exact range `(min, max)` of the curve over `tau` in `[0, 1]`: per span, the ends and
    /// the roots of the derivative (a polynomial of degree at most 2, fitted exactly from three
    /// samples).
    #[must_use]
    pub fn range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for mu in self.order - 1..self.values.len() {
            let (u0, u1) = (self.knot(mu), self.knot(mu + 1));
            let at = |w: f64| self.span_eval(mu, u0 + w * (u1 - u0));
            let (d0, dm, d1) = (at(0.0).1, at(0.5).1, at(1.0).1);
            // d(w) = a w^2 + b w + c through (0, d0), (1/2, dm), (1, d1).
            let (a, b, c) = (
                2.0 * d0 - 4.0 * dm + 2.0 * d1,
                -3.0 * d0 + 4.0 * dm - d1,
                d0,
            );
            let mut candidates = vec![0.0, 1.0];
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                let q = -0.5 * (b + disc.sqrt().copysign(b));
                candidates.extend(
                    [q / a, c / q]
                        .into_iter()
                        .filter(|w| w.is_finite() && *w > 0.0 && *w < 1.0),
                );
            }
            for w in candidates {
                let v = at(w).0;
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (lo, hi)
    }
}

/// The formula of a control function, in the parameter `tau` (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// `c` (a constant transformation, thesis 2.4.1).
    Constant(f64),
    /// `intercept + slope tau`.
    Linear {
        /// Value at `tau = 0`.
        intercept: f64,
        /// Change per unit of `tau`.
        slope: f64,
    },
    /// `c_0 + c_1 tau + c_2 tau^2 + ...` (Horner); no coefficients is the zero function.
    Polynomial(Vec<f64>),
    /// `amplitude sin(frequency theta + phase) + shift`, `theta = 2 pi tau` over a domain and
    /// `theta = x` without one (thesis A.3, SENO; the phase in radians).
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency (cycles over the domain, or radians per unit without a domain).
        frequency: f64,
        /// Phase in radians.
        phase: f64,
        /// Constant added.
        shift: f64,
    },
    /// A clamped uniform B-spline over `tau` in `[0, 1]`.
    BSpline(BSpline),
}

impl Shape {
    /// Value and derivative `d/dtau`; `theta_per_tau` is `2 pi` over a domain, else 1.
    fn eval(&self, tau: f64, theta_per_tau: f64) -> (f64, f64) {
        match self {
            Self::Constant(c) => (*c, 0.0),
            Self::Linear { intercept, slope } => (intercept + slope * tau, *slope),
            Self::Polynomial(c) => c
                .iter()
                .rev()
                .fold((0.0, 0.0), |(v, d), &ci| (v * tau + ci, d * tau + v)),
            Self::Sine {
                amplitude,
                frequency,
                phase,
                shift,
            } => {
                let arg = frequency * (theta_per_tau * tau) + phase;
                (
                    amplitude * arg.sin() + shift,
                    amplitude * frequency * theta_per_tau * arg.cos(),
                )
            }
            Self::BSpline(b) => b.eval(tau),
        }
    }

    /// Checks that every number is finite.
    fn validate(&self, what: &str) -> Result<(), DeformError> {
        let check = |name: &str, v: f64| finite(&format!("{what}: {name}"), v).map(|_| ());
        match self {
            Self::Constant(c) => check("constant", *c),
            Self::Linear { intercept, slope } => {
                check("intercept", *intercept).and(check("slope", *slope))
            }
            Self::Polynomial(c) => c.iter().try_for_each(|&v| check("coefficient", v)),
            Self::Sine {
                amplitude,
                frequency,
                phase,
                shift,
            } => [*amplitude, *frequency, *phase, *shift]
                .iter()
                .try_for_each(|&v| check("sine parameter", v)),
            // Validated by its constructor.
            Self::BSpline(_) => Ok(()),
        }
    }
}

/// A control function: a [`Shape`] and an optional [`Domain`] (thesis A.3: a function with
/// abscissa and ordinate ranges; here the ordinate range is part of the B-spline shape,
/// [`BSpline::with_ordinates`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ControlFunction {
    /// The formula in `tau`.
    pub shape: Shape,
    /// Where `tau` runs over `[0, 1]`, and the behaviour outside; `None`: `tau = x` everywhere.
    pub domain: Option<Domain>,
}

impl ControlFunction {
    /// `shape` with `tau = x` (no domain).
    #[must_use]
    pub fn new(shape: Shape) -> Self {
        Self {
            shape,
            domain: None,
        }
    }

    /// The constant `c`.
    #[must_use]
    pub fn constant(c: f64) -> Self {
        Self::new(Shape::Constant(c))
    }

    /// `intercept + slope x` (no domain).
    #[must_use]
    pub fn linear(intercept: f64, slope: f64) -> Self {
        Self::new(Shape::Linear { intercept, slope })
    }

    /// This function on the domain `[min, max]` with `extension` outside.
    #[must_use]
    pub fn on(self, min: f64, max: f64, extension: Extension) -> Self {
        Self {
            domain: Some(Domain {
                min,
                max,
                extension,
            }),
            ..self
        }
    }

    /// This function with its domain's extension replaced (no change without a domain), as a
    /// child object of a hierarchy extends its parent's functions (thesis 2.4.2).
    #[must_use]
    pub fn extended(&self, extension: Extension) -> Self {
        Self {
            shape: self.shape.clone(),
            domain: self.domain.map(|d| Domain { extension, ..d }),
        }
    }

    /// Value and derivative `(f(x), f'(x))`.
    #[must_use]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let Some(d) = self.domain else {
            return self.shape.eval(x, 1.0);
        };
        let width = d.max - d.min;
        let tau = (x - d.min) / width;
        let shape = |t: f64| self.shape.eval(t, TAU);
        let (value, slope) = match d.extension {
            Extension::Analytic => shape(tau),
            Extension::Clamp if tau < 0.0 => (shape(0.0).0, 0.0),
            Extension::Clamp if tau > 1.0 => (shape(1.0).0, 0.0),
            Extension::Tangent if tau < 0.0 => {
                let (v0, d0) = shape(0.0);
                (v0 + d0 * tau, d0)
            }
            Extension::Tangent if tau > 1.0 => {
                let (v1, d1) = shape(1.0);
                (v1 + d1 * (tau - 1.0), d1)
            }
            Extension::Clamp | Extension::Tangent => shape(tau),
        };
        (value, slope / width)
    }

    /// The value `f(x)`.
    #[must_use]
    pub fn value(&self, x: f64) -> f64 {
        self.eval(x).0
    }

    /// Checks that every number is finite and a domain has `min < max`.
    ///
    /// # Errors
    /// The first bad number, named with `what`.
    pub fn validate(&self, what: &str) -> Result<(), DeformError> {
        self.shape.validate(what)?;
        if let Some(d) = self.domain {
            finite(&format!("{what}: domain minimum"), d.min)?;
            finite(&format!("{what}: domain maximum"), d.max)?;
            if !(d.max - d.min > 0.0 && (d.max - d.min).is_finite()) {
                return Err(DeformError::InvalidParameter {
                    what: format!("{what}: domain width"),
                    requirement: "positive and finite (max > min)",
                    value: d.max - d.min,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deform::testutil::central_difference_1d;
    use proptest::prelude::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    fn shape() -> impl Strategy<Value = Shape> {
        let v = || -3.0..3.0_f64;
        prop_oneof![
            v().prop_map(Shape::Constant),
            (v(), v()).prop_map(|(intercept, slope)| Shape::Linear { intercept, slope }),
            prop::collection::vec(v(), 0..6).prop_map(Shape::Polynomial),
            (v(), 0.1..3.0_f64, v(), v()).prop_map(|(amplitude, frequency, phase, shift)| {
                Shape::Sine {
                    amplitude,
                    frequency,
                    phase,
                    shift,
                }
            }),
            (2..=4_usize, prop::collection::vec(v(), 4..10))
                .prop_map(|(k, values)| Shape::BSpline(BSpline::new(k, values).expect("valid"))),
        ]
    }

    fn extension() -> impl Strategy<Value = Extension> {
        prop_oneof![
            Just(Extension::Clamp),
            Just(Extension::Analytic),
            Just(Extension::Tangent)
        ]
    }

    proptest! {
        #![proptest_config(crate::deform::testutil::config(256))]

        #[test]
        fn control_function_derivative_matches_central_difference(
            s in shape(), lo in -2.0..0.0_f64, width in 0.5..3.0_f64, ext in extension(), x in -4.0..4.0_f64, domained: bool,
        ) {
            let f = if domained { ControlFunction::new(s).on(lo, lo + width, ext) } else { ControlFunction::new(s) };
            // Stay off the kinks: knots and domain ends.
            let near_kink = f.domain.is_some_and(|d| (x - d.min).abs() < 1e-3 || (x - d.max).abs() < 1e-3)
                || matches!(&f.shape, Shape::BSpline(b) if {
                    let tau = f.domain.map_or(x, |d| (x - d.min) / (d.max - d.min));
                    let u = tau * b.spans() as f64;
                    (u - u.round()).abs() < 1e-3 * b.spans() as f64 / width.min(1.0)
                });
            prop_assume!(!near_kink);
            let (_, slope) = f.eval(x);
            let fd = central_difference_1d(|t| f.value(t), x, 1e-6);
            prop_assert!(close(slope, fd, 1e-5), "f'({x}) = {slope}, central difference {fd}");
        }

        #[test]
        fn control_functions_hit_their_values_at_knots(values in prop::collection::vec(-5.0..5.0_f64, 9..14), lo in -3.0..3.0_f64, width in 0.1..4.0_f64) {
            let n = values.len();
            let at_tau = |f: &ControlFunction, tau: f64| f.value(lo + tau * width);
            // Order 2 is the polyline through the values at its knots.
            let polyline = ControlFunction::new(Shape::BSpline(BSpline::new(2, values.clone()).expect("valid"))).on(lo, lo + width, Extension::Clamp);
            for (i, &y) in values.iter().enumerate() {
                prop_assert!(close(at_tau(&polyline, i as f64 / (n - 1) as f64), y, 1e-12), "knot {i}");
            }
            // Clamped cubic: end values; an interior knot away from the ends blends (1, 4, 1) / 6.
            let cubic = ControlFunction::new(Shape::BSpline(BSpline::new(4, values.clone()).expect("valid"))).on(lo, lo + width, Extension::Clamp);
            prop_assert!(close(at_tau(&cubic, 0.0), values[0], 1e-12));
            prop_assert!(close(at_tau(&cubic, 1.0), values[n - 1], 1e-12));
            let spans = (n - 3) as f64;
            // At knot u = 3 = t_6 the non-zero basis functions N_3, N_4, N_5 have uniform knots
            // when n >= 9 (t_9 = 6): value (y3 + 4 y4 + y5) / 6.
            let blend = (values[3] + 4.0 * values[4] + values[5]) / 6.0;
            prop_assert!(close(at_tau(&cubic, 3.0 / spans), blend, 1e-12), "{} vs {blend}", at_tau(&cubic, 3.0 / spans));
            // Linear, sine and polynomial at their stated points.
            let (a, b) = (values[0], values[1]);
            let linear = ControlFunction::new(Shape::Linear { intercept: a, slope: b }).on(lo, lo + width, Extension::Clamp);
            prop_assert!(close(at_tau(&linear, 0.0), a, 1e-12) && close(at_tau(&linear, 1.0), a + b, 1e-12));
            let sine = ControlFunction::new(Shape::Sine { amplitude: a, frequency: 2.0, phase: 0.0, shift: b }).on(lo, lo + width, Extension::Clamp);
            // theta = 2 pi tau, peak where 2 theta = pi / 2, i.e. tau = 1/8; zero at tau = 1/4.
            prop_assert!(close(at_tau(&sine, 0.125), a + b, 1e-12) && close(at_tau(&sine, 0.25), b, 1e-12));
            let poly = ControlFunction::new(Shape::Polynomial(values.clone()));
            prop_assert!(close(poly.value(0.0), values[0], 1e-12));
            prop_assert!(close(poly.value(1.0), values.iter().sum(), 1e-12));
            prop_assert!(close(poly.eval(0.0).1, values[1], 1e-12));
        }

        #[test]
        fn extensions_clamp_continue_or_follow_the_tangent(s in shape(), lo in -2.0..0.0_f64, width in 0.5..3.0_f64, beyond in 0.01..2.0_f64) {
            let base = ControlFunction::new(s).on(lo, lo + width, Extension::Clamp);
            let hi = lo + width;
            let (v1, d1) = base.extended(Extension::Analytic).eval(hi);
            let x = hi + beyond;
            prop_assert_eq!(base.eval(x), (base.value(hi), 0.0));
            let tangent = base.extended(Extension::Tangent).eval(x);
            prop_assert!(close(tangent.0, v1 + d1 * beyond, 1e-12) && close(tangent.1, d1, 1e-12));
            let left = base.extended(Extension::Tangent).eval(lo - beyond);
            let (v0, d0) = base.extended(Extension::Analytic).eval(lo);
            prop_assert!(close(left.0, v0 - d0 * beyond, 1e-12));
            // Inside, all three agree.
            let inside = lo + 0.37 * width;
            prop_assert_eq!(base.eval(inside), base.extended(Extension::Analytic).eval(inside));
        }

        #[test]
        fn ordinate_range_maps_the_curve_extremes(values in prop::collection::vec(-5.0..5.0_f64, 3..9), k in 2..=4_usize, o0 in -3.0..3.0_f64, o1 in -3.0..3.0_f64) {
            prop_assume!(values.len() >= k);
            let b = BSpline::with_ordinates(k, values.clone(), [o0, o1]).expect("valid");
            let raw = BSpline::new(k, values).expect("valid");
            let (lo, hi) = b.range();
            let (rlo, rhi) = raw.range();
            if rhi - rlo > 1e-9 {
                prop_assert!(close(lo, o0.min(o1), 1e-9) && close(hi, o0.max(o1), 1e-9), "range ({lo}, {hi}) for [{o0}, {o1}]");
            }
            // The exact range bounds dense samples (and the knots) and is attained.
            let knots = (0..=raw.spans()).map(|j| j as f64 / raw.spans() as f64);
            let samples: Vec<f64> = (0..=2000).map(|i| f64::from(i) / 2000.0).chain(knots).map(|t| raw.eval(t).0).collect();
            let (slo, shi) = samples.iter().fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
            prop_assert!(rlo <= slo + 1e-12 && rhi >= shi - 1e-12 && slo - rlo < 1e-4 && rhi - shi < 1e-4);
        }
    }

    #[test]
    fn thesis_scaling_bump_maps_to_one_and_the_clock_value() {
        // Thesis A.4.1, local function 1: BSPLINE order 3 over (0, 0.5, 1) x (0, 1, 0), ordinates
        // 1 .. FUN_2: the scale is 1 at both ends of the object and FUN_2 in the middle.
        let f2 = 0.6;
        let b = BSpline::with_ordinates(3, vec![0.0, 1.0, 0.0], [1.0, f2]).expect("valid");
        let f = ControlFunction::new(Shape::BSpline(b)).on(0.0, 100.0, Extension::Clamp);
        assert!(close(f.value(0.0), 1.0, 1e-12) && close(f.value(100.0), 1.0, 1e-12));
        assert!(close(f.value(50.0), f2, 1e-12), "{}", f.value(50.0));
    }

    #[test]
    fn bad_functions_are_rejected() {
        assert!(BSpline::new(1, vec![1.0, 2.0]).is_err() && BSpline::new(5, vec![0.0; 8]).is_err());
        assert!(
            BSpline::new(4, vec![0.0; 3]).is_err() && BSpline::new(2, vec![0.0, f64::NAN]).is_err()
        );
        assert!(BSpline::with_ordinates(2, vec![0.0, 1.0], [0.0, f64::INFINITY]).is_err());
        assert!(ControlFunction::constant(f64::NAN).validate("f").is_err());
        assert!(ControlFunction::constant(1.0)
            .on(1.0, 1.0, Extension::Clamp)
            .validate("f")
            .is_err());
        assert!(ControlFunction::constant(1.0)
            .on(2.0, 1.0, Extension::Clamp)
            .validate("f")
            .is_err());
        assert!(ControlFunction::constant(1.0)
            .on(0.0, f64::NAN, Extension::Clamp)
            .validate("f")
            .is_err());
        assert!(ControlFunction::linear(0.0, 1.0)
            .on(-1.0, 1.0, Extension::Tangent)
            .validate("f")
            .is_ok());
        // Evaluation never panics, whatever the input.
        let b = ControlFunction::new(Shape::BSpline(
            BSpline::new(4, vec![1.0, 2.0, 0.0, 3.0]).expect("valid"),
        ));
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e300, 1e300] {
            let _ = b.eval(x);
        }
        assert_eq!(
            ControlFunction::new(Shape::Polynomial(vec![])).eval(3.0),
            (0.0, 0.0)
        );
    }
}
