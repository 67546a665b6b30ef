//! Projections of the course (Course VI.3) as 4x4 matrices into Vulkan clip space, and the
//! fence-to-window (window-to-viewport) mapping of Course VII.7.
//!
//! Conventions (DESIGN §2). Matrices act on column vectors (`M * v`); the course writes row
//! vectors (`P' = P * T`), so each matrix here is the transpose of the course's. View space is
//! right-handed: the eye at the origin, x right, y up, looking down -z. Clip space is Vulkan's:
//! after the division by w, x and y lie in [-1, 1] with x to the right and y DOWN (view +y goes
//! to clip -y, the top of the image), and depth z/w lies in [0, 1] with the near plane at 0 and
//! the far plane at 1. In homogeneous form the clip volume is `-w <= x, y <= w`, `0 <= z <= w`:
//! the course's normalised truncated pyramid `X = ±Z, Y = ±Z` (Course VII.6.2) with w as its Z.
//!
//! The course's observer frame (Course VI.3.3.3) is left-handed with Z' pointing into the
//! scene; it relates to our view space by `(Xo, Yo, Zo) = (x, y, -z)`. The course projects onto
//! a plane and drops the depth; here every projection keeps a depth for the z-buffer, so the
//! parallel ones take a [`ViewBox`] and the perspective ones a near and a far plane.
//!
//! The course text is an extracted PDF whose matrices are partly garbled. The perspective
//! matrix, the oblique matrix and the axonometric angles below are derived from the readable
//! text (`Xe = D·Xo/Zo`, "rotation about y by φ then about x by θ", "reduced by the rate of 1 /
//! 1/2") and the standard literature (D. F. Rogers and J. A. Adams, *Mathematical Elements for
//! Computer Graphics*, 2nd ed., §3-6 to §3-12; Foley et al., *Computer Graphics*, §6.4).

use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};
use std::f64::consts::{FRAC_PI_4, PI};

/// Why a projection or a window mapping could not be built. No constructor of this module
/// returns a matrix with a NaN or infinite entry: it returns one of these instead.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ProjectionError {
    /// A parameter is NaN or infinite.
    #[error("projection parameter `{name}` must be finite, got {value}")]
    NotFinite {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A parameter that must be strictly positive is not (perspective near plane, aspect
    /// ratio, screen distance, window half-size, image size).
    #[error("projection parameter `{name}` must be > 0, got {value}")]
    NotPositive {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The vertical field of view is outside the open interval (0, π).
    #[error("vertical field of view must lie in (0, pi) radians, got {0}")]
    FieldOfView(f64),
    /// An interval that must satisfy `min < max` does not (window side, depth range).
    #[error("{what} [{min}, {max}] is empty or reversed")]
    EmptyInterval {
        /// Which interval.
        what: &'static str,
        /// Its lower end.
        min: f64,
        /// Its upper end.
        max: f64,
    },
    /// A side of a 2D window or viewport has zero length.
    #[error("{what} [{min}, {max}] has zero extent")]
    ZeroExtent {
        /// Which side.
        what: &'static str,
        /// Its first end.
        min: f64,
        /// Its second end.
        max: f64,
    },
    /// The dimetric foreshortening ratio is outside [0, 1].
    #[error("dimetric foreshortening ratio must lie in [0, 1], got {0}")]
    DimetricRatio(f64),
    /// The oblique receding ratio is negative.
    #[error("oblique receding ratio must be >= 0, got {0}")]
    ObliqueRatio(f64),
    /// The parameters are valid but so extreme that the matrix would overflow or degenerate in
    /// f64 (a window of width 1e-320, a depth range of 1e308...).
    #[error("projection parameters out of f64 range: the matrix would overflow or degenerate")]
    NotRepresentable,
}

/// Foreshortening ratio of the receding axis in the cavalier projection (Course VI.3.2.4).
pub const CAVALIER_RATIO: f64 = 1.0;

/// Foreshortening ratio of the receding axis in the cabinet projection (Course VI.3.2.4).
pub const CABINET_RATIO: f64 = 0.5;

/// Isometric rotation about y, φ = 45° (Course VI.3.2.3; Rogers & Adams §3-9).
pub const ISOMETRIC_PHI: f64 = FRAC_PI_4;

/// Isometric rotation about x, θ = arcsin(1/√3) = arctan(1/√2) ≈ 35.264° (Course VI.3.2.3):
/// the angle for which `sin²θ = 1/3`, so all three axes are foreshortened by √(2/3) ≈ 0.8165.
pub const ISOMETRIC_THETA: f64 = 0.615_479_708_670_387_3;

/// A rectangular view volume of a parallel projection, in view space: `left <= x <= right`,
/// `bottom <= y <= top`, `-far <= z <= -near` (`near` and `far` are distances along the view
/// direction -z, and may be negative or zero since a parallel projection has no eye). This is
/// the course's parallelepiped vision volume (Course VII.6, VII.6.1.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewBox {
    /// Smallest view-space x.
    pub left: f64,
    /// Largest view-space x.
    pub right: f64,
    /// Smallest view-space y.
    pub bottom: f64,
    /// Largest view-space y.
    pub top: f64,
    /// Distance of the front plane along -z (the plane `z = -near`).
    pub near: f64,
    /// Distance of the back plane along -z (the plane `z = -far`).
    pub far: f64,
}

impl ViewBox {
    /// The box `[-half_width, half_width] x [-half_height, half_height]` between the planes
    /// `z = -near` and `z = -far`.
    #[must_use]
    pub fn centered(half_width: f64, half_height: f64, near: f64, far: f64) -> Self {
        Self {
            left: -half_width,
            right: half_width,
            bottom: -half_height,
            top: half_height,
            near,
            far,
        }
    }

    /// The cube `[-half_extent, half_extent]³` centred on the view-space origin (near =
    /// `-half_extent`, far = `half_extent`): frames an object of that radius at the origin.
    #[must_use]
    pub fn cube(half_extent: f64) -> Self {
        Self::centered(half_extent, half_extent, -half_extent, half_extent)
    }

    /// The eight corners in view space. Corner `i` has bit 0 set for `right` (else `left`),
    /// bit 1 for `top` (else `bottom`) and bit 2 for the far plane (else the near plane); a
    /// parallel projection built on this box sends it to clip `(±1, ∓1, 0 or 1)` accordingly.
    #[must_use]
    pub fn corners(self) -> [DVec3; 8] {
        std::array::from_fn(|i| {
            DVec3::new(
                if i & 1 == 0 { self.left } else { self.right },
                if i & 2 == 0 { self.bottom } else { self.top },
                if i & 4 == 0 { -self.near } else { -self.far },
            )
        })
    }
}

/// `value` if it is finite.
fn finite(name: &'static str, value: f64) -> Result<f64, ProjectionError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ProjectionError::NotFinite { name, value })
    }
}

/// `value` if it is finite and > 0.
fn positive(name: &'static str, value: f64) -> Result<f64, ProjectionError> {
    if finite(name, value)? > 0.0 {
        Ok(value)
    } else {
        Err(ProjectionError::NotPositive { name, value })
    }
}

/// `max - min` of an interval already known to be ordered, or `NotRepresentable` when rounding
/// made it infinite or zero.
fn span(min: f64, max: f64) -> Result<f64, ProjectionError> {
    let s = max - min;
    if s.is_finite() && s > 0.0 {
        Ok(s)
    } else {
        Err(ProjectionError::NotRepresentable)
    }
}

/// `max - min` of a finite interval with `min < max`.
fn interval(what: &'static str, min: f64, max: f64) -> Result<f64, ProjectionError> {
    finite(what, min)?;
    finite(what, max)?;
    if min < max {
        span(min, max)
    } else {
        Err(ProjectionError::EmptyInterval { what, min, max })
    }
}

/// `max - min` (of either sign) of a finite 2D window side of nonzero length.
fn extent(what: &'static str, min: f64, max: f64) -> Result<f64, ProjectionError> {
    finite(what, min)?;
    finite(what, max)?;
    if min == max {
        return Err(ProjectionError::ZeroExtent { what, min, max });
    }
    let s = max - min;
    if s.is_finite() {
        Ok(s)
    } else {
        Err(ProjectionError::NotRepresentable)
    }
}

