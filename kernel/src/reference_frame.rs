//! Frames, changes of frame and viewing transformations: the course's change of reference frame
//! (VI.2.2) and observer transform (VI.3.3.3), a look-at, and the PHIGS-style view of the
//! thesis' camera file (Appendix A.5).
//!
//! Every viewing function returns the **world → view** [`Transform3`] in our convention
//! (DESIGN §2): view space is right-handed, the camera sits at the origin, looks down -z, with
//! +y up and +x to the right. Each transform carries its closed-form inverse (view → world):
//! orthonormal frames are inverted by transposition.

use glam::{DMat3, DVec3};

use crate::transform::{unit, Transform3};

/// Largest deviation from orthonormality accepted by [`Frame::new`] (on `|a|² - 1`, `a · b`, and
/// on `x × y - z`).
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-9;

/// Smallest sine of the angle between a view direction and an up vector: below it the up vector
/// counts as parallel to the view direction and the frame as degenerate.
pub const PARALLEL_TOLERANCE: f64 = 1e-12;

/// An orthonormal right-handed frame `R(O, x, y, z)`: origin and axes given in world coordinates
/// (course VI.2.2: `R2(O', a, b, c)` in `R1(O, i, j, k)`, with `V = OO'`).
///
/// The fields are private so that every `Frame` is orthonormal and right-handed
/// (`x × y = z`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    origin: DVec3,
    x: DVec3,
    y: DVec3,
    z: DVec3,
}

/// The course's z-up world axes seen in our y-up world: course `X` = our `z`, course `Y` = our
/// `x`, course `Z` = our `y` (a cyclic permutation, so a rotation).
const COURSE_WORLD: Frame = Frame {
    origin: DVec3::ZERO,
    x: DVec3::Z,
    y: DVec3::X,
    z: DVec3::Y,
};

impl Frame {
    /// The world frame `(0, e_x, e_y, e_z)`.
    pub const WORLD: Frame = Frame {
        origin: DVec3::ZERO,
        x: DVec3::X,
        y: DVec3::Y,
        z: DVec3::Z,
    };

    /// The frame with the given origin and axes, or `None` unless the axes are unit length,
    /// pairwise orthogonal and right-handed (`x × y = z`) within [`ORTHONORMAL_TOLERANCE`], and
    /// everything is finite. The course uses direct (right-handed) frames (VI.2.1).
    #[must_use]
    pub fn new(origin: DVec3, x: DVec3, y: DVec3, z: DVec3) -> Option<Frame> {
        let near = |value: f64| value.abs() <= ORTHONORMAL_TOLERANCE;
        let orthonormal = near(x.length_squared() - 1.0)
            && near(y.length_squared() - 1.0)
            && near(z.length_squared() - 1.0)
            && near(x.dot(y))
            && near(y.dot(z))
            && near(z.dot(x))
            && near((x.cross(y) - z).abs().max_element());
        (orthonormal && origin.is_finite()).then_some(Frame { origin, x, y, z })
    }

    /// The right-handed frame at `origin` whose z axis is `z_dir` normalised and whose y axis is
    /// the component of `up` perpendicular to it, normalised: `z = ẑ/|ẑ|`,
    /// `x = (up × z) / |up × z|`, `y = z × x` (the PHIGS construction of the view reference
    /// frame, Foley et al. §6.5). `None` when `z_dir` or `up` is zero or not finite, when `up`
    /// is parallel to `z_dir` (within [`PARALLEL_TOLERANCE`]), or `origin` is not finite.
    #[must_use]
    pub fn from_z_up(origin: DVec3, z_dir: DVec3, up: DVec3) -> Option<Frame> {
        let z = unit(z_dir)?;
        let side = unit(up)?.cross(z);
        let sine = side.length();
        if !(sine > PARALLEL_TOLERANCE && origin.is_finite()) {
            return None;
        }
        let x = side / sine;
        Some(Frame {
            origin,
            x,
            y: z.cross(x),
            z,
        })
    }

    /// The origin, in world coordinates.
    #[must_use]
    pub const fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The unit x axis, in world coordinates.
    #[must_use]
    pub const fn x(&self) -> DVec3 {
        self.x
    }

    /// The unit y axis, in world coordinates.
    #[must_use]
    pub const fn y(&self) -> DVec3 {
        self.y
    }

    /// The unit z axis, in world coordinates.
    #[must_use]
    pub const fn z(&self) -> DVec3 {
        self.z
    }

