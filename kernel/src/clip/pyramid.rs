//! The pyramid of vision of a perspective projection (course VII.6.1.2) and the normalised
//! clipping volumes (course VII.6.2).
//!
//! The course's observer looks down +Z and writes the four planes with the viewing angle `a`
//! (the formulas are garbled in our copy; this is the standard reading, e.g. Foley et al. §6.5):
//! `X + Z tan(a/2) >= 0` (left), `Z tan(a/2) - X >= 0` (right), and the same in `Y` for bottom
//! and top, i.e. `|X| <= Z tan(a/2)`, `|Y| <= Z tan(a/2)`. Our camera looks down -z, so `Z = -z`:
//! `|x| <= -z tan(ax/2)`, `|y| <= -z tan(ay/2)`. The four planes already exclude everything
//! behind the eye (adding left and right gives `-2 z tan >= 0`); the course has no front or back
//! plane ("the volume extends to infinity"), we allow optional `near` and `far` distances.

use super::{towards, Outcode, Outcode3};
use glam::{DMat4, DVec3, DVec4};
use std::f64::consts::PI;

/// A symmetric pyramid of vision with its apex at the eye (the origin), looking down -z
/// (course VII.6.1.2): `x - z tx >= 0`, `-x - z tx >= 0`, `y - z ty >= 0`, `-y - z ty >= 0`
/// with `tx = tan(ax/2)`, `ty = tan(ay/2)`, optionally cut by `z <= -near` and `z >= -far`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewPyramid {
    tan_half_x: f64,
    tan_half_y: f64,
    near: f64,
    far: f64,
}

/// A clipping plane `normal . p + offset >= 0` (inside where non-negative).
#[derive(Clone, Copy, Debug)]
struct HalfSpace {
    normal: DVec3,
    offset: f64,
}

impl HalfSpace {
    fn distance(self, p: DVec3) -> f64 {
        self.normal.dot(p) + self.offset
    }
}

impl ViewPyramid {
    /// The course's pyramid for a viewing angle `angle` (radians, full angle, `0 < angle < pi`)
    /// in both directions, with no front or back plane.
    #[must_use]
    pub fn new(angle: f64) -> Option<Self> {
        Self::with_angles(angle, angle)
    }

    /// A pyramid with horizontal angle `horizontal` (in the x z plane) and vertical angle
    /// `vertical` (y z plane), radians, each in `(0, pi)`; no front or back plane.
    #[must_use]
    pub fn with_angles(horizontal: f64, vertical: f64) -> Option<Self> {
        let valid = |a: f64| a > 0.0 && a < PI;
        (valid(horizontal) && valid(vertical)).then(|| Self {
            tan_half_x: (horizontal * 0.5).tan(),
            tan_half_y: (vertical * 0.5).tan(),
            near: 0.0,
            far: f64::INFINITY,
        })
    }

    /// The same pyramid cut by the front plane `z = -near` and the back plane `z = -far`:
    /// `0 <= near < far`, `far` may be `+inf`. `near = 0` means no front plane (the apex),
    /// `far = inf` no back plane, as in the course.
    #[must_use]
    pub fn with_depth_range(self, near: f64, far: f64) -> Option<Self> {
        (near.is_finite() && near >= 0.0 && far > near).then_some(Self { near, far, ..self })
    }

    /// The normalised perspective volume of course VII.6.2, the truncated pyramid
    /// `x = +-z`, `y = +-z` between the front plane `z = -near` and the back plane `z = -1`
    /// (the course, looking down +Z: `X = +-Z`, `Y = +-Z`, `Z = 0`, `Z = 1`; its front plane
    /// `Z = 0` is `near = 0`). `0 <= near < 1`.
    #[must_use]
    pub fn canonical_perspective(near: f64) -> Option<Self> {
        // Slopes set to exactly 1 (`tan(pi / 4)` rounds to 0.999...).
        let right_angle = Self {
            tan_half_x: 1.0,
            tan_half_y: 1.0,
            near: 0.0,
            far: f64::INFINITY,
        };
        right_angle.with_depth_range(near, 1.0)
    }

    /// `tan(ax/2)`, the slope of the left and right planes.
    #[must_use]
    pub const fn tan_half_x(&self) -> f64 {
        self.tan_half_x
    }

    /// `tan(ay/2)`, the slope of the bottom and top planes.
    #[must_use]
    pub const fn tan_half_y(&self) -> f64 {
        self.tan_half_y
    }