/// Validates a perspective depth range: `0 < near < far`, both finite.
fn perspective_depth(near: f64, far: f64) -> Result<(), ProjectionError> {
    positive("near", near)?;
    interval("depth range (near, far)", near, far).map(drop)
}

/// `m` if every entry is finite.
fn checked4(m: DMat4) -> Result<DMat4, ProjectionError> {
    if m.is_finite() {
        Ok(m)
    } else {
        Err(ProjectionError::NotRepresentable)
    }
}

/// `m` if every entry is finite.
fn checked3(m: DMat3) -> Result<DMat3, ProjectionError> {
    if m.is_finite() {
        Ok(m)
    } else {
        Err(ProjectionError::NotRepresentable)
    }
}

/// The perspective whose window is `[l, r] x [b, t]` on the plane at unit distance (slopes
/// x/(-z) and y/(-z) of the frustum's side planes); `near`, `far` already validated.
fn perspective_from_slopes(
    l: f64,
    r: f64,
    b: f64,
    t: f64,
    near: f64,
    far: f64,
) -> Result<DMat4, ProjectionError> {
    let (w, h) = (span(l, r)?, span(b, t)?);
    let depth = far / (near - far);
    checked4(DMat4::from_cols(
        DVec4::new(2.0 / w, 0.0, 0.0, 0.0),
        DVec4::new(0.0, -2.0 / h, 0.0, 0.0),
        DVec4::new((r + l) / w, -(t + b) / h, depth, -1.0),
        DVec4::new(0.0, 0.0, near * depth, 0.0),
    ))
}

/// General (off-axis) perspective frustum: the eye at the origin, the window
/// `[left, right] x [bottom, top]` on the near plane `z = -near`, the far plane `z = -far`
/// (glFrustum's parameters, Vulkan's clip space). This is what a PHIGS camera needs when the
/// projection reference point is off the window's centre (Course VII.6.1.2, thesis App. A).
///
/// With `w = right - left`, `h = top - bottom`, `n = near`, `f = far`:
///
/// ```text
/// | 2n/w   0       (r+l)/w    0        |      x_ndc = (2n·x/(-z) - (r+l)) / w
/// | 0     -2n/h   -(t+b)/h    0        |      y_ndc = -(2n·y/(-z) - (t+b)) / h
/// | 0      0       f/(n-f)    n·f/(n-f)|      z_ndc = f/(f-n) · (1 - n/(-z))
/// | 0      0      -1          0        |      w     = -z
/// ```
///
/// Errors: `near <= 0`, `far <= near`, `left >= right`, `bottom >= top`, a non-finite input.
pub fn frustum(
    left: f64,
    right: f64,
    bottom: f64,
    top: f64,
    near: f64,
    far: f64,
) -> Result<DMat4, ProjectionError> {
    interval("window x (left, right)", left, right)?;
    interval("window y (bottom, top)", bottom, top)?;
    perspective_depth(near, far)?;
    perspective_from_slopes(
        left / near,
        right / near,
        bottom / near,
        top / near,
        near,
        far,
    )
}

/// Largest `tan(fov / 2)` of a perspective camera the renderers accept; its inverse `2^-10` is
/// the smallest. At the smallest and the largest image height ([`crate::scene::MAX_IMAGE_SIDE`]
/// = `2^14` rows) the ray tracer's per-pixel ray step `2 tan(fov / 2) / height` is still
/// `>= 2^-23`, so adjacent primary rays differ in f32; the upper bound keeps `1 / tan(fov / 2)`
/// (the z-buffer's scale and a ray's forward part) as far from zero (docs/scene-format.md,
/// "Accepted ranges").
pub const MAX_TAN_HALF_FOV: f64 = 1024.0;

/// Whether a perspective's `tan(fov / 2)` (vertical half-extent over distance) lies in
/// `[1 / MAX_TAN_HALF_FOV, MAX_TAN_HALF_FOV]`.
#[must_use]
pub fn tan_half_fov_in_range(tan_half: f64) -> bool {
    (1.0 / MAX_TAN_HALF_FOV..=MAX_TAN_HALF_FOV).contains(&tan_half)
}

/// Symmetric perspective from a vertical field of view `fov_y` (radians, in (0, π)) and an
/// aspect ratio `aspect = width / height`: the frustum with `top = near·tan(fov_y/2)` and
/// `right = aspect·top` (Course VII.6.1.2, where the pyramid of vision's side planes are
/// `X = ±Z·tan(fov/2)`). Equals glam's `DMat4::perspective_rh` followed by a y flip.
///
/// Errors: `fov_y` outside (0, π), `aspect <= 0`, `near <= 0`, `far <= near`, non-finite input.
pub fn perspective_fov(
    fov_y: f64,
    aspect: f64,
    near: f64,
    far: f64,
) -> Result<DMat4, ProjectionError> {
    if finite("fov_y", fov_y)? <= 0.0 || fov_y >= PI {
        return Err(ProjectionError::FieldOfView(fov_y));
    }
    positive("aspect", aspect)?;
    perspective_depth(near, far)?;
    let t = (0.5 * fov_y).tan();
    let r = aspect * t;
    perspective_from_slopes(-r, r, -t, t, near, far)
}

/// The course's perspective with screen distance D (Course VI.3.3.3, step 5): the centre of
/// projection at the eye, the screen plane at distance `d` in front of it, and the screen window
/// `[-half_width, half_width] x [-half_height, half_height]` on that plane mapped to the clip
/// square; `near` and `far` only set the depth.
///
/// The course projects an observer point `(Xo, Yo, Zo)` (left-handed, Zo into the scene) to the
/// screen point `Xe = D·Xo/Zo`, `Ye = D·Yo/Zo`. Its row-vector matrix (written out from that
/// formula, as in Rogers & Adams §3-13; the extracted text only keeps the formula) is
///
/// ```text
///                    | 1  0  0  0   |
///   [Xo Yo Zo 1]  ·  | 0  1  0  0   |  =  [Xo  Yo  Zo  Zo/D]  ~  (D·Xo/Zo, D·Yo/Zo, D)
///                    | 0  0  1  1/D |
///                    | 0  0  0  0   |
/// ```
///
/// Ours is that matrix transposed, scaled by D (a homogeneous scale changes nothing), applied
/// to `(Xo, Yo, Zo) = (x, y, -z)`, with its third row (the constant depth D) replaced by the
/// z-buffer depth, and followed by the window's scale `x_ndc = Xe/half_width`,
/// `y_ndc = -Ye/half_height`:
///
/// ```text
/// | D/a   0     0          0        |     a = half_width, b = half_height,
/// | 0    -D/b   0          0        |     n = near, f = far,
/// | 0     0     f/(n-f)    n·f/(n-f)|     w = Zo = -z.
/// | 0     0    -1          0        |
/// ```
///
/// It is [`frustum`] with the window scaled onto the near plane by `near/d`.
///
/// Errors: `d`, `half_width` or `half_height` `<= 0`, `near <= 0`, `far <= near`, non-finite.
pub fn perspective_screen_distance(
    d: f64,
    half_width: f64,
    half_height: f64,
    near: f64,
    far: f64,
) -> Result<DMat4, ProjectionError> {
    positive("d", d)?;
    positive("half_width", half_width)?;
    positive("half_height", half_height)?;
    perspective_depth(near, far)?;
    let (sx, sy) = (half_width / d, half_height / d);
    perspective_from_slopes(-sx, sx, -sy, sy, near, far)
}

