//! Knot vectors and the Cox-de Boor B-spline basis (course III.3.4.1). Conventions: see the
//! module documentation of [`crate::curve`].

use super::CurveError;

/// A validated knot vector `t_0 <= t_1 <= .. <= t_(n+k)` for `n + 1` control points and order
/// `k` (degree `k - 1`), with the parameter domain `[t_(k-1), t_(n+1)]` (course III.3.4.1).
#[derive(Clone, Debug, PartialEq)]
pub struct KnotVector {
    knots: Vec<f64>,
    order: usize,
    /// The last non-empty interval `[t_j, t_(j+1))` with `j <= n`: the one closed at the right
    /// end of the domain.
    last_span: usize,
}

/// Values and derivatives of the `k` basis functions that can be non-zero at a parameter
/// (The NURBS Book, algorithm A2.3): [`BasisDerivatives::row`]`(r)[j]` is
/// `d^r N_(first + j, k) / du^r`.
#[derive(Clone, Debug, PartialEq)]
pub struct BasisDerivatives {
    /// Index of the first function, `span - (k - 1)`.
    pub first: usize,
    order: usize,
    values: Vec<f64>,
}

impl BasisDerivatives {
    /// The `r`-th derivatives of `N_(first, k) .. N_(first + k - 1, k)` (`r = 0`: the values);
    /// empty for `r` above the number of derivatives asked for.
    #[must_use]
    pub fn row(&self, r: usize) -> &[f64] {
        self.values
            .get(r * self.order..(r + 1) * self.order)
            .unwrap_or(&[])
    }

    /// Number of rows (derivatives asked for + 1).
    #[must_use]
    pub fn rows(&self) -> usize {
        self.values.len() / self.order
    }
}

/// How a knot vector is chosen (the thesis' `TIPO_CURVA_EJE_*`).
#[derive(Clone, Debug, PartialEq)]
pub enum KnotKind {
    /// [`KnotVector::uniform`], `t_j = j` (the thesis' `UNIFORME`).
    Uniform,
    /// [`KnotVector::open_uniform`], clamped (the thesis' `NO_UNIFORME`, as we read it).
    OpenUniform,
    /// These knots, validated by [`KnotVector::new`].
    Explicit(Vec<f64>),
}

/// `num / den`, zero when `den` is zero: the course's convention `0/0 = 0` (the basis function
/// multiplied by such a term is zero on the whole of `u`).
fn ratio(num: f64, den: f64) -> f64 {
    if den == 0.0 {
        0.0
    } else {
        num / den
    }
}

/// Requires at least one control point and `1 <= order <= control_points`, before any knot
/// is generated (so a huge order is refused, not allocated: issue 11 item 4).
fn check_order(order: usize, control_points: usize) -> Result<(), CurveError> {
    if control_points == 0 {
        return Err(CurveError::NoControlPoints);
    }
    if order == 0 || order > control_points {
        return Err(CurveError::InvalidOrder {
            order,
            control_points,
        });
    }
    Ok(())
}

impl KnotVector {
    /// A non-uniform knot vector, validated: `knots.len()` must be `control_points + order`,
    /// every knot finite, the sequence non-decreasing, no value repeated more than `order`
    /// times, and the domain `[t_(k-1), t_(n+1)]` not empty.
    ///
    /// # Errors
    /// [`CurveError::NoControlPoints`], [`CurveError::InvalidOrder`] (`order` must be in
    /// `1 ..= control_points`), [`CurveError::KnotCount`], [`CurveError::NonFiniteKnot`],
    /// [`CurveError::DecreasingKnots`], [`CurveError::KnotMultiplicity`],
    /// [`CurveError::EmptyDomain`].
    pub fn new(knots: Vec<f64>, order: usize, control_points: usize) -> Result<Self, CurveError> {
        Self::build(knots, order, control_points, true)
    }