    /// Local → world coordinates: `p = O + x' x + y' y + z' z`, the matrix with columns
    /// `(x, 0), (y, 0), (z, 0), (O, 1)`. This is the course's matrix `P` of VI.2.2 as printed
    /// (that section writes the change of frame in column form: `X = ax X' + bx Y' + cx Z' + Vx`
    /// etc.). Inverse: [`Self::to_local`].
    #[must_use]
    pub fn from_local(&self) -> Transform3 {
        Transform3::orthogonal(DMat3::from_cols(self.x, self.y, self.z), self.origin)
    }

    /// World → local coordinates: `x' = x · (p - O)`, `y' = y · (p - O)`, `z' = z · (p - O)`:
    /// rows `(x, -x·O), (y, -y·O), (z, -z·O), (0, 1)`, the course's inverse change of frame
    /// `P⁻¹` (VI.2.2; its "vector products" `V·a` are dot products). The inverse is
    /// [`Self::from_local`], obtained by transposition.
    #[must_use]
    pub fn to_local(&self) -> Transform3 {
        self.from_local().inverse()
    }
}

/// Change of frame A → B: the coordinates in frame `to` of the point whose coordinates in frame
/// `from` are given, `B.to_local() * A.from_local()` (course VI.2.2 applied twice). Its inverse
/// is the change B → A.
#[must_use]
pub fn change_of_frame(from: &Frame, to: &Frame) -> Transform3 {
    from.from_local().then(to.to_local())
}

/// World → view for a camera at `eye` looking at `target`: `eye` goes to the origin, `target`
/// onto the -z axis (at distance `|target - eye|`), and `up` projected on the image plane to +y.
/// It is the [`Frame::to_local`] of `Frame::from_z_up(eye, eye - target, up)` (the same matrix
/// as `glam`'s `look_at_rh`). `None` when `eye == target`, `up` is zero or parallel to the view
/// direction, or an input is not finite.
#[must_use]
pub fn look_at(eye: DVec3, target: DVec3, up: DVec3) -> Option<Transform3> {
    Some(Frame::from_z_up(eye, eye - target, up)?.to_local())
}

/// Our y-up world coordinates `(x, y, z)` → the course's z-up world coordinates
/// `(X, Y, Z) = (z, x, y)` (a rotation: cyclic permutation of the axes). The course's object
/// frame (O, X, Y, Z) of VI.3.3.3 is direct with Z vertical, so this is how its observer
/// transform is placed in our world.
#[must_use]
pub fn z_up_from_y_up() -> Transform3 {
    COURSE_WORLD.to_local()
}

/// The course's observer transform (VI.3.3.3): course world (direct, **z up**) → the course's
/// eye frame (O', X', Y', Z'), an **indirect** (left-handed) frame at the eye with X' to the
/// right, Y' up, and Z' pointing at the origin O.
///
/// The eye is at distance `rho` from O, at azimuth `theta` (in the XY plane, from +X towards +Y)
/// and elevation `phi` (above the XY plane):
/// `O' = ρ (cos φ cos θ, cos φ sin θ, sin φ)`. In row-vector form the course composes
/// `[x' y' z' 1] = [x y z 1] A B C D` with
/// - `A`: translation of O to O' (last row `(-O'x, -O'y, -O'z, 1)`),
/// - `B`: rotation of the frame about Z1 so that -Y2 points horizontally from the eye towards
///   the Z axis (rows `(sin θ, cos θ, 0)`, `(-cos θ, sin θ, 0)`, `(0, 0, 1)`),
/// - `C`: rotation of the frame by `90° + φ` about X2, so that Z3 points at O
///   (rows `(1, 0, 0)`, `(0, -sin φ, -cos φ)`, `(0, cos φ, -sin φ)`),
/// - `D`: the handedness flip `X' = -X3` (rows `diag(-1, 1, 1)`).
///
/// The product (our matrix is its transpose) is the world → eye map
/// `x' = -x sin θ + y cos θ`,
/// `y' = -x cos θ sin φ - y sin θ sin φ + z cos φ`,
/// `z' = -x cos θ cos φ - y sin θ cos φ - z sin φ + ρ`,
/// so the origin lands at `(0, 0, ρ)` and the screen projection of the course is
/// `Xe = D x'/z'`, `Ye = D y'/z'` with `D` the eye-to-screen distance (left to the projection
/// module). The course's printed matrices lost their signs in extraction and its product keeps
/// the letters M N P in the last row; the signs and the last row `(0, 0, ρ, 1)` above were
/// rederived from the geometry described in the text (Z3 towards O, -Y2 crossing the Z axis).
/// Built in closed form, with the inverse by transposition.
///
/// `None` unless `rho > 0` and all inputs are finite. `phi = ±90°` is not degenerate here
/// (X' stays horizontal).
#[must_use]
pub fn observer(rho: f64, theta: f64, phi: f64) -> Option<Transform3> {
    if !(rho > 0.0 && rho.is_finite() && theta.is_finite() && phi.is_finite()) {
        return None;
    }
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    // Rows: the eye axes X', Y', Z' in world coordinates.
    let rows = DMat3::from_cols(
        DVec3::new(-st, ct, 0.0),
        DVec3::new(-sp * ct, -sp * st, cp),
        DVec3::new(-cp * ct, -cp * st, -sp),
    )
    .transpose();
    Some(Transform3::orthogonal(rows, DVec3::new(0.0, 0.0, rho)))
}

