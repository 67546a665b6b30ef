//! Moving a point of the surface, "drawing" (course V.3.2.6): the point `A` is pulled to `A'`
//! and every point `M` with `d = d(A, M) < R` follows, with a weight `K(A, M)` that is 1 at
//! `A` and 0 on the border of the ball.
//!
//! - Uniform displacement: `P = M + K (A' - A)`, `K = 1 - d/R`: every displacement is
//!   parallel to `A A'`.
//! - Convergent displacement: `P = M + K (A' - M)`, `K = (1 - (d/R)^u)^v`: the points converge
//!   towards `A'`. (The extracted course text lost the exponents of its formula; `u` and `v`
//!   "modulate the variation of the attraction", and `u = v = 1` gives the uniform `K`.)
//!
//! The course says `d <= R`; here the deformed region is `d < R`, which gives the same
//! points (`K = 0` at `d = R`) and the identity Jacobian on the border. No inverse is given.

use glam::{DMat3, DVec3};

use super::error::{finite, positive, DeformError};
use super::Deform;

/// How the displacement falls off with the distance to `A`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Falloff {
    /// `P = M + (1 - d/R) (A' - A)`.
    Uniform,
    /// `P = M + (1 - (d/R)^u)^v (A' - M)`.
    Convergent {
        /// Exponent of `d/R` (positive).
        u: f64,
        /// Exponent of `1 - (d/R)^u` (positive).
        v: f64,
    },
}

/// A point drag (course V.3.2.6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointDrag {
    /// The point `A` of the surface that is pulled.
    pub a: DVec3,
    /// Where it goes, `A'`.
    pub target: DVec3,
    /// Radius `R` of the region that follows.
    pub radius: f64,
    /// Uniform or convergent.
    pub falloff: Falloff,
}

/// `a b^T`.
pub(crate) fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

impl PointDrag {
    /// Checks the numbers.
    ///
    /// # Errors
    /// A coordinate not finite, or a radius or exponent not positive.
    pub fn validate(&self) -> Result<(), DeformError> {
        for (i, v) in self
            .a
            .to_array()
            .into_iter()
            .chain(self.target.to_array())
            .enumerate()
        {
            finite(&format!("drag point coordinate {i}"), v)?;
        }
        positive("drag radius", self.radius)?;
        if let Falloff::Convergent { u, v } = self.falloff {
            positive("drag exponent u", u)?;
            positive("drag exponent v", v)?;
        }
        Ok(())
    }

    /// `(K, dK/dd)` at distance `d < R`.
    fn weight(&self, d: f64) -> (f64, f64) {
        let q = d / self.radius;
        match self.falloff {
            Falloff::Uniform => (1.0 - q, -1.0 / self.radius),
            Falloff::Convergent { u, v } => {
                let base = 1.0 - q.powf(u);
                (
                    base.powf(v),
                    -v * base.powf(v - 1.0) * u * q.powf(u - 1.0) / self.radius,
                )
            }
        }
    }
}

impl Deform for PointDrag {
    fn map(&self, m: DVec3) -> DVec3 {
        let d = (m - self.a).length();
        if !(d < self.radius) {
            return m;
        }
        let (k, _) = self.weight(d);
        match self.falloff {
            Falloff::Uniform => m + k * (self.target - self.a),
            Falloff::Convergent { .. } => m + k * (self.target - m),
        }
    }

    /// Uniform: `J = I - (A' - A) grad(d)^T / R`; convergent:
    /// `J = (1 - K) I + (A' - M) K'(d) grad(d)^T`, `grad(d) = (M - A)/d`. At `M = A` the
    /// distance has no gradient and `grad(d) = 0` is used (the one value that keeps the
    /// Jacobian bounded for `u >= 2`).
    fn jacobian(&self, m: DVec3) -> DMat3 {
        let d = (m - self.a).length();
        if !(d < self.radius) {
            return DMat3::IDENTITY;
        }
        let (k, dk) = self.weight(d);
        let grad_k = if d > 0.0 {
            (m - self.a) * (dk / d)
        } else {
            DVec3::ZERO
        };
        match self.falloff {
            Falloff::Uniform => DMat3::IDENTITY + outer(self.target - self.a, grad_k),
            Falloff::Convergent { .. } => {
                DMat3::IDENTITY * (1.0 - k) + outer(self.target - m, grad_k)
            }
        }
    }

    fn inverse(&self, _p: DVec3) -> Option<DVec3> {
        None
    }
}
