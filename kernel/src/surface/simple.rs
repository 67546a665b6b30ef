//! Bilinear and ruled surfaces (the thesis' `SBILINEAL` and `SBIPARAMETRICA`, Appendix A).

use glam::DVec3;

use super::{ParameterDomain, ParametricSurface, SurfaceError, SurfacePoint};
use crate::curve::BSplineCurve3;

/// The bilinear surface through four corners (the thesis' `SBILINEAL`):
/// `p(s, t) = (1-s)(1-t) P00 + s(1-t) P10 + (1-s) t P01 + s t P11`, `(s, t) in [0, 1]^2`,
/// with `dp/ds = (1-t)(P10 - P00) + t (P11 - P01)` and `dp/dt = (1-s)(P01 - P00) + s (P11 - P10)`.
/// The boundary is the quadrilateral `P00, P10, P11, P01`; the normal points to the side from
/// which that quadrilateral is counter-clockwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BilinearSurface {
    /// `p(0, 0)`.
    pub p00: DVec3,
    /// `p(1, 0)`.
    pub p10: DVec3,
    /// `p(0, 1)`.
    pub p01: DVec3,
    /// `p(1, 1)`.
    pub p11: DVec3,
}

impl BilinearSurface {
    /// The surface with these corners.
    ///
    /// # Errors
    /// [`SurfaceError::NonFinite`].
    pub fn new(p00: DVec3, p10: DVec3, p01: DVec3, p11: DVec3) -> Result<Self, SurfaceError> {
        if [p00, p10, p01, p11].iter().any(|p| !p.is_finite()) {
            return Err(SurfaceError::NonFinite { what: "a corner" });
        }
        Ok(Self { p00, p10, p01, p11 })
    }

    /// `p(s, t)` for any real `s`, `t` (the hyperbolic paraboloid beyond the unit square).
    #[must_use]
    pub fn point(&self, s: f64, t: f64) -> DVec3 {
        (self.p00 * (1.0 - s) + self.p10 * s) * (1.0 - t)
            + (self.p01 * (1.0 - s) + self.p11 * s) * t
    }
}

impl ParametricSurface for BilinearSurface {
    fn domain(&self) -> ParameterDomain {
        ParameterDomain {
            s: (0.0, 1.0),
            t: (0.0, 1.0),
        }
    }

    fn evaluate(&self, s: f64, t: f64) -> Result<SurfacePoint, SurfaceError> {
        self.domain().check(s, t)?;
        Ok(SurfacePoint {
            position: self.point(s, t),
            ds: (self.p10 - self.p00) * (1.0 - t) + (self.p11 - self.p01) * t,
            dt: (self.p01 - self.p00) * (1.0 - s) + (self.p11 - self.p10) * s,
        })
    }
}

/// The ruled surface between two B-spline curves (the thesis' `SBIPARAMETRICA`):
/// `p(s, t) = (1 - t) c0(u0(s)) + t c1(u1(s))`, `(s, t) in [0, 1]^2`, where `u_k(s) = a_k +
/// (b_k - a_k) s` maps `[0, 1]` onto the domain `[a_k, b_k]` of curve `k`; so
/// `dp/ds = (1 - t) (b0 - a0) c0'(u0) + t (b1 - a1) c1'(u1)` and `dp/dt = c1(u1) - c0(u0)`.
#[derive(Clone, Debug, PartialEq)]
pub struct RuledSurface {
    c0: BSplineCurve3,
    c1: BSplineCurve3,
}

impl RuledSurface {
    /// The surface ruled between `c0` (at `t = 0`) and `c1` (at `t = 1`).
    #[must_use]
    pub fn new(c0: BSplineCurve3, c1: BSplineCurve3) -> Self {
        Self { c0, c1 }
    }

    /// The point and first derivative of curve `c` at `u(s)`, and `b - a`.
    fn on_curve(c: &BSplineCurve3, s: f64) -> Result<(DVec3, DVec3, f64), SurfaceError> {
        let (a, b) = c.domain();
        let u = if s >= 1.0 { b } else { a + (b - a) * s };
        let d = c.derivatives(u, 1)?;
        Ok((d[0], d[1], b - a))
    }
}

impl ParametricSurface for RuledSurface {
    fn domain(&self) -> ParameterDomain {
        ParameterDomain {
            s: (0.0, 1.0),
            t: (0.0, 1.0),
        }
    }

    fn evaluate(&self, s: f64, t: f64) -> Result<SurfacePoint, SurfaceError> {
        self.domain().check(s, t)?;
        let (p0, d0, l0) = Self::on_curve(&self.c0, s)?;
        let (p1, d1, l1) = Self::on_curve(&self.c1, s)?;
        Ok(SurfacePoint {
            position: p0 * (1.0 - t) + p1 * t,
            ds: d0 * (l0 * (1.0 - t)) + d1 * (l1 * t),
            dt: p1 - p0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::test_support::{assert_close3, point3};
    use crate::surface::tessellate;
    use crate::surface::test_support::*;
    use proptest::prelude::*;

    #[test]
    fn bilinear_example() {
        let s = BilinearSurface::new(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 1.0))
            .unwrap();
        assert_eq!(s.point(0.5, 0.5), DVec3::new(0.5, 0.5, 0.25));
        let mesh = tessellate(&s, 3, 3).unwrap();
        mesh.validate().unwrap();
        assert_winding_matches_normals(&mesh);
        assert!(BilinearSurface::new(DVec3::NAN, DVec3::X, DVec3::Y, DVec3::ONE).is_err());
    }

    proptest! {
        #[test]
        fn bilinear_partials_and_normals(a in point3(), b in point3(), c in point3(), d in point3()) {
            let s = BilinearSurface::new(a, b, c, d).unwrap();
            assert_partials_match_differences(&s, 3, 1e-6);
            assert_normals_perpendicular(&s, 3);
            assert_close3(s.evaluate(1.0, 1.0).unwrap().position, d, 1e-14, "corner");
        }

        #[test]
        fn ruled_surface_partials_and_normals(p in proptest::collection::vec(point3(), 8), order in 3usize..5) {
            let c0 = BSplineCurve3::open_uniform(p[..4].to_vec(), order).unwrap();
            let c1 = BSplineCurve3::uniform(p[4..].to_vec(), order.min(3)).unwrap();
            let s = RuledSurface::new(c0, c1);
            assert_partials_match_differences(&s, 3, 1e-5);
            assert_normals_perpendicular(&s, 3);
            assert_close3(s.evaluate(1.0, 0.0).unwrap().position, p[3], 1e-13, "end of c0");
        }
    }
}
