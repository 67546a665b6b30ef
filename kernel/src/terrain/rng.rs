//! A pseudo-random generator whose output is specified, so a seed gives the same terrain on
//! every platform.

use std::f64::consts::LN_2;

/// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
/// OOPSLA 2014; Vigna's reference `splitmix64.c`): the state advances by the golden-ratio
/// increment `0x9e3779b97f4a7c15` and each output is the state through the finaliser
/// `z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9; z = (z ^ (z >> 27)) * 0x94d049bb133111eb;
/// z ^ (z >> 31)` (wrapping arithmetic). Integer-only, so identical everywhere.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The generator with state `seed`.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform `f64` in `[0, 1)`: the top 53 bits times `2^-53` (exact).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform `f64` in `[-1, 1)`: `2 next_f64() - 1` (exact).
    pub fn next_signed(&mut self) -> f64 {
        2.0 * self.next_f64() - 1.0
    }
}

/// `2^(-h)` for `h in [0, 1]` by the Taylor series of `e^x`, `x = -h ln 2`, summed to 30
/// terms (truncation below `1e-40`) with `+`, `*` and `/` only, so the result is the same on
/// every platform (`f64::powf` calls the platform's libm, which may round differently).
/// Exactly `1` at `h = 0` and `0.5` at `h = 1`; within an ulp or two of `2^(-h)` elsewhere.
#[must_use]
pub(crate) fn exp2_neg(h: f64) -> f64 {
    if h == 1.0 {
        return 0.5;
    }
    let x = -h * LN_2;
    let mut term = 1.0;
    let mut sum = 1.0;
    for k in 1..=30 {
        term *= x / f64::from(k);
        sum += term;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_output() {
        // The published first outputs of splitmix64.c from state 0 (also the seeds xoshiro's
        // authors list for it).
        let mut r = SplitMix64::new(0);
        let got: Vec<u64> = (0..4).map(|_| r.next_u64()).collect();
        assert_eq!(
            got,
            [
                0xe220_a839_7b1d_cdaf,
                0x6e78_9e6a_a1b9_65f4,
                0x06c4_5d18_8009_454f,
                0xf88b_b8a8_724c_81ec
            ]
        );
    }

    #[test]
    fn unit_floats_are_in_range() {
        let mut r = SplitMix64::new(7);
        for _ in 0..10_000 {
            let u = r.next_f64();
            let s = r.next_signed();
            assert!((0.0..1.0).contains(&u) && (-1.0..1.0).contains(&s));
        }
    }

    #[test]
    fn exp2_neg_matches_powf() {
        for i in 0..=100 {
            let h = f64::from(i) / 100.0;
            assert!((exp2_neg(h) - 2f64.powf(-h)).abs() < 4e-16, "h = {h}");
        }
        assert_eq!((exp2_neg(0.0), exp2_neg(1.0)), (1.0, 0.5));
    }
}