    /// The distance of the front plane `z = -near` (0: none).
    #[must_use]
    pub const fn near(&self) -> f64 {
        self.near
    }

    /// The distance of the back plane `z = -far` (`+inf`: none).
    #[must_use]
    pub const fn far(&self) -> f64 {
        self.far
    }

    /// Clipping of a point (course VII.6.1.2.1): every plane equation is non-negative, i.e.
    /// `|x| <= -z tx`, `|y| <= -z ty`, `-far <= z <= -near` (boundaries included).
    #[must_use]
    pub fn contains(&self, p: DVec3) -> bool {
        pyramid_outcode(p, self).is_inside()
    }

    /// The normalising transform of course VII.6.2 for a perspective projection: the scaling
    /// `(x / (far tx), y / (far ty), z / far)`, which sends this pyramid onto
    /// `canonical_perspective(near / far)` (`|x| <= tx (-z)` becomes `|x'| <= -z'`).
    /// `None` without a back plane.
    #[must_use]
    pub fn normalizing_transform(&self) -> Option<DMat4> {
        self.far.is_finite().then(|| {
            DMat4::from_scale(DVec3::new(
                1.0 / (self.far * self.tan_half_x),
                1.0 / (self.far * self.tan_half_y),
                1.0 / self.far,
            ))
        })
    }

    /// The six planes in rank order (left, right, bottom, top, behind, front).
    fn half_spaces(&self) -> [HalfSpace; 6] {
        let (tx, ty) = (self.tan_half_x, self.tan_half_y);
        let plane = |x, y, z, offset| HalfSpace {
            normal: DVec3::new(x, y, z),
            offset,
        };
        [
            plane(1.0, 0.0, -tx, 0.0),
            plane(-1.0, 0.0, -tx, 0.0),
            plane(0.0, 1.0, -ty, 0.0),
            plane(0.0, -1.0, -ty, 0.0),
            plane(0.0, 0.0, 1.0, self.far),
            plane(0.0, 0.0, -1.0, -self.near),
        ]
    }

    /// The bits of the planes that exist: the side planes always, the back plane when `far` is
    /// finite, the front plane when `near > 0`.
    fn active_bits(&self) -> u8 {
        let mut bits = 0b00_1111;
        if self.far.is_finite() {
            bits |= Outcode3::BEHIND.bits();
        }
        if self.near > 0.0 {
            bits |= Outcode3::FRONT.bits();
        }
        bits
    }
}

/// The Cohen-Sutherland code of `p` against the pyramid of vision (course VII.6.1.2.1): rank 1
/// left (`x < z tx`), 2 right (`x > -z tx`), 3 bottom (`y < z ty`), 4 top (`y > -z ty`), and with
/// the optional planes 5 behind (`z < -far`) and 6 in front (`z > -near`). A NaN point has
/// every bit of the existing planes set.
#[must_use]
pub fn pyramid_outcode(p: DVec3, pyramid: &ViewPyramid) -> Outcode3 {
    let active = pyramid.active_bits();
    let mut code = 0;
    for (rank, plane) in pyramid.half_spaces().into_iter().enumerate() {
        let d = plane.distance(p);
        if (d < 0.0 || d.is_nan()) && active & (1 << rank) != 0 {
            code |= 1 << rank;
        }
    }
    Outcode::from_bits_truncate(code)
}