/// Orthographic (parallel, direction of projection -z) projection of the box
/// `[left, right] x [bottom, top] x [-far, -near]` onto the clip cube (Course VI.3.2.3 and the
/// parallelepiped vision volume of Course VII.6.1.1). `near` may be zero or negative (a
/// parallel projection has no eye); only `near < far` is required.
///
/// ```text
/// | 2/w   0     0       -(r+l)/w |     w = right - left, h = top - bottom,
/// | 0    -2/h   0        (t+b)/h |     dz = far - near
/// | 0     0    -1/dz    -n/dz    |
/// | 0     0     0        1       |
/// ```
///
/// Equals glam's `DMat4::orthographic_rh` followed by a y flip.
///
/// Errors: `left >= right`, `bottom >= top`, `near >= far`, non-finite input.
pub fn orthographic(
    left: f64,
    right: f64,
    bottom: f64,
    top: f64,
    near: f64,
    far: f64,
) -> Result<DMat4, ProjectionError> {
    let w = interval("window x (left, right)", left, right)?;
    let h = interval("window y (bottom, top)", bottom, top)?;
    let dz = interval("depth range (near, far)", near, far)?;
    checked4(DMat4::from_cols(
        DVec4::new(2.0 / w, 0.0, 0.0, 0.0),
        DVec4::new(0.0, -2.0 / h, 0.0, 0.0),
        DVec4::new(0.0, 0.0, -1.0 / dz, 0.0),
        DVec4::new(-(right + left) / w, (top + bottom) / h, -near / dz, 1.0),
    ))
}

/// `orthographic(view_box) * view`: a parallel projection whose view transform is `view`.
fn parallel(view_box: ViewBox, view: DMat4) -> Result<DMat4, ProjectionError> {
    let ViewBox {
        left,
        right,
        bottom,
        top,
        near,
        far,
    } = view_box;
    checked4(orthographic(left, right, bottom, top, near, far)? * view)
}

/// The three principal orthographic views (Course VI.3.2.3, "orthogonal projection"): each
/// drops one world axis. World space is y up (DESIGN §2); the names follow multiview drawing
/// in that world (third-angle arrangement), the camera at the world origin.
///
/// The course's three matrices are the coordinate-plane projections
/// `front: (x, y, z) -> (x, y)`, `top: (x, y, z) -> (y, z)` (drops x), `side: (x, y, z) ->
/// (x, z)` (drops y); its naming of the last two does not fit a y-up (nor a z-up) world, so
/// only `Front` coincides with the course's matrix; `Top` drops y and `Side` drops x.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OrthoView {
    /// Looks along world -z (from +z); drops z. Image: world +x to the right, +y up. Equals the
    /// course's front view `(x, y, z) -> (x, y)`.
    Front,
    /// Looks down along world -y (from above); drops y. Image: world +x to the right, world -z
    /// up (the back of the object at the top of the image, its front toward the front view).
    Top,
    /// Right side view: looks along world -x (from +x); drops x. Image: world -z to the right,
    /// +y up.
    Side,
}

impl OrthoView {
    /// World direction the camera looks along (the direction of projection).
    #[must_use]
    pub fn view_direction(self) -> DVec3 {
        match self {
            Self::Front => DVec3::NEG_Z,
            Self::Top => DVec3::NEG_Y,
            Self::Side => DVec3::NEG_X,
        }
    }

    /// World-to-view rotation: its rows are the view axes in world coordinates
    /// (Front: identity; Top: x_v = +x, y_v = -z, z_v = +y, the rotation by +90° about x;
    /// Side: x_v = -z, y_v = +y, z_v = +x, the rotation by -90° about y). Entries are exact.
    #[must_use]
    pub fn view_rotation(self) -> DMat4 {
        match self {
            Self::Front => DMat4::IDENTITY,
            Self::Top => DMat4::from_cols(DVec4::X, DVec4::Z, DVec4::NEG_Y, DVec4::W),
            Self::Side => DMat4::from_cols(DVec4::Z, DVec4::Y, DVec4::NEG_X, DVec4::W),
        }
    }
}

/// World-to-clip matrix of a principal orthographic view: `orthographic(view_box) *
/// view.view_rotation()`. `view_box` is in the view's space (x right and y up on the image,
/// depth along [`OrthoView::view_direction`]); e.g. `ViewBox::cube(h)` frames the world cube
/// `[-h, h]³` for every view.
///
/// Errors: those of [`orthographic`].
pub fn orthographic_view(view: OrthoView, view_box: ViewBox) -> Result<DMat4, ProjectionError> {
    parallel(view_box, view.view_rotation())
}

/// Axonometric world-to-view rotation (Course VI.3.2.3; Rogers & Adams §3-9): rotate about y by
/// `phi`, then about x by `theta`, then project along -z: `R = R_x(theta) * R_y(phi)`
/// (course row form `[T] = [R_y(φ)]·[R_x(θ)]`). The unit axes project onto the view plane with
/// lengths
///
/// ```text
/// f_x² = cos²φ + sin²φ·sin²θ,    f_y² = cos²θ,    f_z² = sin²φ + cos²φ·sin²θ.
/// ```
///
/// With `phi, theta > 0` the camera looks from the world direction
/// `(-sinφ·cosθ, sinθ, cosφ·cosθ)` (above, in front, to the left); `phi < 0` moves it to the
/// right. NaN angles give a NaN matrix; the world-to-clip constructors reject them.
#[must_use]
pub fn axonometric_rotation(phi: f64, theta: f64) -> DMat4 {
    DMat4::from_rotation_x(theta) * DMat4::from_rotation_y(phi)
}

/// Foreshortening ratios `[f_x, f_y, f_z]`: the lengths of the images of the unit world x, y,
/// z axes on the view plane (drop view z) under the linear part of a world-to-view map `m`,
/// e.g. [`axonometric_rotation`] or [`oblique_shear`] (Course VI.3.2.3). For a full
/// world-to-clip matrix the result is in clip units, which are not lengths unless the view box
/// is a square of side 2.
#[must_use]
pub fn foreshortening(m: DMat4) -> [f64; 3] {
    [m.x_axis, m.y_axis, m.z_axis].map(|c| DVec2::new(c.x, c.y).length())
}

/// Trimetric (general axonometric) world-to-clip matrix: `orthographic(view_box) *
/// axonometric_rotation(phi, theta)` (Course VI.3.2.3). In general the three axes are
/// foreshortened differently; special angles give the dimetric and isometric cases.
///
/// Errors: non-finite angles, those of [`orthographic`].
pub fn trimetric(phi: f64, theta: f64, view_box: ViewBox) -> Result<DMat4, ProjectionError> {
    finite("phi", phi)?;
    finite("theta", theta)?;
    parallel(view_box, axonometric_rotation(phi, theta))
}

/// Isometric world-to-clip matrix: [`trimetric`] with φ = 45°, θ = 35.264° (the three axes
/// foreshortened equally, by √(2/3)) (Course VI.3.2.3). The camera looks from the world
/// direction (-1, 1, 1); use `trimetric(-ISOMETRIC_PHI, ISOMETRIC_THETA, ..)` for (1, 1, 1).
///
/// Errors: those of [`orthographic`].
pub fn isometric(view_box: ViewBox) -> Result<DMat4, ProjectionError> {
    trimetric(ISOMETRIC_PHI, ISOMETRIC_THETA, view_box)
}

/// Angles `(phi, theta)` of the dimetric projection in which the world z axis is foreshortened
/// to `ratio` and the x and y axes are foreshortened equally, to `√(1 - ratio²/2)` (Rogers &
/// Adams §3-9, derived from the foreshortening formulas of [`axonometric_rotation`] with
/// `f_x = f_y`, `f_z = ratio`):
///
/// ```text
/// θ = arcsin(ratio / √2),      φ = arcsin(ratio / √(2 - ratio²)).
/// ```
///
/// `ratio = √(2/3)` is the isometric case; `ratio = 1/2` gives θ ≈ 20.705°, φ ≈ 22.208°;
/// `ratio = 0` the front view.
///
/// Errors: `ratio` outside [0, 1] (beyond 1, `sin φ > 1`), NaN.
pub fn dimetric_angles(ratio: f64) -> Result<(f64, f64), ProjectionError> {
    if !(0.0..=1.0).contains(&ratio) {
        return Err(ProjectionError::DimetricRatio(ratio));
    }
    let theta = (ratio / std::f64::consts::SQRT_2).asin();
    let phi = (ratio / (2.0 - ratio * ratio).sqrt()).asin();
    Ok((phi, theta))
}