    /// The uniform (periodic) knot vector `t_j = j`, `j = 0 ..= n + k` (course III.3.4;
    /// "UNIFORME" in the thesis' files); the domain is `[k - 1, n + 1]`. The curve does not
    /// pass through its end control points (unless repeated).
    ///
    /// # Errors
    /// [`CurveError::NoControlPoints`], [`CurveError::InvalidOrder`].
    pub fn uniform(order: usize, control_points: usize) -> Result<Self, CurveError> {
        check_order(order, control_points)?;
        Self::new(
            (0..control_points + order).map(|j| j as f64).collect(),
            order,
            control_points,
        )
    }

    /// The open uniform (clamped) knot vector of Rogers and Adams: `t_j = 0` for `j < k`,
    /// `t_j = j - k + 1` for `k <= j <= n`, `t_j = n - k + 2` for `j > n`; the domain is
    /// `[0, n - k + 2]` and the curve interpolates `P_0` and `P_n` (the thesis' "NO_UNIFORME"
    /// curves are read as these; see the surface module). Order `k = n + 1` gives
    /// `[0, .., 0, 1, .., 1]`: the Bezier curve.
    ///
    /// # Errors
    /// [`CurveError::NoControlPoints`], [`CurveError::InvalidOrder`].
    pub fn open_uniform(order: usize, control_points: usize) -> Result<Self, CurveError> {
        check_order(order, control_points)?;
        let n = control_points.saturating_sub(1);
        let knots = (0..control_points + order)
            .map(|j| {
                if j < order {
                    0.0
                } else if j <= n {
                    (j + 1 - order) as f64
                } else {
                    (n + 2 - order) as f64
                }
            })
            .collect();
        Self::new(knots, order, control_points)
    }

    /// The knot vector of `kind` for `control_points` points of `order`.
    ///
    /// # Errors
    /// Those of [`KnotVector::uniform`], [`KnotVector::open_uniform`], [`KnotVector::new`].
    pub fn from_kind(
        kind: &KnotKind,
        order: usize,
        control_points: usize,
    ) -> Result<Self, CurveError> {
        match kind {
            KnotKind::Uniform => Self::uniform(order, control_points),
            KnotKind::OpenUniform => Self::open_uniform(order, control_points),
            KnotKind::Explicit(knots) => Self::new(knots.clone(), order, control_points),
        }
    }

    fn build(
        knots: Vec<f64>,
        order: usize,
        control_points: usize,
        check_multiplicity: bool,
    ) -> Result<Self, CurveError> {
        check_order(order, control_points)?;
        // No overflow: order <= control_points, and a slice holds fewer than usize::MAX / 2.
        let expected = control_points + order;
        if knots.len() != expected {
            return Err(CurveError::KnotCount {
                found: knots.len(),
                expected,
                control_points,
                order,
            });
        }
        if let Some(index) = knots.iter().position(|t| !t.is_finite()) {
            return Err(CurveError::NonFiniteKnot { index });
        }
        if let Some(index) = knots.windows(2).position(|w| w[0] > w[1]) {
            return Err(CurveError::DecreasingKnots {
                index,
                value: knots[index],
                next: knots[index + 1],
            });
        }
        if check_multiplicity {
            for run in knots.chunk_by(|a, b| a == b) {
                if run.len() > order {
                    return Err(CurveError::KnotMultiplicity {
                        value: run[0],
                        multiplicity: run.len(),
                        order,
                    });
                }
            }
        }
        let n = control_points - 1;
        let (start, end) = (knots[order - 1], knots[n + 1]);
        if start >= end {
            return Err(CurveError::EmptyDomain { start, end });
        }
        // Exists: t_(k-1) < t_(n+1), so some j in k-1 ..= n has t_j < t_(j+1).
        let last_span = (order - 1..=n)
            .rev()
            .find(|&j| knots[j] < knots[j + 1])
            .unwrap_or(n);
        Ok(Self {
            knots,
            order,
            last_span,
        })
    }