/// Cohen-Sutherland clipping of `[p, q]` to the pyramid of vision (course VII.6.1.2.1).
///
/// Trivial accept and reject on the codes of [`pyramid_outcode`]; otherwise the outside end
/// with the lowest set rank is moved to the plane `F . P = 0` with the course's parameter
/// `t = (F . P1) / ((P1 - P2) . F)` (here `t = d1 / (d1 - d2)` with plane distances, which also
/// covers the offset front and back planes), `P = P1 + t (P2 - P1)`.
///
/// An end moved onto a plane no longer reports that plane (it lies on it; rounding could put it
/// a hair outside), and the other end's distance is taken as `max(d2, 0)`, so `0 < t <= 1` and
/// each plane moves each end at most once: at most 12 moves. `None` for non-finite ends or an
/// invisible segment. The result may lie outside a plane by rounding (about 1e-16 relative).
#[must_use]
pub fn cohen_sutherland_pyramid(
    p: DVec3,
    q: DVec3,
    pyramid: &ViewPyramid,
) -> Option<(DVec3, DVec3)> {
    if !(p.is_finite() && q.is_finite()) {
        return None;
    }
    let planes = pyramid.half_spaces();
    let mut ends = [p, q];
    let mut done = [0u8; 2];
    for _ in 0..=2 * planes.len() {
        let code = |i: usize| pyramid_outcode(ends[i], pyramid).bits() & !done[i];
        let codes = [code(0), code(1)];
        if codes[0] | codes[1] == 0 {
            return Some((ends[0], ends[1]));
        }
        if codes[0] & codes[1] != 0 {
            return None;
        }
        let end = usize::from(codes[0] == 0);
        let rank = codes[end].trailing_zeros() as usize;
        let (moving, other) = (ends[end], ends[1 - end]);
        let d_moving = planes[rank].distance(moving);
        let d_other = planes[rank].distance(other).max(0.0);
        let t = d_moving / (d_moving - d_other);
        ends[end] = if t >= 1.0 {
            other
        } else {
            towards(moving, other, t)
        };
        done[end] |= 1 << rank;
    }
    None
}