/// The course's observer transform as a world → view transform for our renderer: our world
/// (y up) is mapped to the course's axes by [`z_up_from_y_up`] with `target` as the course's
/// origin O, then [`observer`], then the course's left-handed eye frame (Z' forward) is turned
/// into our view space by `z = -Z'` (x and y unchanged).
///
/// In our world the eye is at `target + ρ (cos φ sin θ, sin φ, cos φ cos θ)`: `theta` is the
/// azimuth about +y, from +z towards +x, and `phi` the elevation above the xz plane; so
/// `observer_view(target, ρ, 0, 0)` looks at `target` from `target + ρ e_z`. The target lands on
/// the view's -z axis at distance ρ, and world +y appears up on screen for `|φ| < 90°`.
/// `None` as for [`observer`] or when `target` is not finite.
#[must_use]
pub fn observer_view(target: DVec3, rho: f64, theta: f64, phi: f64) -> Option<Transform3> {
    if !target.is_finite() {
        return None;
    }
    let eye_to_view = Transform3::orthogonal(
        DMat3::from_diagonal(DVec3::new(1.0, 1.0, -1.0)),
        DVec3::ZERO,
    );
    Some(
        Transform3::translation(-target)
            .then(z_up_from_y_up())
            .then(observer(rho, theta, phi)?)
            .then(eye_to_view),
    )
}

/// A PHIGS-style view (thesis Appendix A.5, camera file; Foley et al. §6.3-6.5).
///
/// - `vrp`: view reference point, origin of the view reference coordinates (VRC), world.
/// - `vpn`: view plane normal, world; `n = VPN / |VPN|` points from the view plane towards the
///   viewer.
/// - `vup`: view up vector, world; `u = (VUP × n) / |VUP × n|`, `v = n × u`.
/// - `prp`: projection reference point, in VRC `(u, v, n)`: the eye (centre of projection) of
///   a perspective view; for a parallel view, the direction of projection is from the PRP to the
///   window centre.
/// - `window`: `[umin, vmin, umax, vmax]` on the view plane `n = 0` (VENTANA_MUNDO).
/// - `front`, `back`: clipping planes `n = front` and `n = back` in VRC (PLANOS_DE_CORTE),
///   `front > back`.
/// - `parallel`: parallel (PARALELA) or perspective (PERSPECTIVA) projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhigsView {
    /// View reference point (world).
    pub vrp: DVec3,
    /// View plane normal (world), pointing towards the viewer.
    pub vpn: DVec3,
    /// View up vector (world).
    pub vup: DVec3,
    /// Projection reference point in view reference coordinates (u, v, n).
    pub prp: DVec3,
    /// Window `[umin, vmin, umax, vmax]` on the view plane, in (u, v).
    pub window: [f64; 4],
    /// Front clipping plane `n = front` (VRC).
    pub front: f64,
    /// Back clipping plane `n = back` (VRC).
    pub back: f64,
    /// `true` for a parallel projection, `false` for a perspective one.
    pub parallel: bool,
}

/// The view volume of a [`PhigsView`] in our view space (origin at the PRP, looking down -z), for
/// the projection module to build its matrix from.
///
/// View space is VRC translated by `-PRP`: `x = u - prp.u`, `y = v - prp.v`, `z = n - prp.n`.
/// The view plane is `z = -view_plane_distance`; the front and back planes are `z = -near` and
/// `z = -far`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewVolume {
    /// `true` for a parallel projection, `false` for a perspective one (eye at the origin).
    pub parallel: bool,
    /// The projection reference point in VRC (u, v, n), the origin of view space.
    pub prp: DVec3,
    /// The window `[umin, vmin, umax, vmax]` in view-plane (u, v) coordinates, as given.
    pub window: [f64; 4],
    /// Distance from the PRP to the view plane along -z: `prp.n` (> 0).
    pub view_plane_distance: f64,
    /// Distance from the PRP to the front plane along -z: `prp.n - front` (> 0 for perspective;
    /// may be ≤ 0 for a parallel view, whose volume can extend behind the PRP).
    pub near: f64,
    /// Distance from the PRP to the back plane along -z: `prp.n - back` (> `near`).
    pub far: f64,
}

