//! Binomial coefficients and Bernstein polynomials (course III.3.3.1).

/// The binomial coefficient `C(n, i) = n! / (i! (n - i)!)` (course III.3.3.1), `0` for
/// `i > n`. Exact (then rounded once to `f64`) while the products fit in `u128`, which holds
/// for every `n <= 120`; computed by the product
/// `C(n, i) = prod_(j=1..i) (n - i + j) / j` whose partial products are all integers; past
/// that, the same product in `f64` (relative error about `i` ulps, infinite above `f64::MAX`).
#[must_use]
pub fn binomial(n: usize, i: usize) -> f64 {
    if i > n {
        return 0.0;
    }
    let i = i.min(n - i);
    let mut exact: Option<u128> = Some(1);
    let mut approx = 1.0f64;
    for j in 1..=i {
        let factor = (n - i + j) as u128;
        exact = exact
            .and_then(|c| c.checked_mul(factor))
            .map(|c| c / j as u128);
        approx = approx * (n - i + j) as f64 / j as f64;
    }
    exact.map_or(approx, |c| c as f64)
}

/// `x^e` by binary exponentiation (`x^0 = 1`, also for `x = 0`), the same sequence of
/// multiplications on every platform.
#[must_use]
pub(crate) fn powu(mut x: f64, mut e: usize) -> f64 {
    let mut result = 1.0;
    while e > 0 {
        if e & 1 == 1 {
            result *= x;
        }
        x *= x;
        e >>= 1;
    }
    result
}

/// The Bernstein polynomial `B_(i,n)(t) = C(n, i) t^i (1 - t)^(n - i)` (course III.3.3.1),
/// `0` for `i > n`, with `0^0 = 1` (so `B_(0,n)(0) = B_(n,n)(1) = 1`).
#[must_use]
pub fn bernstein(n: usize, i: usize, t: f64) -> f64 {
    if i > n {
        return 0.0;
    }
    binomial(n, i) * powu(t, i) * powu(1.0 - t, n - i)
}

/// All `n + 1` Bernstein polynomials of degree `n` at `t`, `[B_(0,n)(t), .., B_(n,n)(t)]`, by
/// the recurrence `B_(i,n) = (1 - t) B_(i,n-1) + t B_(i-1,n-1)` from `B_(0,0) = 1` (stable,
/// `O(n^2)`; equal to [`bernstein`] up to rounding).
#[must_use]
pub fn bernstein_basis(n: usize, t: f64) -> Vec<f64> {
    let mut b = vec![0.0; n + 1];
    b[0] = 1.0;
    let s = 1.0 - t;
    for degree in 1..=n {
        let mut previous = 0.0;
        for value in b.iter_mut().take(degree + 1) {
            let current = *value;
            *value = s * current + t * previous;
            previous = current;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn binomial_examples() {
        assert_eq!(binomial(0, 0), 1.0);
        assert_eq!(binomial(5, 2), 10.0);
        assert_eq!(binomial(5, 6), 0.0);
        assert_eq!(binomial(52, 5), 2_598_960.0);
        // C(100, 50) = 100891344545564193334812497256, exactly representable to f64 rounding.
        assert_eq!(
            binomial(100, 50),
            100_891_344_545_564_193_334_812_497_256u128 as f64
        );
    }

    #[test]
    fn binomial_pascal_rule() {
        for n in 1..140 {
            for i in 1..n {
                let lhs = binomial(n, i);
                let rhs = binomial(n - 1, i - 1) + binomial(n - 1, i);
                assert!(
                    (lhs - rhs).abs() <= 1e-14 * rhs,
                    "C({n},{i}) = {lhs} vs {rhs}"
                );
            }
        }
    }

    #[test]
    fn bernstein_cubic_example() {
        // B_(1,3)(t) = 3 t (1 - t)^2.
        let t = 0.25;
        assert!((bernstein(3, 1, t) - 3.0 * t * (1.0 - t) * (1.0 - t)).abs() < 1e-15);
        assert_eq!(bernstein(3, 0, 0.0), 1.0);
        assert_eq!(bernstein(3, 3, 1.0), 1.0);
    }

    proptest! {
        #[test]
        fn bernstein_partition_of_unity_and_non_negative(n in 0usize..30, t in 0.0..=1.0f64) {
            let basis = bernstein_basis(n, t);
            let sum: f64 = basis.iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-12, "sum {sum}");
            for (i, &b) in basis.iter().enumerate() {
                prop_assert!(b >= 0.0);
                prop_assert!((b - bernstein(n, i, t)).abs() < 1e-12, "B({i},{n})");
            }
        }
    }
}