/// The homogeneous map from the normalised perspective volume
/// `canonical_perspective(near)` onto the normalised parallel volume
/// [`super::ClipBox::CANONICAL_PARALLEL`] (course VII.6.2; Foley et al.'s `M`, adapted to our cube
/// `[-1, 1]^3`). For `0 < near < 1`, with `a = (1 + near)/(1 - near)`, `b = 2 near/(1 - near)`:
///
/// ```text
/// [x']   [1 0  0 0] [x]      x'/w' = x / -z,   y'/w' = y / -z,
/// [y'] = [0 1  0 0] [y]      z'/w' = (a z + b) / -z:  z = -near -> +1,  z = -1 -> -1.
/// [z']   [0 0  a b] [z]
/// [w']   [0 0 -1 0] [1]
/// ```
///
/// After the division by `w' = -z > 0`, a point is in the truncated pyramid iff its image is in
/// the cube, so a perspective view can be clipped with the parallel clippers. `None` unless
/// `0 < near < 1` (`near = 0` sends the apex to infinity).
#[must_use]
pub fn perspective_to_parallel(near: f64) -> Option<DMat4> {
    (near > 0.0 && near < 1.0).then(|| {
        let a = (1.0 + near) / (1.0 - near);
        let b = 2.0 * near / (1.0 - near);
        DMat4::from_cols(
            DVec4::X,
            DVec4::Y,
            DVec4::new(0.0, 0.0, a, -1.0),
            DVec4::new(0.0, 0.0, b, 0.0),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::test_support::{distance, distance_to_segment, parameter_on};
    use crate::clip::{cohen_sutherland_3d, ClipBox};
    use proptest::prelude::*;

    fn pyramid() -> impl Strategy<Value = ViewPyramid> {
        let near = prop_oneof![Just(0.0), 0.1..1.0f64];
        let depth = prop_oneof![Just(f64::INFINITY), 0.5..10.0f64];
        (0.3..2.5f64, 0.3..2.5f64, near, depth).prop_map(|(ax, ay, near, depth)| {
            ViewPyramid::with_angles(ax, ay)
                .and_then(|p| p.with_depth_range(near, near + depth))
                .expect("valid pyramid")
        })
    }

    /// A pyramid with both planes, for the normalised volumes.
    fn truncated_pyramid() -> impl Strategy<Value = ViewPyramid> {
        (0.3..2.5f64, 0.3..2.5f64, 0.1..1.0f64, 0.5..10.0f64).prop_map(|(ax, ay, near, depth)| {
            ViewPyramid::with_angles(ax, ay)
                .and_then(|p| p.with_depth_range(near, near + depth))
                .expect("valid pyramid")
        })
    }

    fn view_point(z_max: f64) -> impl Strategy<Value = DVec3> {
        (-6.0..6.0f64, -6.0..6.0f64, -12.0..z_max).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    /// The smallest signed distance to an existing plane, each normalised by its normal's length.
    fn margin(pyramid: &ViewPyramid, p: DVec3) -> f64 {
        let active = pyramid.active_bits();
        pyramid
            .half_spaces()
            .iter()
            .enumerate()
            .filter(|(rank, _)| active & (1 << rank) != 0)
            .map(|(_, h)| h.distance(p) / h.normal.length())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn pyramid_outcodes_follow_the_course_ranks() {
        let right_angle = ViewPyramid::new(PI / 2.0).unwrap();
        let code = |x, y, z| pyramid_outcode(DVec3::new(x, y, z), &right_angle).bits();
        assert_eq!(code(0.0, 0.0, -1.0), 0);
        assert_eq!(code(-2.0, 0.0, -1.0), 0b0001, "rank 1: left");
        assert_eq!(code(2.0, 0.0, -1.0), 0b0010, "rank 2: right");
        assert_eq!(code(0.0, -2.0, -1.0), 0b0100, "rank 3: bottom");
        assert_eq!(code(0.0, 2.0, -1.0), 0b1000, "rank 4: top");
        assert_eq!(
            code(0.0, 0.0, 1.0),
            0b1111,
            "behind the eye: outside all four planes"
        );
        assert_eq!(
            code(0.0, 0.0, -1e6),
            0,
            "no back plane: the course's infinite pyramid"
        );
        let cut = right_angle.with_depth_range(0.5, 10.0).unwrap();
        assert_eq!(
            pyramid_outcode(DVec3::new(0.0, 0.0, -20.0), &cut).bits(),
            0b01_0000,
            "rank 5: behind"
        );
        assert_eq!(
            pyramid_outcode(DVec3::new(0.0, 0.0, -0.25), &cut).bits(),
            0b10_0000,
            "rank 6: front"
        );
        assert_eq!(
            pyramid_outcode(DVec3::splat(f64::NAN), &cut).bits(),
            0b11_1111
        );
        assert!(
            cut.contains(DVec3::new(0.0, 0.0, -10.0)) && cut.contains(DVec3::new(0.25, 0.25, -0.5))
        );
        // Boundaries are inclusive (the canonical volume has slopes exactly 1).
        let canonical = ViewPyramid::canonical_perspective(0.5).unwrap();
        for p in [
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(-0.5, 0.5, -0.5),
            DVec3::new(0.0, 0.7, -0.7),
        ] {
            assert!(canonical.contains(p), "{p} on the boundary is inside");
        }
        assert!(!canonical.contains(DVec3::new(0.0, 0.0, -1.0 - 1e-12)));
    }

    #[test]
    fn segments_behind_the_eye_are_rejected_and_crossing_ones_start_at_the_apex() {
        let py = ViewPyramid::new(1.0).unwrap();
        let behind = (DVec3::new(-1.0, 0.0, 1.0), DVec3::new(1.0, 0.5, 3.0));
        assert_eq!(cohen_sutherland_pyramid(behind.0, behind.1, &py), None);
        let (a, b) =
            cohen_sutherland_pyramid(DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.0, 0.0, -5.0), &py)
                .unwrap();
        assert!(a.abs_diff_eq(DVec3::ZERO, 1e-15), "{a}");
        assert_eq!(b, DVec3::new(0.0, 0.0, -5.0));
        assert_eq!(
            cohen_sutherland_pyramid(DVec3::ZERO, DVec3::new(f64::NAN, 0.0, -1.0), &py),
            None
        );
        let p = DVec3::new(0.1, 0.1, -2.0);
        assert_eq!(
            cohen_sutherland_pyramid(p, p, &py),
            Some((p, p)),
            "zero length inside"
        );
    }

    #[test]
    fn invalid_pyramids_are_refused() {
        assert!(ViewPyramid::new(0.0).is_none());
        assert!(ViewPyramid::new(PI).is_none());
        assert!(ViewPyramid::new(f64::NAN).is_none());
        let py = ViewPyramid::new(1.0).unwrap();
        assert!(py.with_depth_range(1.0, 1.0).is_none());
        assert!(py.with_depth_range(-1.0, 2.0).is_none());
        assert!(py.with_depth_range(f64::NAN, 2.0).is_none());
        assert!(py.with_depth_range(1.0, f64::NAN).is_none());
        assert!(py.normalizing_transform().is_none());
        assert!(ViewPyramid::canonical_perspective(1.0).is_none());
        assert!(perspective_to_parallel(0.0).is_none() && perspective_to_parallel(1.0).is_none());
    }

    #[test]
    fn perspective_to_parallel_maps_the_canonical_pyramid_corners_onto_the_cube() {
        let near = 0.25;
        let m = perspective_to_parallel(near).unwrap();
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let front = DVec3::new(sx * near, sy * near, -near);
            let back = DVec3::new(sx, sy, -1.0);
            assert!(m
                .project_point3(front)
                .abs_diff_eq(DVec3::new(sx, sy, 1.0), 1e-15));
            assert!(m
                .project_point3(back)
                .abs_diff_eq(DVec3::new(sx, sy, -1.0), 1e-15));
        }
    }

    proptest! {
        #[test]
        fn pyramid_clip_output_inside_pyramid(
            py in pyramid(), p in view_point(3.0), q in view_point(3.0),
        ) {
            let samples = (0..=64).map(|i| f64::from(i) / 64.0);
            let Some((a, b)) = cohen_sutherland_pyramid(p, q, &py) else {
                for t in samples {
                    let m = margin(&py, towards(p, q, t));
                    prop_assert!(m < 1e-9, "rejected, but t={} is inside by {}", t, m);
                }
                return Ok(());
            };
            let tol = 1e-9 * (1.0 + p.abs().max(q.abs()).max_element());
            for (x, end) in [(a, p), (b, q)] {
                let m = margin(&py, x);
                prop_assert!(m >= -tol, "{} outside by {}", x, m);
                prop_assert!(distance_to_segment(p, q, x) <= tol, "{} off the segment", x);
                let on_plane_or_end = m <= tol || distance(x, end) <= tol;
                prop_assert!(on_plane_or_end, "{} neither an end nor on a plane", x);
            }
            let (ta, tb) = (parameter_on(p, q, a), parameter_on(p, q, b));
            prop_assert!(ta <= tb + 1e-9);
            for t in samples {
                if margin(&py, towards(p, q, t)) > 1e-9 {
                    let kept = ta - 1e-9 <= t && t <= tb + 1e-9;
                    prop_assert!(kept, "lost t={} (kept [{}, {}])", t, ta, tb);
                }
            }
        }

        #[test]
        fn pyramid_clip_agrees_with_clipping_in_normalised_coordinates(
            py in truncated_pyramid(), p in view_point(-0.05), q in view_point(-0.05),
        ) {
            let to_parallel = perspective_to_parallel(py.near() / py.far()).unwrap();
            let m = to_parallel * py.normalizing_transform().unwrap();
            let back = m.inverse();
            let cube = ClipBox::CANONICAL_PARALLEL;
            let direct = cohen_sutherland_pyramid(p, q, &py);
            let via_cube = cohen_sutherland_3d(m.project_point3(p), m.project_point3(q), &cube)
                .map(|(a, b)| (back.project_point3(a), back.project_point3(b)));
            let tol = 1e-7 * (1.0 + p.abs().max(q.abs()).max_element());
            match (direct, via_cube) {
                (None, None) => {}
                (Some((a, b)), Some((c, d))) => {
                    let close = distance(a, c) <= tol && distance(b, d) <= tol;
                    prop_assert!(close, "direct {:?} vs normalised {:?}", direct, via_cube);
                }
                _ => prop_assert!(false, "accept/reject differ: {:?} vs {:?}", direct, via_cube),
            }
        }

        #[test]
        fn normalizing_transform_maps_pyramid_to_the_canonical_volume(
            py in truncated_pyramid(), p in view_point(3.0),
        ) {
            let n = py.normalizing_transform().unwrap();
            let canonical = ViewPyramid::canonical_perspective(py.near() / py.far()).unwrap();
            let image = n.transform_point3(p);
            if margin(&py, p).abs() > 1e-9 {
                prop_assert_eq!(py.contains(p), canonical.contains(image));
            }
            // The far corners land on the canonical corners (+-1, +-1, -1).
            let (far, tx, ty) = (py.far(), py.tan_half_x(), py.tan_half_y());
            let corner = n.transform_point3(DVec3::new(far * tx, -far * ty, -far));
            prop_assert!(corner.abs_diff_eq(DVec3::new(1.0, -1.0, -1.0), 1e-12));
            // A point is in the canonical volume iff its perspective_to_parallel image is in
            // the cube.
            let m = perspective_to_parallel(canonical.near()).unwrap();
            if image.z < 0.0 && margin(&canonical, image).abs() > 1e-9 {
                let in_cube = ClipBox::CANONICAL_PARALLEL.contains(m.project_point3(image));
                prop_assert_eq!(canonical.contains(image), in_cube);
            }
        }
    }
}