    /// The knot vector of the derivative curve: `t_1 .. t_(n+k-1)` with order `k - 1`
    /// (requires `k >= 2`). An interior knot of multiplicity `k` keeps multiplicity `k`, one
    /// more than the new order, which is why the multiplicity rule is not applied here.
    pub(crate) fn derivative(&self) -> Self {
        let knots = self.knots[1..self.knots.len() - 1].to_vec();
        let order = self.order - 1;
        let control_points = self.control_point_count() - 1;
        // The domain and ordering are inherited, so only the count could fail, and it cannot.
        Self::build(knots, order, control_points, false).unwrap_or_else(|_| self.clone())
    }

    /// The knot vector with `u` inserted after the knots `<= u` (one more control point).
    pub(crate) fn inserted(&self, u: f64) -> Result<Self, CurveError> {
        let at = self.knots.partition_point(|&t| t <= u);
        let mut knots = self.knots.clone();
        knots.insert(at, u);
        Self::build(knots, self.order, self.control_point_count() + 1, false)
    }

    /// Maps the knots affinely, `t' = (t - a) / (b - a)`, so that the domain `[a, b]` becomes
    /// exactly `[0, 1]` (geomdl's normalised knot vectors). The curve is unchanged as a point
    /// set: `p'(u') = p(a + (b - a) u')`.
    #[must_use]
    pub fn normalized(&self) -> Self {
        let (a, b) = self.domain();
        let knots = self.knots.iter().map(|&t| (t - a) / (b - a)).collect();
        Self {
            knots,
            order: self.order,
            last_span: self.last_span,
        }
    }

    /// The knots `t_0 .. t_(n+k)`.
    #[must_use]
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The order `k` (degree + 1).
    #[must_use]
    pub fn order(&self) -> usize {
        self.order
    }

    /// The degree `k - 1`.
    #[must_use]
    pub fn degree(&self) -> usize {
        self.order - 1
    }

    /// The number of control points `n + 1 = knots - order`.
    #[must_use]
    pub fn control_point_count(&self) -> usize {
        self.knots.len() - self.order
    }

    /// The parameter domain `[t_(k-1), t_(n+1)]`, on which the basis is a partition of unity.
    #[must_use]
    pub fn domain(&self) -> (f64, f64) {
        (
            self.knots[self.order - 1],
            self.knots[self.control_point_count()],
        )
    }

    /// How many knots equal `u`.
    #[must_use]
    pub fn multiplicity(&self, u: f64) -> usize {
        self.knots.iter().filter(|&&t| t == u).count()
    }

    /// The span of `u`: the index `j` in `k - 1 ..= n` with `t_j <= u < t_(j+1)`, or, at the right
    /// end `u = t_(n+1)`, the last non-empty interval (closed there). `None` outside the domain
    /// or for NaN. On the span, the functions `N_(j-k+1,k) .. N_(j,k)` are the non-zero ones.
    #[must_use]
    pub fn span(&self, u: f64) -> Option<usize> {
        let (a, b) = self.domain();
        if !(u >= a && u <= b) {
            return None;
        }
        if u == b {
            return Some(self.last_span);
        }
        let k = self.order;
        let n = self.control_point_count() - 1;
        // Largest j in k-1 ..= n with t_j <= u; it exists because t_(k-1) = a <= u.
        let count = self.knots[k - 1..=n].partition_point(|&t| t <= u);
        Some(k - 1 + count - 1)
    }

    /// The order-1 function `N_(j,1)(u)`: 1 on `[t_j, t_(j+1))`, except at the right end of the
    /// domain, where only the last non-empty interval (closed there) counts.
    fn box_basis(&self, j: usize, u: f64) -> f64 {
        let inside = if u == self.domain().1 {
            j == self.last_span
        } else {
            self.knots[j] <= u && u < self.knots[j + 1]
        };
        f64::from(u8::from(inside))
    }

