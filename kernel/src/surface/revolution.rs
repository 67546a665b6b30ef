//! Surfaces of revolution of a B-spline profile (the thesis' `SREVOLUCION`; course II.7.2).

use std::f64::consts::TAU;

use glam::DVec3;

use super::{ParameterDomain, ParametricSurface, SurfaceError, SurfacePoint};
use crate::curve::BSplineCurve3;

/// A coordinate axis through the origin (the thesis' `EJE_X`, `EJE_Y`, `EJE_Z`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis.
    Y,
    /// The z axis.
    Z,
}

impl Axis {
    /// The unit vector along the axis.
    #[must_use]
    pub fn unit(self) -> DVec3 {
        match self {
            Axis::X => DVec3::X,
            Axis::Y => DVec3::Y,
            Axis::Z => DVec3::Z,
        }
    }

    /// `R(angle) p`: the right-handed rotation about the axis (counter-clockwise seen from the
    /// positive axis), given `cos` and `sin` of the angle. About y: `(x c + z s, y, -x s + z c)`.
    /// A point on the axis is returned unchanged, bit for bit.
    #[must_use]
    pub fn rotate(self, p: DVec3, cos: f64, sin: f64) -> DVec3 {
        match self {
            Axis::X => DVec3::new(p.x, p.y * cos - p.z * sin, p.y * sin + p.z * cos),
            Axis::Y => DVec3::new(p.x * cos + p.z * sin, p.y, -p.x * sin + p.z * cos),
            Axis::Z => DVec3::new(p.x * cos - p.y * sin, p.x * sin + p.y * cos, p.z),
        }
    }
}

/// The surface swept by a B-spline profile `c(t)` rotating once about a coordinate axis:
/// `p(s, t) = R_axis(s) c(t)`, `s in [0, 2 pi]` the angle (right-handed about the axis), `t` in
/// the profile's domain; `dp/ds = a x p` (`a` the axis' unit vector), `dp/dt = R_axis(s) c'(t)`.
///
/// `s` runs around the axis and `t` along the profile, as the thesis' `SREVOLUCION` (`U`
/// around, `V` along its `NUM_PUNTOS_V` profile points). The normal `dp/ds x dp/dt` points
/// away from the axis where the profile runs in the axis' positive direction (and towards it
/// where it runs back). Where the profile touches the axis (a pole), the normal is the axis
/// direction `-a` if the profile leaves the axis there as `t` grows (its start) and `+a` if it
/// arrives (its end), the limit of the normals around the pole. A profile whose ends lie
/// exactly on the axis gives a closed surface whose tessellation is watertight.
#[derive(Clone, Debug, PartialEq)]
pub struct RevolutionSurface {
    profile: BSplineCurve3,
    axis: Axis,
    /// Largest control point norm: the size that decides "on the axis".
    scale: f64,
}

impl RevolutionSurface {
    /// The surface of `profile` rotated about `axis`.
    #[must_use]
    pub fn new(profile: BSplineCurve3, axis: Axis) -> Self {
        let scale = profile
            .control_points()
            .iter()
            .map(|p| p.length())
            .fold(0.0, f64::max);
        Self {
            profile,
            axis,
            scale,
        }
    }

    /// The profile.
    #[must_use]
    pub fn profile(&self) -> &BSplineCurve3 {
        &self.profile
    }

    /// The axis.
    #[must_use]
    pub fn axis(&self) -> Axis {
        self.axis
    }
}

impl ParametricSurface for RevolutionSurface {
    fn domain(&self) -> ParameterDomain {
        ParameterDomain {
            s: (0.0, TAU),
            t: self.profile.domain(),
        }
    }

    fn evaluate(&self, s: f64, t: f64) -> Result<SurfacePoint, SurfaceError> {
        self.domain().check(s, t)?;
        let d = self.profile.derivatives(t, 1)?;
        let (sin, cos) = s.sin_cos();
        let position = self.axis.rotate(d[0], cos, sin);
        Ok(SurfacePoint {
            position,
            ds: self.axis.unit().cross(position),
            dt: self.axis.rotate(d[1], cos, sin),
        })
    }

    fn normal(&self, s: f64, t: f64) -> Result<Option<DVec3>, SurfaceError> {
        let point = self.evaluate(s, t)?;
        let a = self.axis.unit();
        let radial = point.position - a * point.position.dot(a);
        if radial.length() > 1e-12 * self.scale {
            return Ok(point.normal());
        }
        let end = self.profile.domain().1;
        // Leaving the axis as t grows (start, or an interior crossing): -a; arriving: +a.
        Ok(Some(if t < end { -a } else { a }))
    }