impl ViewVolume {
    /// The window in view-space x, y on the view plane `z = -view_plane_distance`:
    /// `[umin - prp.u, vmin - prp.v, umax - prp.u, vmax - prp.v]`.
    #[must_use]
    pub fn window_in_view(&self) -> [f64; 4] {
        let [umin, vmin, umax, vmax] = self.window;
        [
            umin - self.prp.x,
            vmin - self.prp.y,
            umax - self.prp.x,
            vmax - self.prp.y,
        ]
    }

    /// The direction of projection in view space, from the PRP to the window centre CW:
    /// `DOP = CW - PRP = ((umin + umax)/2 - prp.u, (vmin + vmax)/2 - prp.v, -prp.n)`
    /// (Foley et al. §6.5). For a parallel view it is the direction of every projector (oblique
    /// when its x or y is nonzero); for a perspective view, the centre line of the view volume.
    #[must_use]
    pub fn direction_of_projection(&self) -> DVec3 {
        let [umin, vmin, umax, vmax] = self.window;
        DVec3::new(
            0.5 * (umin + umax) - self.prp.x,
            0.5 * (vmin + vmax) - self.prp.y,
            -self.prp.z,
        )
    }
}

impl PhigsView {
    /// The view reference frame: origin VRP, axes `u, v, n` with `n = VPN/|VPN|`,
    /// `u = (VUP × n)/|VUP × n|`, `v = n × u` ([`Frame::from_z_up`]). `None` when VPN or VUP is
    /// zero or not finite, VUP is parallel to VPN, or VRP is not finite.
    #[must_use]
    pub fn vrc_frame(&self) -> Option<Frame> {
        Frame::from_z_up(self.vrp, self.vpn, self.vup)
    }

    /// The view orientation transform, world → VRC `(u, v, n)`: translation of VRP to the origin,
    /// then the rotation with rows `u, v, n` (Foley et al. §6.5, steps 1-2). `None` as for
    /// [`Self::vrc_frame`].
    #[must_use]
    pub fn view_orientation(&self) -> Option<Transform3> {
        Some(self.vrc_frame()?.to_local())
    }

    /// World → view in our convention: the view orientation followed by translation by `-PRP`,
    /// so the PRP (eye) is at the origin. Because `n` points from the view plane towards the
    /// viewer, VRC already has our orientation (x = u right, y = v up, the camera looking down
    /// -n = -z); only the origin moves. `None` as for [`Self::vrc_frame`] or when PRP is not
    /// finite.
    #[must_use]
    pub fn view(&self) -> Option<Transform3> {
        if !self.prp.is_finite() {
            return None;
        }
        Some(
            self.view_orientation()?
                .then(Transform3::translation(-self.prp)),
        )
    }

    /// The view volume in view space (see [`ViewVolume`]): the window, the distances from the
    /// PRP to the view, front and back planes along -z, and the PRP. `None` unless everything is
    /// finite, `umin < umax`, `vmin < vmax`, `front > back`, the PRP lies on the viewer's side of
    /// the view plane (`prp.n > 0`), and, for a perspective view, in front of the front plane
    /// (`prp.n > front`, so `near > 0`).
    #[must_use]
    pub fn view_volume(&self) -> Option<ViewVolume> {
        let [umin, vmin, umax, vmax] = self.window;
        let d = self.prp.z;
        let volume = ViewVolume {
            parallel: self.parallel,
            prp: self.prp,
            window: self.window,
            view_plane_distance: d,
            near: d - self.front,
            far: d - self.back,
        };
        let finite = self.window.iter().all(|w| w.is_finite())
            && self.prp.is_finite()
            && self.front.is_finite()
            && self.back.is_finite();
        let valid = finite
            && umin < umax
            && vmin < vmax
            && self.front > self.back
            && d > 0.0
            && (self.parallel || volume.near > 0.0);
        valid.then_some(volume)
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_PI_2, PI};