/// Dimetric world-to-clip matrix: [`trimetric`] with the angles of [`dimetric_angles`]: world
/// x and y foreshortened equally, world z to `ratio` (Course VI.3.2.3).
///
/// Errors: `ratio` outside [0, 1], those of [`orthographic`].
pub fn dimetric(ratio: f64, view_box: ViewBox) -> Result<DMat4, ProjectionError> {
    let (phi, theta) = dimetric_angles(ratio)?;
    trimetric(phi, theta, view_box)
}

/// View-space shear of the oblique projection (Course VI.3.2.4): the receding axis is view z;
/// a point at depth `-z` behind the view plane `z = 0` moves by `ratio·(-z)` in the direction
/// `alpha` (radians, counter-clockwise from image right toward image up):
///
/// ```text
/// x' = x - ratio·z·cos α,    y' = y - ratio·z·sin α,    z' = z.
/// ```
///
/// In the course's observer frame (Zo = -z, into the scene) this is the classical row-vector
/// matrix (Rogers & Adams §3-10, Foley et al. §6.4; the extracted course text lost it):
///
/// ```text
///                    | 1        0        0  0 |
///   [Xo Yo Zo 1]  ·  | 0        1        0  0 |  =  [Xo + l·Zo·cos α,  Yo + l·Zo·sin α,  0,  1]
///                    | l·cos α  l·sin α  0  0 |
///                    | 0        0        0  1 |
/// ```
///
/// with `l = ratio` (keeping Zo instead of 0 for the depth). The projection rays make the angle
/// `arctan(1/ratio)` with the view plane: 45° for cavalier (ratio 1), 63.43° for cabinet (1/2).
#[must_use]
pub fn oblique_shear(alpha: f64, ratio: f64) -> DMat4 {
    let (s, c) = alpha.sin_cos();
    DMat4::from_cols(
        DVec4::X,
        DVec4::Y,
        DVec4::new(-ratio * c, -ratio * s, 1.0, 0.0),
        DVec4::W,
    )
}

/// Oblique world-to-clip matrix: `orthographic(view_box) * oblique_shear(alpha, ratio)`
/// (Course VI.3.2.4). World space is the view space of a front view (camera at the origin
/// looking down -z). `view_box` bounds the sheared points, so the volume it frames in the
/// world is the parallelepiped `oblique_shear(alpha, ratio)⁻¹(view_box)`; depth is unchanged.
///
/// Errors: non-finite `alpha`, `ratio < 0` or non-finite, those of [`orthographic`].
pub fn oblique(alpha: f64, ratio: f64, view_box: ViewBox) -> Result<DMat4, ProjectionError> {
    finite("alpha", alpha)?;
    if finite("ratio", ratio)? < 0.0 {
        return Err(ProjectionError::ObliqueRatio(ratio));
    }
    parallel(view_box, oblique_shear(alpha, ratio))
}

/// Cavalier projection: [`oblique`] with ratio 1; receding lines keep their length
/// (Course VI.3.2.4). The course draws them at `alpha` = 30° or 45°.
///
/// Errors: those of [`oblique`].
pub fn cavalier(alpha: f64, view_box: ViewBox) -> Result<DMat4, ProjectionError> {
    oblique(alpha, CAVALIER_RATIO, view_box)
}

/// Cabinet projection: [`oblique`] with ratio 1/2; receding lines are halved
/// (Course VI.3.2.4).
///
/// Errors: those of [`oblique`].
pub fn cabinet(alpha: f64, view_box: ViewBox) -> Result<DMat4, ProjectionError> {
    oblique(alpha, CABINET_RATIO, view_box)
}

/// Fence-to-window transformation (Course VII.7.1) as a 2D homogeneous matrix (acting on
/// `(x, y, 1)`). The course's fence (*clôture*, the user-space rectangle) is `window` and its
/// window (*fenêtre*, the screen rectangle) is `viewport`, both `[xmin, ymin, xmax, ymax]`:
///
/// ```text
/// X = (Xc - Xmin_c)·(Xmax_f - Xmin_f)/(Xmax_c - Xmin_c) + Xmin_f      (and the same for Y)
///
/// | sx  0   vx0 - wx0·sx |      sx = (vx1 - vx0)/(wx1 - wx0)
/// | 0   sy  vy0 - wy0·sy |      sy = (vy1 - vy0)/(wy1 - wy0)
/// | 0   0   1            |
/// ```
///
/// (the translation by -min of the fence, the scaling, the translation by the window's min).
/// A rectangle given with `min > max` on a side flips that side; see [`window_to_pixels`].
///
/// Errors: a zero-size side of either rectangle (the map would have no inverse), non-finite.
pub fn window_to_viewport(window: [f64; 4], viewport: [f64; 4]) -> Result<DMat3, ProjectionError> {
    let [wx0, wy0, wx1, wy1] = window;
    let [vx0, vy0, vx1, vy1] = viewport;
    let sx = extent("viewport x", vx0, vx1)? / extent("window x", wx0, wx1)?;
    let sy = extent("viewport y", vy0, vy1)? / extent("window y", wy0, wy1)?;
    if sx == 0.0 || sy == 0.0 {
        return Err(ProjectionError::NotRepresentable);
    }
    checked3(DMat3::from_cols(
        DVec3::new(sx, 0.0, 0.0),
        DVec3::new(0.0, sy, 0.0),
        DVec3::new(vx0 - wx0 * sx, vy0 - wy0 * sy, 1.0),
    ))
}

/// Inverse of [`window_to_viewport`] with the same arguments: viewport (screen) points back to
/// window (user) points (Course VII.7.1 read backwards).
///
/// Errors: those of [`window_to_viewport`].
pub fn viewport_to_window(window: [f64; 4], viewport: [f64; 4]) -> Result<DMat3, ProjectionError> {
    window_to_viewport(viewport, window)
}

/// Image size as f64, each > 0.
fn image_size(width: u32, height: u32) -> Result<(f64, f64), ProjectionError> {
    Ok((
        positive("image width", f64::from(width))?,
        positive("image height", f64::from(height))?,
    ))
}

/// Window (user coordinates, y up) to continuous pixel coordinates of a `width x height`
/// image with row 0 on top (DESIGN §2): `(xmin, ymax)` goes to `(0, 0)`, `(xmax, ymin)` to
/// `(width, height)`; pixel `(i, j)` covers `[i, i+1] x [j, j+1]`, centre `(i + 0.5, j + 0.5)`.
/// It is [`window_to_viewport`] onto `[0, height, width, 0]` (Course VII.7.1 with a y flip).
///
/// Errors: zero `width` or `height`, those of [`window_to_viewport`].
pub fn window_to_pixels(
    window: [f64; 4],
    width: u32,
    height: u32,
) -> Result<DMat3, ProjectionError> {
    let (w, h) = image_size(width, height)?;
    window_to_viewport(window, [0.0, h, w, 0.0])
}