    fn closed_in_s(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curve::test_support::point3;
    use crate::surface::tessellate;
    use crate::surface::test_support::*;
    use proptest::prelude::*;

    /// A profile from the axis' point `-h` out to radius `r` and back to the axis at `+h`, in
    /// the plane spanned by the axis and `dir`.
    fn closed_profile(axis: Axis, h: f64, r: f64, order: usize) -> BSplineCurve3 {
        let a = axis.unit();
        let dir = if axis == Axis::X { DVec3::Z } else { DVec3::X };
        let points = vec![
            a * -h,
            a * -h + dir * r,
            a * (0.2 * h) + dir * (1.3 * r),
            a * h + dir * (0.5 * r),
            a * h,
        ];
        BSplineCurve3::open_uniform(points, order).unwrap()
    }

    #[test]
    fn cylinder_example() {
        // Profile: the segment x = 1 from y = 0 to y = 2, about y: a cylinder, outward normals.
        let profile = BSplineCurve3::open_uniform(
            vec![DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 2.0, 0.0)],
            2,
        )
        .unwrap();
        let s = RevolutionSurface::new(profile, Axis::Y);
        let p = s.evaluate(std::f64::consts::FRAC_PI_2, 0.5).unwrap();
        // Right-handed about y: x goes to -z at a quarter turn.
        assert!((p.position - DVec3::new(0.0, 1.0, -1.0)).length() < 1e-15);
        let n = s.normal(std::f64::consts::FRAC_PI_2, 0.5).unwrap().unwrap();
        assert!((n - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-15);
        let mesh = tessellate(&s, 8, 2).unwrap();
        assert_winding_matches_normals(&mesh);
    }

    #[test]
    fn thesis_body_is_watertight() {
        // The thesis' example "cuerpo1" (Appendix A.6): 8 points, order 3, about x, NO_UNIFORME.
        let points = [
            (-800.0, 0.0, 0.0),
            (-800.0, 0.0, 800.0),
            (800.0, 0.0, 800.0),
            (800.0, 0.0, 230.0),
            (830.0, 0.0, 200.0),
            (1000.0, 0.0, 200.0),
            (1000.0, 0.0, 200.0),
            (1000.0, 0.0, 0.0),
        ]
        .map(|(x, y, z)| DVec3::new(x, y, z))
        .to_vec();
        let s = RevolutionSurface::new(BSplineCurve3::open_uniform(points, 3).unwrap(), Axis::X);
        let mesh = tessellate(&s, 50, 50).unwrap();
        mesh.validate().unwrap();
        assert_watertight(&mesh);
        assert!(signed_volume(&mesh) > 0.0);
        assert_winding_matches_normals(&mesh);
    }

    proptest! {
        #[test]
        fn revolution_touching_axis_tessellates_watertight(h in 0.5..5.0f64, r in 0.5..5.0f64, order in 2usize..6, axis in prop_oneof![Just(Axis::X), Just(Axis::Y), Just(Axis::Z)], ns in 3u32..40, nt in 2u32..40) {
            let s = RevolutionSurface::new(closed_profile(axis, h, r, order), axis);
            let mesh = tessellate(&s, ns, nt).unwrap();
            mesh.validate().unwrap();
            // Welded: ns (nt - 1) ring vertices and the two poles.
            prop_assert_eq!(assert_watertight(&mesh), ns as usize * (nt as usize - 1) + 2);
            prop_assert!(signed_volume(&mesh) > 0.0, "outward");
            // Pole normals point along the axis, away from the body.
            let a = axis.unit();
            prop_assert_eq!(s.normal(0.3, s.domain().t.0).unwrap(), Some(-a));
            prop_assert_eq!(s.normal(0.3, s.domain().t.1).unwrap(), Some(a));
        }

        #[test]
        fn revolution_normals_perpendicular_and_partials_match(p in proptest::collection::vec(point3(), 5), order in 3usize..5, axis in prop_oneof![Just(Axis::X), Just(Axis::Y), Just(Axis::Z)]) {
            let s = RevolutionSurface::new(BSplineCurve3::open_uniform(p, order).unwrap(), axis);
            assert_normals_perpendicular(&s, 4);
            assert_partials_match_differences(&s, 3, 1e-5);
        }
    }
}