    use glam::{DMat3, DMat4, DVec3, DVec4};
    use proptest::prelude::*;

    use super::{
        change_of_frame, look_at, observer, observer_view, z_up_from_y_up, Frame, PhigsView,
    };
    use crate::transform::testing::{
        angle, assert_mat4_near, assert_vec3_near, point3, rigid3, unit3,
    };
    use crate::transform::Transform3;

    const TOL: f64 = 1e-9;

    /// A random frame: the image of the world frame under a random rigid motion.
    fn frame() -> impl Strategy<Value = Frame> {
        rigid3().prop_map(|t| {
            let m = t.matrix();
            Frame::new(
                m.w_axis.truncate(),
                m.x_axis.truncate(),
                m.y_axis.truncate(),
                m.z_axis.truncate(),
            )
            .expect("a rotation's columns are orthonormal")
        })
    }

    /// Asserts the linear part of `t` is orthonormal with determinant `det`.
    fn assert_orthonormal(t: Transform3, det: f64) {
        let q = DMat3::from_mat4(t.matrix());
        assert_mat4_near(DMat4::from_mat3(q.transpose() * q), DMat4::IDENTITY, TOL);
        assert!(
            (q.determinant() - det).abs() <= TOL,
            "det {}",
            q.determinant()
        );
    }

    /// The matrix whose ROWS are `rows`, i.e. a course matrix written as printed.
    fn course4(rows: [[f64; 4]; 4]) -> DMat4 {
        DMat4::from_cols_array_2d(&rows).transpose()
    }

    /// A PHIGS view with random orientation and the thesis' window and clipping planes.
    fn phigs() -> impl Strategy<Value = PhigsView> {
        (point3(), unit3(), 0.1..10.0_f64, unit3(), point3()).prop_filter_map(
            "VUP parallel to VPN",
            |(vrp, n, len, vup, prp)| {
                (n.cross(vup).length() > 1e-3).then_some(PhigsView {
                    vrp,
                    vpn: n * len,
                    vup: vup * 3.0,
                    prp,
                    window: [-500.0, -300.0, 500.0, 700.0],
                    front: 0.0,
                    back: -8000.0,
                    parallel: false,
                })
            },
        )
    }