/// Normalised device coordinates (clip x/w, y/w in [-1, 1]; Vulkan's y already points down)
/// to continuous pixel coordinates: `px = (x + 1)/2·width`, `py = (y + 1)/2·height`, so
/// `(-1, -1)` is the top-left image corner and `(1, 1)` the bottom-right one (Vulkan's viewport
/// transform; Course VII.7.1 with fence `[-1, 1]²`).
///
/// Errors: zero `width` or `height`.
pub fn ndc_to_pixel(width: u32, height: u32) -> Result<DMat3, ProjectionError> {
    let (w, h) = image_size(width, height)?;
    window_to_viewport([-1.0, -1.0, 1.0, 1.0], [0.0, 0.0, w, h])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_6;

    /// Clip-space point after the division by w.
    fn ndc(m: DMat4, p: DVec3) -> DVec3 {
        let c = m * p.extend(1.0);
        c.truncate() / c.w
    }

    /// View or world point whose image under `m` is the clip point `q` (w = 1).
    fn unproject(m: DMat4, q: DVec3) -> DVec3 {
        let h = m.inverse() * q.extend(1.0);
        h.truncate() / h.w
    }

    fn close(a: DVec3, b: DVec3, tol: f64, what: &str) -> Result<(), TestCaseError> {
        let err = (a - b).abs().max_element();
        prop_assert!(err <= tol, "{what}: expected {b}, got {a} (diff {err:e})");
        Ok(())
    }

    /// Clip corner of corner `i` of a view volume, numbered as in [`ViewBox::corners`].
    fn clip_corner(i: usize) -> DVec3 {
        DVec3::new(
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { 1.0 } else { -1.0 },
            if i & 4 == 0 { 0.0 } else { 1.0 },
        )
    }

    fn corners_go_to_clip_corners(m: DMat4, corners: [DVec3; 8]) -> Result<(), TestCaseError> {
        for (i, c) in corners.into_iter().enumerate() {
            close(
                ndc(m, c),
                clip_corner(i),
                1e-9,
                &format!("corner {i} = {c}"),
            )?;
        }
        Ok(())
    }

    /// Corners of a perspective frustum with window `[l, r] x [b, t]` on the near plane.
    fn frustum_corners(l: f64, r: f64, b: f64, t: f64, n: f64, f: f64) -> [DVec3; 8] {
        ViewBox {
            left: l,
            right: r,
            bottom: b,
            top: t,
            near: n,
            far: f,
        }
        .corners()
        .map(|c| {
            if c.z == -n {
                c
            } else {
                c * DVec3::new(f / n, f / n, 1.0)
            }
        })
    }

    /// The world corners of a parallel projection's view box (`view` being its world-to-view
    /// map) go to the clip corners under `m`.
    fn parallel_corners_go_to_clip_corners(
        m: Result<DMat4, ProjectionError>,
        view: DMat4,
        b: ViewBox,
    ) -> Result<(), TestCaseError> {
        let world = b.corners().map(|c| view.inverse().transform_point3(c));
        corners_go_to_clip_corners(m.expect("valid parameters"), world)
    }

    /// Image of the world segment p -> q on the view plane, in view-plane units (y up).
    fn screen_delta(m: DMat4, b: ViewBox, p: DVec3, q: DVec3) -> DVec2 {
        let d = ndc(m, q) - ndc(m, p);
        DVec2::new(
            d.x * (b.right - b.left) / 2.0,
            -d.y * (b.top - b.bottom) / 2.0,
        )
    }

    fn view_box() -> impl Strategy<Value = ViewBox> {
        (
            -10.0..10.0,
            0.1..20.0,
            -10.0..10.0,
            0.1..20.0,
            -10.0..10.0,
            0.1..20.0,
        )
            .prop_map(|(left, w, bottom, h, near, d)| ViewBox {
                left,
                right: left + w,
                bottom,
                top: bottom + h,
                near,
                far: near + d,
            })
    }

    /// A perspective depth range `0 < near < far`.
    fn depth_range() -> impl Strategy<Value = (f64, f64)> {
        (0.01..10.0, 0.01..100.0).prop_map(|(n, d)| (n, n + d))
    }

    /// A clip-space point inside the view volume.
    fn clip_point() -> impl Strategy<Value = DVec3> {
        (-1.0..1.0, -1.0..1.0, 0.0..1.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    /// Parameters of one matrix of each kind.
    #[derive(Debug, Clone, Copy)]
    struct Params {
        b: ViewBox,
        depths: (f64, f64),
        fov: f64,
        aspect: f64,
        d: f64,
        angles: (f64, f64),
        alpha: f64,
        ratio: f64,
    }

    fn params() -> impl Strategy<Value = Params> {
        (
            view_box(),
            depth_range(),
            (0.1..3.0, 0.2..5.0, 0.1..10.0),
            (-PI..PI, -PI..PI, -PI..PI),
            0.0..=1.0,
        )
            .prop_map(
                |(b, depths, (fov, aspect, d), (phi, theta, alpha), ratio)| Params {
                    b,
                    depths,
                    fov,
                    aspect,
                    d,
                    angles: (phi, theta),
                    alpha,
                    ratio,
                },
            )
    }

    /// One matrix of each kind.
    fn all_projections(p: Params) -> Vec<(&'static str, DMat4)> {
        let Params {
            b,
            depths: (n, f),
            fov,
            aspect,
            d,
            angles: (phi, theta),
            alpha,
            ratio,
        } = p;
        let all = [
            ("perspective_fov", perspective_fov(fov, aspect, n, f)),
            (
                "perspective_screen_distance",
                perspective_screen_distance(d, b.right - b.left, b.top - b.bottom, n, f),
            ),
            ("frustum", frustum(b.left, b.right, b.bottom, b.top, n, f)),
            (
                "orthographic",
                orthographic(b.left, b.right, b.bottom, b.top, b.near, b.far),
            ),
            ("front", orthographic_view(OrthoView::Front, b)),
            ("top", orthographic_view(OrthoView::Top, b)),
            ("side", orthographic_view(OrthoView::Side, b)),
            ("isometric", isometric(b)),
            ("dimetric", dimetric(ratio, b)),
            ("trimetric", trimetric(phi, theta, b)),
            ("oblique", oblique(alpha, ratio, b)),
            ("cavalier", cavalier(alpha, b)),
            ("cabinet", cabinet(alpha, b)),
        ];
        all.into_iter()
            .map(|(name, m)| (name, m.expect("valid parameters")))
            .collect()
    }

    proptest! {
        #[test]
        fn perspective_fov_sends_view_volume_corners_to_clip_corners(
            fov in 0.1..3.0f64, aspect in 0.2..5.0f64, (n, f) in depth_range(),
        ) {
            let t = n * (fov / 2.0).tan();
            let m = perspective_fov(fov, aspect, n, f).unwrap();
            corners_go_to_clip_corners(m, frustum_corners(-aspect * t, aspect * t, -t, t, n, f))?;
        }

        #[test]
        fn perspective_screen_distance_sends_view_volume_corners_to_clip_corners(
            d in 0.1..10.0f64, a in 0.1..10.0f64, b in 0.1..10.0f64, (n, f) in depth_range(),
        ) {
            let m = perspective_screen_distance(d, a, b, n, f).unwrap();
            let (x, y) = (a * n / d, b * n / d);
            corners_go_to_clip_corners(m, frustum_corners(-x, x, -y, y, n, f))?;
        }

        #[test]
        fn frustum_sends_view_volume_corners_to_clip_corners(
            b in view_box(), (n, f) in depth_range(),
        ) {
            let m = frustum(b.left, b.right, b.bottom, b.top, n, f).unwrap();
            corners_go_to_clip_corners(m, frustum_corners(b.left, b.right, b.bottom, b.top, n, f))?;
        }

        #[test]
        fn orthographic_sends_view_volume_corners_to_clip_corners(b in view_box()) {
            let m = orthographic(b.left, b.right, b.bottom, b.top, b.near, b.far).unwrap();
            corners_go_to_clip_corners(m, b.corners())?;
        }

        #[test]
        fn front_view_sends_view_volume_corners_to_clip_corners(b in view_box()) {
            let v = OrthoView::Front;
            parallel_corners_go_to_clip_corners(orthographic_view(v, b), v.view_rotation(), b)?;
        }

        #[test]
        fn top_view_sends_view_volume_corners_to_clip_corners(b in view_box()) {
            let v = OrthoView::Top;
            parallel_corners_go_to_clip_corners(orthographic_view(v, b), v.view_rotation(), b)?;
        }

        #[test]
        fn side_view_sends_view_volume_corners_to_clip_corners(b in view_box()) {
            let v = OrthoView::Side;
            parallel_corners_go_to_clip_corners(orthographic_view(v, b), v.view_rotation(), b)?;
        }

        #[test]
        fn isometric_sends_view_volume_corners_to_clip_corners(b in view_box()) {
            let r = axonometric_rotation(ISOMETRIC_PHI, ISOMETRIC_THETA);
            parallel_corners_go_to_clip_corners(isometric(b), r, b)?;
        }

        #[test]
        fn dimetric_sends_view_volume_corners_to_clip_corners(
            b in view_box(), ratio in 0.0..=1.0f64,
        ) {
            let (phi, theta) = dimetric_angles(ratio).unwrap();
            let r = axonometric_rotation(phi, theta);
            parallel_corners_go_to_clip_corners(dimetric(ratio, b), r, b)?;
        }

        #[test]
        fn trimetric_sends_view_volume_corners_to_clip_corners(
            b in view_box(), phi in -PI..PI, theta in -PI..PI,
        ) {
            let r = axonometric_rotation(phi, theta);
            parallel_corners_go_to_clip_corners(trimetric(phi, theta, b), r, b)?;
        }

        #[test]
        fn oblique_sends_view_volume_corners_to_clip_corners(
            b in view_box(), alpha in -PI..PI, ratio in 0.0..2.0f64,
        ) {
            let shear = oblique_shear(alpha, ratio);
            parallel_corners_go_to_clip_corners(oblique(alpha, ratio, b), shear, b)?;
        }

        #[test]
        fn cavalier_sends_view_volume_corners_to_clip_corners(b in view_box(), alpha in -PI..PI) {
            let shear = oblique_shear(alpha, 1.0);
            parallel_corners_go_to_clip_corners(cavalier(alpha, b), shear, b)?;
        }

        #[test]
        fn cabinet_sends_view_volume_corners_to_clip_corners(b in view_box(), alpha in -PI..PI) {
            let shear = oblique_shear(alpha, 0.5);
            parallel_corners_go_to_clip_corners(cabinet(alpha, b), shear, b)?;
        }

        #[test]
        fn projections_map_lines_to_lines(
            p in params(), q0 in clip_point(), q1 in clip_point(), t in 0.0..=1.0f64,
        ) {
            for (name, m) in all_projections(p) {
                // Two points inside the view volume, and one between them in view/world space.
                let (p0, p1) = (unproject(m, q0), unproject(m, q1));
                let q = ndc(m, p0.lerp(p1, t));
                let (a, c) = (q1 - q0, q - q0);
                let tol = 1e-7 * (1.0 + a.length());
                prop_assert!(a.cross(c).length() <= tol, "{name}: {q} off the line {q0} {q1}");
                prop_assert!(c.dot(q1 - q) >= -tol, "{name}: {q} not between {q0} and {q1}");
            }
        }

        #[test]
        fn perspective_depth_is_monotonic(
            fov in 0.1..3.0f64, aspect in 0.2..5.0f64, (n, f) in depth_range(),
            d in 0.1..10.0f64, b in view_box(), xy in (-10.0..10.0f64, -10.0..10.0f64),
            z1 in 0.01..200.0f64, dz in 1e-3..100.0f64,
        ) {
            // The second point is farther (more negative view z); x and y are arbitrary.
            let (p1, p2) = (DVec3::new(xy.0, xy.1, -z1), DVec3::new(xy.1, xy.0, -z1 - dz));
            for m in [
                perspective_fov(fov, aspect, n, f),
                perspective_screen_distance(d, 1.0, 2.0, n, f),
                frustum(b.left, b.right, b.bottom, b.top, n, f),
            ] {
                let m = m.unwrap();
                let (z1, z2) = (ndc(m, p1).z, ndc(m, p2).z);
                prop_assert!(z2 > z1, "depth {z2} at {p2} not beyond {z1} at {p1}");
            }
        }

        #[test]
        fn cavalier_keeps_receding_length_and_cabinet_halves_it(
            b in view_box(), alpha in -PI..PI, len in 0.1..5.0f64, xy in (-5.0..5.0f64, -5.0..5.0f64),
            z in -5.0..5.0f64,
        ) {
            let p = DVec3::new(xy.0, xy.1, z);
            let receding = p - DVec3::new(0.0, 0.0, len); // farther away along the view z axis
            let dir = DVec2::from_angle(alpha);
            for (m, l) in [(cavalier(alpha, b).unwrap(), len), (cabinet(alpha, b).unwrap(), len / 2.0)] {
                let got = screen_delta(m, b, p, receding);
                prop_assert!((got - l * dir).length() <= 1e-9 * (1.0 + len),
                    "receding segment of length {len} drawn as {got}, expected {}", l * dir);
                // Segments parallel to the view plane keep their length.
                let across = screen_delta(m, b, p, p + DVec3::new(len, 0.0, 0.0));
                prop_assert!((across - DVec2::new(len, 0.0)).length() <= 1e-9 * (1.0 + len));
            }
        }

        #[test]
        fn isometric_foreshortens_all_axes_equally(
            h in 0.5..20.0f64, p in (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64),
        ) {
            let b = ViewBox::cube(h);
            let m = isometric(b).unwrap();
            let p = DVec3::new(p.0, p.1, p.2);
            for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
                let len = screen_delta(m, b, p, p + axis).length();
                prop_assert!((len - (2.0f64 / 3.0).sqrt()).abs() <= 1e-9, "axis {axis}: {len}");
            }
        }

        #[test]
        fn dimetric_foreshortens_two_axes_equally(
            ratio in 0.0..=1.0f64, b in view_box(), p in (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64),
        ) {
            let m = dimetric(ratio, b).unwrap();
            let p = DVec3::new(p.0, p.1, p.2);
            let [fx, fy, fz] = [DVec3::X, DVec3::Y, DVec3::Z].map(|a| screen_delta(m, b, p, p + a).length());
            let equal = (1.0 - ratio * ratio / 2.0).sqrt();
            prop_assert!((fx - equal).abs() <= 1e-9 && (fy - equal).abs() <= 1e-9, "{fx} {fy} vs {equal}");
            prop_assert!((fz - ratio).abs() <= 1e-9, "z foreshortened to {fz}, asked {ratio}");
        }

        #[test]
        fn foreshortening_matches_the_closed_form(phi in -PI..PI, theta in -PI..PI) {
            let (sp, cp) = phi.sin_cos();
            let (st, ct) = theta.sin_cos();
            let expected = [
                (cp * cp + sp * sp * st * st).sqrt(),
                ct.abs(),
                (sp * sp + cp * cp * st * st).sqrt(),
            ];
            let got = foreshortening(axonometric_rotation(phi, theta));
            for (g, e) in got.into_iter().zip(expected) {
                prop_assert!((g - e).abs() <= 1e-12, "{got:?} vs {expected:?}");
            }
        }

        #[test]
        fn orthographic_views_drop_their_world_axis(
            b in view_box(), p in (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64), s in -5.0..5.0f64,
        ) {
            let p = DVec3::new(p.0, p.1, p.2);
            for view in [OrthoView::Front, OrthoView::Top, OrthoView::Side] {
                let m = orthographic_view(view, b).unwrap();
                let (a, c) = (ndc(m, p), ndc(m, p + s * view.view_direction()));
                prop_assert!((a.truncate() - c.truncate()).length() <= 1e-9, "{view:?}: {a} vs {c}");
                let depth_step = s / (b.far - b.near);
                prop_assert!((c.z - a.z - depth_step).abs() <= 1e-9,
                    "{view:?}: depth must grow along the view direction");
            }
        }

        #[test]
        fn window_to_viewport_round_trip(
            w in (-100.0..100.0f64, -100.0..100.0f64), wsize in (0.1..100.0f64, 0.1..100.0f64),
            v in (-100.0..100.0f64, -100.0..100.0f64), vsize in (-100.0..100.0f64, -100.0..100.0f64),
            t in (0.0..1.0f64, 0.0..1.0f64),
        ) {
            prop_assume!(vsize.0.abs() > 0.1 && vsize.1.abs() > 0.1);
            let window = [w.0, w.1, w.0 + wsize.0, w.1 + wsize.1];
            let viewport = [v.0, v.1, v.0 + vsize.0, v.1 + vsize.1];
            let m = window_to_viewport(window, viewport).unwrap();
            let inv = viewport_to_window(window, viewport).unwrap();
            let p = DVec2::new(w.0 + t.0 * wsize.0, w.1 + t.1 * wsize.1);
            let back = inv.transform_point2(m.transform_point2(p));
            prop_assert!((back - p).length() <= 1e-9 * (1.0 + p.length()), "{p} -> {back}");
            // The fence's corners go to the window's corners, and interpolation is kept.
            let lo = m.transform_point2(DVec2::new(window[0], window[1]));
            let hi = m.transform_point2(DVec2::new(window[2], window[3]));
            prop_assert!((lo - DVec2::new(viewport[0], viewport[1])).length() <= 1e-9);
            prop_assert!((hi - DVec2::new(viewport[2], viewport[3])).length() <= 1e-9);
            let image = m.transform_point2(p);
            let expected = lo + DVec2::new(t.0, t.1) * (hi - lo);
            prop_assert!((image - expected).length() <= 1e-9 * (1.0 + image.length()));
        }

        #[test]
        fn wild_parameters_give_finite_matrices_or_errors(
            x in prop::array::uniform6(prop_oneof![
                proptest::num::f64::ANY, -10.0..10.0f64, Just(0.0), Just(1e-310), Just(1e308),
            ]),
        ) {
            let ok4 = |r: Result<DMat4, ProjectionError>| r.map(|m| m.is_finite()).unwrap_or(true);
            let ok3 = |r: Result<DMat3, ProjectionError>| r.map(|m| m.is_finite()).unwrap_or(true);
            let b = ViewBox { left: x[0], right: x[1], bottom: x[2], top: x[3], near: x[4], far: x[5] };
            prop_assert!(ok4(frustum(x[0], x[1], x[2], x[3], x[4], x[5])));
            prop_assert!(ok4(orthographic(x[0], x[1], x[2], x[3], x[4], x[5])));
            prop_assert!(ok4(perspective_fov(x[0], x[1], x[2], x[3])));
            prop_assert!(ok4(perspective_screen_distance(x[0], x[1], x[2], x[3], x[4])));
            prop_assert!(ok4(orthographic_view(OrthoView::Top, b)));
            prop_assert!(ok4(trimetric(x[4], x[5], b)));
            prop_assert!(ok4(dimetric(x[4], b)));
            prop_assert!(ok4(oblique(x[4], x[5], b)));
            prop_assert!(ok3(window_to_viewport([x[0], x[1], x[2], x[3]], [x[4], x[5], x[0], x[2]])));
        }
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        use ProjectionError as E;
        let b = ViewBox::cube(1.0);
        let nan = f64::NAN;
        let inf = f64::INFINITY;
        let cases: [(&str, Result<DMat4, E>); 24] = [
            ("fov near 0", perspective_fov(1.0, 1.0, 0.0, 10.0)),
            ("fov near < 0", perspective_fov(1.0, 1.0, -1.0, 10.0)),
            ("fov far = near", perspective_fov(1.0, 1.0, 1.0, 1.0)),
            ("fov far < near", perspective_fov(1.0, 1.0, 2.0, 1.0)),
            ("fov = 0", perspective_fov(0.0, 1.0, 1.0, 10.0)),
            ("fov = pi", perspective_fov(PI, 1.0, 1.0, 10.0)),
            ("fov < 0", perspective_fov(-1.0, 1.0, 1.0, 10.0)),
            ("fov NaN", perspective_fov(nan, 1.0, 1.0, 10.0)),
            ("aspect 0", perspective_fov(1.0, 0.0, 1.0, 10.0)),
            ("far inf", perspective_fov(1.0, 1.0, 1.0, inf)),
            (
                "D = 0",
                perspective_screen_distance(0.0, 1.0, 1.0, 1.0, 10.0),
            ),
            (
                "D window 0",
                perspective_screen_distance(1.0, 0.0, 1.0, 1.0, 10.0),
            ),
            (
                "D near 0",
                perspective_screen_distance(1.0, 1.0, 1.0, 0.0, 10.0),
            ),
            ("frustum l = r", frustum(1.0, 1.0, -1.0, 1.0, 1.0, 10.0)),
            ("frustum b > t", frustum(-1.0, 1.0, 1.0, -1.0, 1.0, 10.0)),
            ("frustum near 0", frustum(-1.0, 1.0, -1.0, 1.0, 0.0, 10.0)),
            ("ortho l = r", orthographic(0.0, 0.0, -1.0, 1.0, 0.0, 1.0)),
            (
                "ortho far = near",
                orthographic(-1.0, 1.0, -1.0, 1.0, 2.0, 2.0),
            ),
            ("ortho NaN", orthographic(-1.0, nan, -1.0, 1.0, 0.0, 1.0)),
            (
                "view empty box",
                orthographic_view(OrthoView::Side, ViewBox::cube(0.0)),
            ),
            ("dimetric > 1", dimetric(1.5, b)),
            ("dimetric < 0", dimetric(-0.1, b)),
            ("oblique ratio < 0", oblique(0.5, -1.0, b)),
            ("trimetric NaN", trimetric(nan, 0.0, b)),
        ];
        for (what, r) in cases {
            assert!(r.is_err(), "{what} was accepted: {r:?}");
        }
        assert_eq!(
            perspective_fov(1.0, 1.0, 0.0, 10.0),
            Err(E::NotPositive {
                name: "near",
                value: 0.0
            })
        );
        assert_eq!(perspective_fov(PI, 1.0, 1.0, 10.0), Err(E::FieldOfView(PI)));
        assert!(matches!(
            frustum(1.0, 1.0, -1.0, 1.0, 1.0, 10.0),
            Err(E::EmptyInterval { .. })
        ));
        assert!(matches!(
            frustum(-1e-320, 1e-320, -1.0, 1.0, 1.0, 10.0),
            Err(E::NotRepresentable)
        ));
        // Valid but out of range: a window 2e308 wide would give a zero (degenerate) scale.
        assert_eq!(
            orthographic(-1e308, 1e308, -1.0, 1.0, 0.0, 1.0),
            Err(E::NotRepresentable)
        );
        assert!(window_to_viewport([0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0]).is_err());
        assert!(window_to_viewport([0.0, 0.0, 1.0, 1.0], [0.0, 2.0, 1.0, 2.0]).is_err());
        assert!(window_to_viewport([0.0, 0.0, 1.0, inf], [0.0, 0.0, 1.0, 1.0]).is_err());
        assert!(window_to_pixels([0.0, 0.0, 1.0, 1.0], 0, 10).is_err());
        assert!(ndc_to_pixel(10, 0).is_err());
    }

    /// The course's row-vector matrix given as its rows; the result is its transpose, which
    /// acts on column vectors as the course's acts on row vectors.
    fn course_matrix(rows: [[f64; 4]; 4]) -> DMat4 {
        DMat4::from_cols_array_2d(&rows)
    }

    /// Course observer coordinates (left-handed, Zo into the scene) of a view-space point.
    fn observer(p: DVec3) -> DVec4 {
        DVec4::new(p.x, p.y, -p.z, 1.0)
    }

    #[test]
    fn perspective_screen_distance_matches_course_matrix() {
        let (d, a, b) = (2.0, 1.5, 1.0);
        let m = perspective_screen_distance(d, a, b, 0.5, 50.0).unwrap();
        let course = course_matrix([
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 1.0 / d],
            [0.0, 0.0, 0.0, 0.0],
        ]);
        for p in [
            DVec3::new(0.3, -0.7, -1.0),
            DVec3::new(2.0, 1.0, -4.0),
            DVec3::new(-5.0, 3.0, -20.0),
        ] {
            let e = course * observer(p);
            let (xe, ye) = (e.x / e.w, e.y / e.w);
            assert!(
                (e.z / e.w - d).abs() < 1e-12,
                "course projects onto the plane Zo = D"
            );
            let q = ndc(m, p);
            let ours = DVec2::new(q.x * a, -q.y * b);
            assert!(
                (ours - DVec2::new(xe, ye)).length() < 1e-12,
                "{p}: {ours} vs ({xe}, {ye})"
            );
        }
    }

    #[test]
    fn cavalier_and_cabinet_match_course_matrices() {
        let b = ViewBox::centered(3.0, 2.0, -1.0, 9.0);
        for alpha in [FRAC_PI_6, FRAC_PI_4] {
            let (s, c) = alpha.sin_cos();
            for (m, l) in [
                (cavalier(alpha, b).unwrap(), 1.0),
                (cabinet(alpha, b).unwrap(), 0.5),
            ] {
                let course = course_matrix([
                    [1.0, 0.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0, 0.0],
                    [l * c, l * s, 0.0, 0.0],
                    [0.0, 0.0, 0.0, 1.0],
                ]);
                for p in [
                    DVec3::new(1.0, 0.5, -2.0),
                    DVec3::new(-1.0, 1.0, -6.0),
                    DVec3::new(0.0, 0.0, 0.5),
                ] {
                    let e = course * observer(p);
                    let q = ndc(m, p);
                    let ours = DVec2::new(q.x * 3.0, -q.y * 2.0);
                    assert!(
                        (ours - DVec2::new(e.x, e.y)).length() < 1e-12,
                        "{p}: {ours} {e}"
                    );
                }
            }
        }
    }

    #[test]
    fn front_view_matches_course_matrix() {
        let b = ViewBox::cube(4.0);
        let m = orthographic_view(OrthoView::Front, b).unwrap();
        let course = course_matrix([
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]);
        let p = DVec3::new(1.0, -3.0, 2.5);
        let e = course * p.extend(1.0);
        let q = ndc(m, p);
        assert!((DVec2::new(q.x * 4.0, -q.y * 4.0) - DVec2::new(e.x, e.y)).length() < 1e-12);
    }

    #[test]
    fn orthographic_views_have_documented_orientation() {
        let b = ViewBox::cube(2.0);
        // (view, world direction to image right, world direction to image up)
        for (view, right, up) in [
            (OrthoView::Front, DVec3::X, DVec3::Y),
            (OrthoView::Top, DVec3::X, DVec3::NEG_Z),
            (OrthoView::Side, DVec3::NEG_Z, DVec3::Y),
        ] {
            let m = orthographic_view(view, b).unwrap();
            assert_eq!(
                ndc(m, right).truncate(),
                DVec2::new(0.5, 0.0),
                "{view:?} right"
            );
            assert_eq!(ndc(m, up).truncate(), DVec2::new(0.0, -0.5), "{view:?} up");
            // The camera looks along view_direction: the origin-centred cube spans depth [0, 1].
            let near = -2.0 * view.view_direction();
            assert_eq!(ndc(m, near).z, 0.0, "{view:?} near");
            let r = view.view_rotation();
            assert!((r.transpose() * r).abs_diff_eq(DMat4::IDENTITY, 0.0));
            assert_eq!(r.determinant(), 1.0);
        }
    }

    #[test]
    fn axonometric_angles_match_the_literature() {
        assert!((ISOMETRIC_THETA - (1.0 / 3.0f64.sqrt()).asin()).abs() < 1e-15);
        assert!((ISOMETRIC_THETA.to_degrees() - 35.264).abs() < 1e-3);
        let f = foreshortening(axonometric_rotation(ISOMETRIC_PHI, ISOMETRIC_THETA));
        for fi in f {
            assert!((fi - 0.8165).abs() < 1e-4, "{f:?}");
        }
        // Rogers & Adams' dimetric example: f_z = 1/2.
        let (phi, theta) = dimetric_angles(0.5).unwrap();
        assert!(
            (theta.to_degrees() - 20.705).abs() < 1e-3,
            "{}",
            theta.to_degrees()
        );
        assert!(
            (phi.to_degrees() - 22.208).abs() < 1e-3,
            "{}",
            phi.to_degrees()
        );
        // ratio √(2/3) is the isometric case; isometric camera direction is (-1, 1, 1).
        let (phi, theta) = dimetric_angles((2.0f64 / 3.0).sqrt()).unwrap();
        assert!((phi - ISOMETRIC_PHI).abs() < 1e-12 && (theta - ISOMETRIC_THETA).abs() < 1e-12);
        let eye = axonometric_rotation(ISOMETRIC_PHI, ISOMETRIC_THETA).inverse() * DVec4::Z;
        assert!((eye.truncate() - DVec3::new(-1.0, 1.0, 1.0) / 3.0f64.sqrt()).length() < 1e-12);
        // Cavalier and cabinet receding axes.
        assert!((foreshortening(oblique_shear(0.3, CAVALIER_RATIO))[2] - 1.0).abs() < 1e-15);
        assert!((foreshortening(oblique_shear(0.3, CABINET_RATIO))[2] - 0.5).abs() < 1e-15);
        assert_eq!(foreshortening(oblique_shear(0.3, 0.5))[..2], [1.0, 1.0]);
    }

    #[test]
    fn projections_match_glam_up_to_the_y_flip() {
        let flip = DMat4::from_scale(DVec3::new(1.0, -1.0, 1.0));
        let ours = perspective_fov(1.2, 1.5, 0.1, 100.0).unwrap();
        let glam = flip * DMat4::perspective_rh(1.2, 1.5, 0.1, 100.0);
        assert!(ours.abs_diff_eq(glam, 1e-12), "{ours} vs {glam}");
        let ours = orthographic(-1.0, 3.0, -2.0, 5.0, 0.5, 20.0).unwrap();
        let glam = flip * DMat4::orthographic_rh(-1.0, 3.0, -2.0, 5.0, 0.5, 20.0);
        assert!(ours.abs_diff_eq(glam, 1e-12), "{ours} vs {glam}");
        // The screen-distance form is the fov form with tan(fov/2) = half_height / D.
        let by_d = perspective_screen_distance(2.0, 3.0, 2.0, 0.1, 100.0).unwrap();
        let by_fov = perspective_fov(2.0 * 1.0f64.atan(), 1.5, 0.1, 100.0).unwrap();
        assert!(by_d.abs_diff_eq(by_fov, 1e-12));
    }

    #[test]
    fn fence_to_window_matches_course_formula() {
        // Fence [-500, 500] x [-300, 700] (the thesis' VENTANA_MUNDO) onto the window
        // [0, 800]² (its PUERTO_VISION).
        let (fence, window) = ([-500.0, -300.0, 500.0, 700.0], [0.0, 0.0, 800.0, 800.0]);
        let m = window_to_viewport(fence, window).unwrap();
        let (xc, yc) = (125.0, 40.0);
        let x = (xc - fence[0]) * (window[2] - window[0]) / (fence[2] - fence[0]) + window[0];
        let y = (yc - fence[1]) * (window[3] - window[1]) / (fence[3] - fence[1]) + window[1];
        let got = m.transform_point2(DVec2::new(xc, yc));
        assert!(
            (got - DVec2::new(x, y)).length() < 1e-12,
            "{got} vs ({x}, {y})"
        );
        assert!((got - DVec2::new(500.0, 272.0)).length() < 1e-12, "{got}");
    }

    #[test]
    fn pixel_mappings_put_row_zero_on_top() {
        let m = window_to_pixels([-2.0, -1.0, 2.0, 1.0], 640, 320).unwrap();
        assert_eq!(m.transform_point2(DVec2::new(-2.0, 1.0)), DVec2::ZERO);
        assert_eq!(
            m.transform_point2(DVec2::new(2.0, -1.0)),
            DVec2::new(640.0, 320.0)
        );
        assert_eq!(
            m.transform_point2(DVec2::new(0.0, 0.0)),
            DVec2::new(320.0, 160.0)
        );
        let m = ndc_to_pixel(640, 320).unwrap();
        assert_eq!(m.transform_point2(DVec2::new(-1.0, -1.0)), DVec2::ZERO);
        assert_eq!(
            m.transform_point2(DVec2::new(1.0, 1.0)),
            DVec2::new(640.0, 320.0)
        );
        assert_eq!(
            m.transform_point2(DVec2::new(0.0, 0.5)),
            DVec2::new(320.0, 240.0)
        );
        // View +y (up) lands in the upper half of the image through clip space.
        let p = perspective_fov(1.0, 2.0, 0.1, 10.0).unwrap();
        let up = m.transform_point2(ndc(p, DVec3::new(0.0, 0.5, -1.0)).truncate());
        assert!(up.y < 160.0 && up.x == 320.0, "{up}");
    }
}