    /// `N_(i,k)(u)` for the vector's order `k`, by the course's Cox-de Boor recursion (see
    /// [`KnotVector::basis_of_order`]). Zero for `i > n`.
    #[must_use]
    pub fn basis(&self, i: usize, u: f64) -> f64 {
        self.basis_of_order(i, self.order, u)
    }

    /// `N_(i,k)(u)` by the Cox-de Boor recursion of course III.3.4.1 with order index `k`
    /// (degree `k - 1`):
    /// `N_(i,1)(u) = 1 if t_i <= u < t_(i+1) else 0` (closed at the right end of the domain,
    /// see [`KnotVector::span`]),
    /// `N_(i,k)(u) = (u - t_i) / (t_(i+k-1) - t_i) N_(i,k-1)(u) + (t_(i+k) - u) / (t_(i+k) -
    /// t_(i+1)) N_(i+1,k-1)(u)` with `0/0 = 0`. Defined for every real `u` (zero outside
    /// `[t_i, t_(i+k)]`); zero when `k == 0` or when `t_(i+k)` does not exist. Computed bottom-up
    /// in `O(k^2)`.
    #[must_use]
    pub fn basis_of_order(&self, i: usize, k: usize, u: f64) -> f64 {
        if k == 0 || i + k >= self.knots.len() || u.is_nan() {
            return 0.0;
        }
        let t = &self.knots;
        // n[j] holds N_(i+j, order) for the current order, j = 0 .. k - order + 1.
        let mut n: Vec<f64> = (0..k).map(|j| self.box_basis(i + j, u)).collect();
        for order in 2..=k {
            for j in 0..=k - order {
                let a = i + j;
                let left = ratio(u - t[a], t[a + order - 1] - t[a]) * n[j];
                let right = ratio(t[a + order] - u, t[a + order] - t[a + 1]) * n[j + 1];
                n[j] = left + right;
            }
        }
        n[0]
    }