    proptest! {
        #[test]
        fn change_of_frame_round_trip(a in frame(), b in frame(), p in point3()) {
            assert_vec3_near(a.from_local().apply_point(a.to_local().apply_point(p)), p, TOL);
            // The local axes are the unit basis.
            assert_vec3_near(a.to_local().apply_point(a.origin()), DVec3::ZERO, TOL);
            assert_vec3_near(a.to_local().apply_point(a.origin() + a.y()), DVec3::Y, TOL);
            // A -> B: coordinates in B of the point with coordinates p in A.
            let a_to_b = change_of_frame(&a, &b);
            let world = a.from_local().apply_point(p);
            assert_vec3_near(a_to_b.apply_point(p), b.to_local().apply_point(world), TOL);
            assert_vec3_near(change_of_frame(&b, &a).apply_point(a_to_b.apply_point(p)), p, TOL);
            assert_mat4_near(
                a_to_b.inverse_matrix(),
                change_of_frame(&b, &a).matrix(),
                TOL,
            );
            assert_orthonormal(a_to_b, 1.0);
        }

        #[test]
        fn from_local_is_course_change_of_frame_matrix(f in frame()) {
            // Course VI.2.2 (written there in column form): P has columns a, b, c, V; P⁻¹ has
            // rows (a, -V·a), (b, -V·b), (c, -V·c).
            let (a, b, c, v) = (f.x(), f.y(), f.z(), f.origin());
            let p = course4([
                [a.x, b.x, c.x, v.x],
                [a.y, b.y, c.y, v.y],
                [a.z, b.z, c.z, v.z],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let p_inv = course4([
                [a.x, a.y, a.z, -v.dot(a)],
                [b.x, b.y, b.z, -v.dot(b)],
                [c.x, c.y, c.z, -v.dot(c)],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            assert_mat4_near(f.from_local().matrix(), p, 0.0);
            assert_mat4_near(f.to_local().matrix(), p_inv, TOL);
        }

        #[test]
        fn look_at_sends_eye_to_origin_and_target_to_negative_z(
            eye in point3(), target in point3(), up in unit3()
        ) {
            let dist = (target - eye).length();
            prop_assume!(dist > 1e-3);
            prop_assume!(((target - eye) / dist).cross(up).length() > 1e-3);
            let view = look_at(eye, target, up).unwrap();
            assert_vec3_near(view.apply_point(eye), DVec3::ZERO, TOL);
            assert_vec3_near(view.apply_point(target), DVec3::new(0.0, 0.0, -dist), TOL);
            let up_view = view.apply_vector(up);
            prop_assert!(up_view.x.abs() <= TOL && up_view.y > 0.0);
            assert_orthonormal(view, 1.0);
            // Independent implementation: glam's right-handed look-at.
            assert_mat4_near(view.matrix(), DMat4::look_at_rh(eye, target, up), TOL);
        }

        #[test]
        fn observer_puts_target_on_view_axis(
            target in point3(), rho in 0.1..1000.0_f64, theta in angle(), phi in -1.5..1.5_f64
        ) {
            let view = observer_view(target, rho, theta, phi).unwrap();
            assert_vec3_near(view.apply_point(target), DVec3::new(0.0, 0.0, -rho), TOL);
            let (st, ct) = theta.sin_cos();
            let (sp, cp) = phi.sin_cos();
            let eye = target + rho * DVec3::new(cp * st, sp, cp * ct);
            assert_vec3_near(view.inverse().apply_point(DVec3::ZERO), eye, TOL);
            assert_vec3_near(view.apply_point(eye), DVec3::ZERO, TOL);
            // World +y is up on screen; view space is right-handed.
            let up = view.apply_vector(DVec3::Y);
            prop_assert!(up.x.abs() <= TOL && up.y > 0.0);
            assert_orthonormal(view, 1.0);
            // The course's own eye frame: O at depth +rho on Z', indirect frame.
            let eye_frame = observer(rho, theta, phi).unwrap();
            assert_vec3_near(eye_frame.apply_point(DVec3::ZERO), DVec3::new(0.0, 0.0, rho), TOL);
            assert_orthonormal(eye_frame, -1.0);
        }

        #[test]
        fn observer_is_transpose_of_course_matrix(
            rho in 0.1..1000.0_f64, theta in angle(), phi in angle()
        ) {
            let (st, ct) = theta.sin_cos();
            let (sp, cp) = phi.sin_cos();
            let e = rho * DVec3::new(cp * ct, cp * st, sp);
            // Course VI.3.3.3, rows as printed (signs restored, see `observer`).
            let a = course4([
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [-e.x, -e.y, -e.z, 1.0],
            ]);
            let b = course4([
                [st, ct, 0.0, 0.0],
                [-ct, st, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let c = course4([
                [1.0, 0.0, 0.0, 0.0],
                [0.0, -sp, -cp, 0.0],
                [0.0, cp, -sp, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let d = course4([
                [-1.0, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            // The course's global matrix T = A B C D.
            let t = course4([
                [-st, -ct * sp, -ct * cp, 0.0],
                [ct, -st * sp, -st * cp, 0.0],
                [0.0, cp, -sp, 0.0],
                [0.0, 0.0, rho, 1.0],
            ]);
            assert_mat4_near(a * b * c * d, t, TOL * rho);
            let obs = observer(rho, theta, phi).unwrap();
            assert_mat4_near(obs.matrix(), t.transpose(), 0.0);
            // Our constructors for D^T C^T B^T A^T, composed in the reverse (application) order.
            let composed = Transform3::translation(-e)
                .then(Transform3::rotation_z(FRAC_PI_2 - theta))
                .then(Transform3::rotation_x(-(FRAC_PI_2 + phi)))
                .then(Transform3::scaling(DVec3::new(-1.0, 1.0, 1.0)).unwrap());
            assert_mat4_near(obs.matrix(), composed.matrix(), TOL * rho);
            assert_mat4_near(obs.inverse_matrix(), composed.inverse_matrix(), TOL * rho);
        }

        #[test]
        fn phigs_view_orientation_is_orthonormal(view in phigs()) {
            let orientation = view.view_orientation().unwrap();
            assert_orthonormal(orientation, 1.0);
            // VPN goes to +n, VUP into the (v, n) plane with positive v.
            let n = orientation.apply_vector(view.vpn);
            assert_vec3_near(n, DVec3::new(0.0, 0.0, view.vpn.length()), TOL);
            let up = orientation.apply_vector(view.vup);
            prop_assert!(up.x.abs() <= TOL && up.y > 0.0);
            let frame = view.vrc_frame().unwrap();
            prop_assert!(Frame::new(frame.origin(), frame.x(), frame.y(), frame.z()).is_some());
        }

        #[test]
        fn phigs_view_sends_vrp_to_origin(view in phigs()) {
            let orientation = view.view_orientation().unwrap();
            assert_vec3_near(orientation.apply_point(view.vrp), DVec3::ZERO, TOL);
            let world_view = view.view().unwrap();
            assert_vec3_near(world_view.apply_point(view.vrp), -view.prp, TOL);
            // The PRP (eye) is the origin of view space.
            let prp_world = orientation.inverse().apply_point(view.prp);
            assert_vec3_near(world_view.apply_point(prp_world), DVec3::ZERO, TOL);
        }

        #[test]
        fn phigs_view_agrees_with_look_at(
            eye in point3(), target in point3(), up in unit3()
        ) {
            let dist = (target - eye).length();
            prop_assume!(dist > 1e-3 && ((target - eye) / dist).cross(up).length() > 1e-3);
            // VRP at the target, VPN towards the eye, PRP on the n axis at the eye.
            let view = PhigsView {
                vrp: target,
                vpn: eye - target,
                vup: up,
                prp: DVec3::new(0.0, 0.0, dist),
                window: [-1.0, -1.0, 1.0, 1.0],
                front: 0.5 * dist,
                back: -dist,
                parallel: false,
            };
            let expected = look_at(eye, target, up).unwrap().matrix();
            assert_mat4_near(view.view().unwrap().matrix(), expected, TOL);
        }
    }

    #[test]
    fn thesis_camera_file_example() {
        // Thesis A.6 camera file: VRP 0,0,2000; VPN 0,0,1; VUP 0,1,0; PRP 0,0,1000;
        // VENTANA_MUNDO -500,-300,500,700; PERSPECTIVA; PLANOS_DE_CORTE 0,-8000.
        let view = PhigsView {
            vrp: DVec3::new(0.0, 0.0, 2000.0),
            vpn: DVec3::Z,
            vup: DVec3::Y,
            prp: DVec3::new(0.0, 0.0, 1000.0),
            window: [-500.0, -300.0, 500.0, 700.0],
            front: 0.0,
            back: -8000.0,
            parallel: false,
        };
        let expected = Transform3::translation(DVec3::new(0.0, 0.0, -3000.0));
        assert_mat4_near(view.view().unwrap().matrix(), expected.matrix(), 0.0);
        assert_mat4_near(
            view.view().unwrap().inverse_matrix(),
            expected.inverse_matrix(),
            0.0,
        );
        let volume = view.view_volume().unwrap();
        assert_eq!(volume.view_plane_distance, 1000.0);
        assert_eq!(volume.near, 1000.0);
        assert_eq!(volume.far, 9000.0);
        assert_eq!(volume.window_in_view(), [-500.0, -300.0, 500.0, 700.0]);
        assert_eq!(
            volume.direction_of_projection(),
            DVec3::new(0.0, 200.0, -1000.0)
        );
        // The world origin is 3000 in front of the eye.
        let origin = view.view().unwrap().apply_homogeneous(DVec4::W);
        assert_eq!(origin, DVec4::new(0.0, 0.0, -3000.0, 1.0));
    }

    #[test]
    fn observer_literal_examples() {
        // Eye on +z of our world at distance 5: the view is a translation by -5 along z.
        let view = observer_view(DVec3::ZERO, 5.0, 0.0, 0.0).unwrap();
        let expected = Transform3::translation(DVec3::new(0.0, 0.0, -5.0));
        assert_mat4_near(view.matrix(), expected.matrix(), 1e-15);
        // θ = 90°: the eye on +x, looking towards -x; world -z is to the right.
        let side = observer_view(DVec3::ZERO, 5.0, FRAC_PI_2, 0.0).unwrap();
        assert_vec3_near(
            side.apply_point(DVec3::new(5.0, 0.0, 0.0)),
            DVec3::ZERO,
            1e-15,
        );
        assert_vec3_near(side.apply_vector(-DVec3::Z), DVec3::X, 1e-15);
        // Looking straight down (φ = 90°) is not degenerate.
        let down = observer_view(DVec3::ONE, 2.0, 0.3, FRAC_PI_2).unwrap();
        assert_vec3_near(
            down.apply_point(DVec3::ONE),
            DVec3::new(0.0, 0.0, -2.0),
            1e-15,
        );
        // The axis change: our (x, y, z) is the course's (z, x, y).
        let p = z_up_from_y_up().apply_point(DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(p, DVec3::new(3.0, 1.0, 2.0));
        // Course frame, θ = 0, φ = 0: eye at (ρ, 0, 0), X' = +Y, Y' = +Z.
        let eye_frame = observer(4.0, 0.0, 0.0).unwrap();
        assert_vec3_near(eye_frame.apply_vector(DVec3::Y), DVec3::X, 1e-15);
        assert_vec3_near(eye_frame.apply_vector(DVec3::Z), DVec3::Y, 1e-15);
        assert_vec3_near(
            eye_frame.apply_point(DVec3::new(4.0, 0.0, 0.0)),
            DVec3::ZERO,
            1e-15,
        );
        let behind = observer_view(DVec3::ZERO, 1.0, PI, 0.0).unwrap();
        assert_vec3_near(
            behind.apply_vector(DVec3::Z),
            DVec3::new(0.0, 0.0, -1.0),
            1e-15,
        );
    }

    #[test]
    fn degenerate_views_are_none() {
        let (o, y) = (DVec3::ZERO, DVec3::Y);
        assert!(look_at(DVec3::ONE, DVec3::ONE, y).is_none());
        assert!(look_at(o, DVec3::new(0.0, 3.0, 0.0), y).is_none());
        assert!(look_at(o, DVec3::Z, DVec3::ZERO).is_none());
        assert!(look_at(o, DVec3::Z, DVec3::NAN).is_none());
        assert!(look_at(DVec3::NAN, DVec3::Z, y).is_none());
        assert!(look_at(o, DVec3::new(f64::INFINITY, 0.0, 0.0), y).is_none());
        for rho in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(observer(rho, 0.0, 0.0).is_none());
        }
        assert!(observer(1.0, f64::NAN, 0.0).is_none());
        assert!(observer_view(DVec3::NAN, 1.0, 0.0, 0.0).is_none());
        // Frame validation: not unit, not orthogonal, left-handed, non-finite origin.
        assert!(Frame::new(o, DVec3::X * 2.0, y, DVec3::Z).is_none());
        assert!(Frame::new(o, DVec3::X, DVec3::new(0.1, 1.0, 0.0), DVec3::Z).is_none());
        assert!(Frame::new(o, DVec3::X, y, -DVec3::Z).is_none());
        assert!(Frame::new(DVec3::NAN, DVec3::X, y, DVec3::Z).is_none());
        assert!(Frame::new(o, DVec3::X, y, DVec3::Z) == Some(Frame::WORLD));
    }

    #[test]
    fn degenerate_phigs_views_are_none() {
        let good = PhigsView {
            vrp: DVec3::ZERO,
            vpn: DVec3::Z,
            vup: DVec3::Y,
            prp: DVec3::new(0.0, 0.0, 10.0),
            window: [-1.0, -1.0, 1.0, 1.0],
            front: 1.0,
            back: -10.0,
            parallel: false,
        };
        assert!(good.view().is_some() && good.view_volume().is_some());
        let bad_views = [
            PhigsView {
                vpn: DVec3::ZERO,
                ..good
            },
            PhigsView {
                vup: DVec3::Z * -2.0,
                ..good
            },
            PhigsView {
                vup: DVec3::ZERO,
                ..good
            },
            PhigsView {
                vrp: DVec3::NAN,
                ..good
            },
            PhigsView {
                prp: DVec3::new(0.0, f64::NAN, 1.0),
                ..good
            },
        ];
        for view in bad_views {
            assert!(view.view().is_none(), "{view:?}");
        }
        let bad_volumes = [
            PhigsView {
                window: [1.0, -1.0, 1.0, 1.0],
                ..good
            },
            PhigsView {
                window: [-1.0, 2.0, 1.0, 1.0],
                ..good
            },
            PhigsView {
                window: [-1.0, -1.0, f64::NAN, 1.0],
                ..good
            },
            PhigsView {
                front: -10.0,
                ..good
            },
            PhigsView {
                back: f64::NEG_INFINITY,
                ..good
            },
            PhigsView {
                prp: DVec3::new(0.0, 0.0, 1.0),
                ..good
            },
            PhigsView {
                prp: DVec3::new(0.0, 0.0, -5.0),
                parallel: true,
                ..good
            },
        ];
        for view in bad_volumes {
            assert!(view.view_volume().is_none(), "{view:?}");
        }
        // A parallel view may have its PRP between the clipping planes.
        let parallel = PhigsView {
            prp: DVec3::new(0.0, 0.0, 0.5),
            parallel: true,
            ..good
        };
        let volume = parallel.view_volume().unwrap();
        assert_eq!((volume.near, volume.far), (-0.5, 10.5));
    }
}