    /// The `k` basis functions that may be non-zero at `u` and their derivatives up to order
    /// `derivatives` (The NURBS Book, algorithm A2.3: the triangular table of
    /// Cox-de Boor, then `N^(r)_(i,k) = (k-1) (N^(r-1)_(i,k-1) / (t_(i+k-1) - t_i) -
    /// N^(r-1)_(i+1,k-1) / (t_(i+k) - t_(i+1)))`). Derivatives above the degree are zero. `None`
    /// outside the domain. Same values as [`KnotVector::basis`], faster.
    #[must_use]
    pub fn nonzero_basis(&self, u: f64, derivatives: usize) -> Option<BasisDerivatives> {
        let span = self.span(u)?;
        let p = self.degree();
        let w = p + 1;
        let t = &self.knots;
        // ndu[j w + r]: upper triangle basis values, lower triangle knot differences; then the
        // left and right differences, then the two rows of coefficients `a`.
        let mut scratch = vec![0.0; w * w + 4 * w];
        let (ndu, rest) = scratch.split_at_mut(w * w);
        let (left, rest) = rest.split_at_mut(w);
        let (right, a) = rest.split_at_mut(w);
        ndu[0] = 1.0;
        for j in 1..=p {
            left[j] = u - t[span + 1 - j];
            right[j] = t[span + j] - u;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j * w + r] = right[r + 1] + left[j - r];
                let temp = ndu[r * w + j - 1] / ndu[j * w + r];
                ndu[r * w + j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j * w + j] = saved;
        }
        let mut values = vec![0.0; w * (derivatives + 1)];
        for (j, v) in values[..w].iter_mut().enumerate() {
            *v = ndu[j * w + p];
        }
        let top = derivatives.min(p);
        for r in 0..=p {
            // Rows s1 and s2 of `a` start at offsets 0 and w.
            let (mut s1, mut s2) = (0, w);
            a[0] = 1.0;
            for k in 1..=top {
                let mut d = 0.0;
                let rk = r as isize - k as isize;
                let pk = p - k;
                if rk >= 0 {
                    let rk = rk as usize;
                    a[s2] = a[s1] / ndu[(pk + 1) * w + rk];
                    d = a[s2] * ndu[rk * w + pk];
                }
                let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2 = if r <= pk + 1 { k - 1 } else { p - r };
                for j in j1..=j2 {
                    let idx = (rk + j as isize) as usize;
                    a[s2 + j] = (a[s1 + j] - a[s1 + j - 1]) / ndu[(pk + 1) * w + idx];
                    d += a[s2 + j] * ndu[idx * w + pk];
                }
                if r <= pk {
                    a[s2 + k] = -a[s1 + k - 1] / ndu[(pk + 1) * w + r];
                    d += a[s2 + k] * ndu[r * w + pk];
                }
                values[k * w + r] = d;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        let mut factor = p as f64;
        for k in 1..=top {
            for v in &mut values[k * w..(k + 1) * w] {
                *v *= factor;
            }
            factor *= (p - k) as f64;
        }
        Some(BasisDerivatives {
            first: span - p,
            order: w,
            values,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::test_support::{knot_gaps, unit_param};
    use proptest::prelude::*;

    /// A valid knot vector for `control_points` points of `order`, from random gaps.
    pub(crate) fn knot_vector() -> impl Strategy<Value = KnotVector> {
        (1usize..6, 0usize..6).prop_flat_map(|(order, extra)| {
            let control_points = order + extra;
            (knot_gaps(control_points + order), -5.0..5.0f64).prop_filter_map(
                "invalid knots",
                move |(gaps, start)| {
                    let knots = gaps
                        .iter()
                        .scan(start, |t, g| {
                            *t += g;
                            Some(*t)
                        })
                        .collect();
                    KnotVector::new(knots, order, control_points).ok()
                },
            )
        })
    }

    #[test]
    fn constructors_match_the_conventions() {
        let u = KnotVector::uniform(3, 5).unwrap();
        assert_eq!(u.knots(), &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(u.domain(), (2.0, 5.0));
        let o = KnotVector::open_uniform(3, 5).unwrap();
        assert_eq!(o.knots(), &[0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0]);
        assert_eq!(o.domain(), (0.0, 3.0));
        let b = KnotVector::open_uniform(4, 4).unwrap();
        assert_eq!(b.knots(), &[0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
        let n = o.normalized();
        assert_eq!(
            n.knots(),
            &[0.0, 0.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0, 1.0, 1.0]
        );
        assert_eq!(n.domain(), (0.0, 1.0));
    }

    #[test]
    fn validation_errors_are_specific() {
        use CurveError::*;
        assert_eq!(
            KnotVector::uniform(0, 3),
            Err(InvalidOrder {
                order: 0,
                control_points: 3
            })
        );
        assert_eq!(
            KnotVector::uniform(4, 3),
            Err(InvalidOrder {
                order: 4,
                control_points: 3
            })
        );
        assert_eq!(
            KnotVector::new(vec![0.0; 5], 2, 4),
            Err(KnotCount {
                found: 5,
                expected: 6,
                control_points: 4,
                order: 2
            })
        );
        assert_eq!(
            KnotVector::new(vec![0.0, 1.0, f64::NAN, 3.0], 2, 2),
            Err(NonFiniteKnot { index: 2 })
        );
        assert_eq!(
            KnotVector::new(vec![0.0, 2.0, 1.0, 3.0], 2, 2),
            Err(DecreasingKnots {
                index: 1,
                value: 2.0,
                next: 1.0
            })
        );
        assert_eq!(
            KnotVector::new(vec![0.0, 1.0, 1.0, 1.0, 2.0, 3.0], 2, 4),
            Err(KnotMultiplicity {
                value: 1.0,
                multiplicity: 3,
                order: 2
            })
        );
        assert_eq!(
            KnotVector::new(vec![0.0, 1.0, 1.0, 2.0], 2, 2),
            Err(EmptyDomain {
                start: 1.0,
                end: 1.0
            })
        );
        assert_eq!(KnotVector::new(vec![0.0, 1.0], 1, 0), Err(NoControlPoints));
    }

    #[test]
    fn quadratic_uniform_basis_example() {
        // Uniform quadratic B-spline: on [2, 3], N_(0,3)(u) = (3 - u)^2 / 2.
        let k = KnotVector::uniform(3, 4).unwrap();
        for u in [2.0, 2.25, 2.5, 2.9] {
            assert!((k.basis(0, u) - (3.0 - u) * (3.0 - u) / 2.0).abs() < 1e-15);
        }
        assert_eq!(k.basis(0, 3.5), 0.0);
    }

    #[test]
    fn clamped_right_end_is_closed() {
        let k = KnotVector::open_uniform(3, 5).unwrap();
        assert_eq!(k.span(3.0), Some(4));
        assert_eq!(k.basis(4, 3.0), 1.0);
        assert_eq!((0..4).map(|i| k.basis(i, 3.0)).sum::<f64>(), 0.0);
        assert_eq!(k.span(3.0 + 1e-12), None);
        assert_eq!(k.span(f64::NAN), None);
        // Order 1: piecewise constant, the last interval closed.
        let c = KnotVector::new(vec![0.0, 1.0, 2.0], 1, 2).unwrap();
        assert_eq!(
            (c.basis(0, 1.0), c.basis(1, 1.0), c.basis(1, 2.0)),
            (0.0, 1.0, 1.0)
        );
    }

    proptest! {
        #[test]
        fn bspline_basis_partition_of_unity_and_non_negative(k in knot_vector(), s in unit_param()) {
            let (a, b) = k.domain();
            let u = if s == 1.0 { b } else { a + (b - a) * s };
            let values: Vec<f64> = (0..k.control_point_count()).map(|i| k.basis(i, u)).collect();
            let sum: f64 = values.iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-12, "sum {sum} at {u}");
            prop_assert!(values.iter().all(|&v| v >= 0.0));
        }

        #[test]
        fn nonzero_basis_equals_recursion(k in knot_vector(), s in unit_param()) {
            let (a, b) = k.domain();
            let u = if s == 1.0 { b } else { a + (b - a) * s };
            let d = k.nonzero_basis(u, 0).unwrap();
            for i in 0..k.control_point_count() {
                let fast = if i >= d.first && i < d.first + k.order() { d.row(0)[i - d.first] } else { 0.0 };
                prop_assert!((fast - k.basis(i, u)).abs() < 1e-12, "N({i}) at {u}: {fast} vs {}", k.basis(i, u));
            }
        }

        #[test]
        fn basis_derivatives_equal_central_differences(k in knot_vector(), s in 0.0..1.0f64, r in 1usize..4) {
            let (a, b) = k.domain();
            let u = a + (b - a) * s;
            let h = 1e-5;
            // Away from knots (where derivatives jump), the left and right samples share the span.
            prop_assume!(k.knots().iter().all(|&t| (t - u).abs() > 3.0 * h));
            prop_assume!(u - h > a && u + h < b);
            let at = |x: f64| k.nonzero_basis(x, r).unwrap();
            let (lo, mid, hi) = (at(u - h), at(u), at(u + h));
            prop_assert_eq!(lo.first, hi.first);
            for j in 0..k.order() {
                let fd = (hi.row(r - 1)[j] - lo.row(r - 1)[j]) / (2.0 * h);
                let exact = mid.row(r)[j];
                prop_assert!((fd - exact).abs() <= 1e-4 * (1.0 + exact.abs()) * 10f64.powi(r as i32), "r {r} j {j}: {fd} vs {exact}");
            }
        }
    }
}
