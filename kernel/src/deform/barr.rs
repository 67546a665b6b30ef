//! Barr's global deformations (course V.3.2.1 to V.3.2.5; A. H. Barr, "Global and local
//! deformations of solid primitives", SIGGRAPH 1984): taper, twist, bend, translation and
//! local pinch or swell, each with a selection axis (see the module docs of
//! [`crate::deform`] for the frame `(a, b, c)` of the course's `(x, y, z)`).
//!
//! Each is a [`SelectionMap`] `T(P; s)` with `s` the selection coordinate, so it is a
//! [`crate::deform::Deform`] with `F(P) = T(P; P[c])` and can read `s` from the thesis'
//! initial list in a stack.

use glam::{DMat3, DVec3};

use super::control::ControlFunction;
use super::error::{finite, DeformError};
use super::{Axis, SelectionMap};

/// Sets entry `(row, col)` of `m`.
pub(crate) fn set(m: &mut DMat3, row: usize, col: usize, v: f64) {
    m.col_mut(col)[row] = v;
}

/// `p` rotated by `theta` about the coordinate axis `c`, right-handed (counter-clockwise seen
/// from `+c`): with `(a, b) = (c + 1, c + 2)`, `q_a = p_a cos - p_b sin`,
/// `q_b = p_a sin + p_b cos`. Returns `q`, the rotation matrix and `dq/dtheta`.
pub(crate) fn rotate(p: DVec3, c: usize, theta: f64) -> (DVec3, DMat3, DVec3) {
    let (a, b) = ((c + 1) % 3, (c + 2) % 3);
    let (sin, cos) = theta.sin_cos();
    let mut q = p;
    q[a] = p[a] * cos - p[b] * sin;
    q[b] = p[a] * sin + p[b] * cos;
    let mut r = DMat3::IDENTITY;
    set(&mut r, a, a, cos);
    set(&mut r, a, b, -sin);
    set(&mut r, b, a, sin);
    set(&mut r, b, b, cos);
    let mut dq = DVec3::ZERO;
    dq[a] = -p[a] * sin - p[b] * cos;
    dq[b] = p[a] * cos - p[b] * sin;
    (q, r, dq)
}

/// `Some(p)` when every coordinate is finite.
pub(crate) fn finite_point(p: DVec3) -> Option<DVec3> {
    p.is_finite().then_some(p)
}

/// Taper (course V.3.2.1): an axial scaling whose ratios vary along the selection axis,
/// `x' = f(z) x, y' = g(z) y, z' = z` in the course frame (`z` the selection axis).
/// `J = [[f, 0, f' x], [0, g, g' y], [0, 0, 1]]`, `det J = f g`, normal transform
/// `det(J) J^-T = [[g, 0, 0], [0, f, 0], [-g f' x, -f g' y, f g]]`. Inverse
/// `x = x' / f(z'), y = y' / g(z')` where `f(z'), g(z')` are not zero.
#[derive(Clone, Debug, PartialEq)]
pub struct Taper {
    /// The selection axis (the course's `z`).
    pub axis: Axis,
    /// Ratio `f` of the first perpendicular axis (the course's `x`).
    pub f: ControlFunction,
    /// Ratio `g` of the second perpendicular axis (the course's `y`).
    pub g: ControlFunction,
}

impl Taper {
    /// Checks the control functions.
    ///
    /// # Errors
    /// A bad control function.
    pub fn validate(&self) -> Result<(), DeformError> {
        self.f.validate("taper f")?;
        self.g.validate("taper g")
    }
}

impl SelectionMap for Taper {
    fn selection(&self) -> Axis {
        self.axis
    }

    fn apply(&self, p: DVec3, s: f64) -> DVec3 {
        let [a, b, _] = self.axis.course_frame();
        let mut q = p;
        q[a] = self.f.value(s) * p[a];
        q[b] = self.g.value(s) * p[b];
        q
    }

    fn partials(&self, p: DVec3, s: f64) -> (DMat3, DVec3) {
        let [a, b, _] = self.axis.course_frame();
        let ((f, df), (g, dg)) = (self.f.eval(s), self.g.eval(s));
        let mut m = DMat3::IDENTITY;
        set(&mut m, a, a, f);
        set(&mut m, b, b, g);
        let mut ds = DVec3::ZERO;
        ds[a] = df * p[a];
        ds[b] = dg * p[b];
        (m, ds)
    }

    fn inverse_map(&self, p: DVec3) -> Option<DVec3> {
        let [a, b, c] = self.axis.course_frame();
        let (f, g) = (self.f.value(p[c]), self.g.value(p[c]));
        if f == 0.0 || g == 0.0 {
            return None;
        }
        let mut q = p;
        q[a] = p[a] / f;
        q[b] = p[b] / g;
        finite_point(q)
    }
}

/// Twist (course V.3.2.2): a rotation about the selection axis whose angle varies along it,
/// `theta = f(z)`, `x' = x cos(theta) - y sin(theta)`, `y' = x sin(theta) + y cos(theta)`,
/// `z' = z` (counter-clockwise seen from `+z` for `theta > 0`).
/// `J = [[C, -S, -f' (x S + y C)], [S, C, f' (x C - y S)], [0, 0, 1]]`, `det J = 1` (volume is
/// kept), normal transform `[[C, -S, 0], [S, C, 0], [y f', -x f', 1]]`; inverse: the twist by
/// `-f(z')`.
#[derive(Clone, Debug, PartialEq)]
pub struct Twist {
    /// The selection axis, which is also the rotation axis (the course's `z`).
    pub axis: Axis,
    /// The angle `theta = f(z)` in radians.
    pub f: ControlFunction,
}

impl Twist {
    /// Checks the control function.
    ///
    /// # Errors
    /// A bad control function.
    pub fn validate(&self) -> Result<(), DeformError> {
        self.f.validate("twist f")
    }
}

impl SelectionMap for Twist {
    fn selection(&self) -> Axis {
        self.axis
    }

    fn apply(&self, p: DVec3, s: f64) -> DVec3 {
        rotate(p, self.axis.index(), self.f.value(s)).0
    }

    fn partials(&self, p: DVec3, s: f64) -> (DMat3, DVec3) {
        let (theta, dtheta) = self.f.eval(s);
        let (_, r, dq) = rotate(p, self.axis.index(), theta);
        (r, dq * dtheta)
    }

    fn inverse_map(&self, p: DVec3) -> Option<DVec3> {
        let c = self.axis.index();
        finite_point(rotate(p, c, -self.f.value(p[c])).0)
    }
}

/// `sin(x) / x`, by its series near 0 (error below `x^4 / 120`).
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// Bend (course V.3.2.3): the region `ymin <= y <= ymax` of the selection axis `y` is bent
/// around the centre line `y = y0, z = 1/k` parallel to `x` (the remaining axis), towards the
/// application axis `z`; outside the region the object follows rigidly. With
/// `y^ = clamp(y, ymin, ymax)` and `theta = k (y^ - y0)`:
///
/// `x' = x`,
/// `y' = -sin(theta) (z - 1/k) + y0 + cos(theta) (y - y^)`,
/// `z' = cos(theta) (z - 1/k) + 1/k + sin(theta) (y - y^)`,
///
/// evaluated as `y' = y0 + C (y - y^) - S z + (y^ - y0) sinc(theta)` and
/// `z' = S (y - y^) + C z + (y^ - y0) sin(theta/2) sinc(theta/2)` (`S/k` and `(1 - C)/k`
/// without dividing by `k`), so `k = 0` is the identity. Inside the region
/// `J = [[1, 0, 0], [0, C (1 - k z), -S], [0, S (1 - k z), C]]`, `det J = 1 - k z`; outside
/// `J = [[1, 0, 0], [0, C, -S], [0, S, C]]`, `det J = 1`. At the region's ends the Jacobian is
/// the inside one (the map is only C0 across them in `y`).
#[derive(Clone, Debug, PartialEq)]
pub struct Bend {
    /// The axis along which the bend region is measured (the course's `y`).
    pub selection: Axis,
    /// The axis towards which the bend curls (the course's `z`).
    pub application: Axis,
    /// Lower end of the bend region.
    pub ymin: f64,
    /// Upper end of the bend region.
    pub ymax: f64,
    /// Centre of the bend (where `theta = 0`).
    pub y0: f64,
    /// Bending rate: radians per unit length, the inverse of the radius of curvature.
    pub k: f64,
}

impl Bend {
    /// The course's bend: region along `y`, curling towards `+z` for `k > 0`.
    #[must_use]
    pub fn new(ymin: f64, ymax: f64, y0: f64, k: f64) -> Self {
        Self {
            selection: Axis::Y,
            application: Axis::Z,
            ymin,
            ymax,
            y0,
            k,
        }
    }

    /// Checks the numbers and the axes.
    ///
    /// # Errors
    /// A number not finite, `ymin > ymax`, or equal selection and application axes.
    pub fn validate(&self) -> Result<(), DeformError> {
        for (what, v) in [
            ("bend ymin", self.ymin),
            ("bend ymax", self.ymax),
            ("bend y0", self.y0),
            ("bend k", self.k),
        ] {
            finite(what, v)?;
        }
        if self.ymin > self.ymax {
            return Err(DeformError::InvalidParameter {
                what: "bend region length ymax - ymin".into(),
                requirement: "at least 0",
                value: self.ymax - self.ymin,
            });
        }
        if self.selection == self.application {
            return Err(DeformError::InvalidParameter {
                what: "bend axes".into(),
                requirement: "distinct (selection != application)",
                value: self.selection.index() as f64,
            });
        }
        Ok(())
    }

    /// Indices of the course's `(x, y, z)`.
    fn frame(&self) -> [usize; 3] {
        let (y, z) = (self.selection.index(), self.application.index());
        [3 - y - z, y, z]
    }

    /// `y^ = clamp(s, ymin, ymax)` (without panicking on bad bounds).
    fn clamped(&self, s: f64) -> f64 {
        s.max(self.ymin).min(self.ymax)
    }

    /// `(sin, cos, S/k, (1 - C)/k)` of `theta = k (y^ - y0)`.
    fn rotation(&self, y_hat: f64) -> (f64, f64, f64, f64) {
        let d = y_hat - self.y0;
        let theta = self.k * d;
        let (sin, cos) = theta.sin_cos();
        (
            sin,
            cos,
            d * sinc(theta),
            d * (0.5 * theta).sin() * sinc(0.5 * theta),
        )
    }
}

impl SelectionMap for Bend {
    fn selection(&self) -> Axis {
        self.selection
    }

    fn apply(&self, p: DVec3, s: f64) -> DVec3 {
        let [_, y, z] = self.frame();
        let y_hat = self.clamped(s);
        let (sin, cos, s_k, c_k) = self.rotation(y_hat);
        let mut q = p;
        q[y] = self.y0 + cos * (p[y] - y_hat) - sin * p[z] + s_k;
        q[z] = sin * (p[y] - y_hat) + cos * p[z] + c_k;
        q
    }

    fn partials(&self, p: DVec3, s: f64) -> (DMat3, DVec3) {
        let [_, y, z] = self.frame();
        let y_hat = self.clamped(s);
        let (sin, cos, _, _) = self.rotation(y_hat);
        let mut m = DMat3::IDENTITY;
        set(&mut m, y, y, cos);
        set(&mut m, z, y, sin);
        set(&mut m, y, z, -sin);
        set(&mut m, z, z, cos);
        let mut ds = DVec3::ZERO;
        if self.ymin <= s && s <= self.ymax {
            let dy = p[y] - y_hat;
            ds[y] = -self.k * (sin * dy + cos * p[z]);
            ds[z] = self.k * (cos * dy - sin * p[z]);
        }
        (m, ds)
    }

    /// The course's inverse (Barr's): the angle of `p` about the centre line,
    /// `theta = atan2(k (y' - y0), 1 - k z')`, clamped to the region's angles gives `y^`, and
    /// `y = y^ + C (y' - y0) + S (z' - 1/k)`, `z = 1/k - S (y' - y0) + C (z' - 1/k)`. It is the
    /// preimage on the side `1 - k z > 0` (where `det J > 0`), found when the region's total
    /// angle `|k| (ymax - ymin)` is below pi; otherwise, or on the centre line, `None`.
    fn inverse_map(&self, p: DVec3) -> Option<DVec3> {
        if self.k == 0.0 {
            return finite_point(p);
        }
        let [_, y, z] = self.frame();
        let (ta, tb) = (
            self.k * (self.ymin - self.y0),
            self.k * (self.ymax - self.y0),
        );
        let (lo, hi) = (ta.min(tb), ta.max(tb));
        if !(hi - lo < std::f64::consts::PI) {
            return None;
        }
        let (u, w) = (self.k * (p[y] - self.y0), 1.0 - self.k * p[z]);
        if u == 0.0 && w == 0.0 {
            return None;
        }
        // The angle of (u, w) measured from the region's middle, so the straight parts
        // (up to pi/2 beyond either end) do not wrap around.
        let mid = 0.5 * (lo + hi);
        let (sm, cm) = mid.sin_cos();
        let angle = mid + (u * cm - w * sm).atan2(w * cm + u * sm);
        let y_hat = self.y0 + angle.max(lo).min(hi) / self.k;
        let (sin, cos, s_k, c_k) = self.rotation(y_hat);
        let dy = p[y] - self.y0;
        let mut q = p;
        q[y] = y_hat + cos * dy + sin * p[z] - s_k;
        q[z] = cos * p[z] - sin * dy + c_k;
        (1.0 - self.k * q[z] > 0.0)
            .then_some(q)
            .and_then(finite_point)
    }
}

/// Translation of a subset of points (course V.3.2.4): `T = (f(z), g(z), 0)`,
/// `x' = x + f(z), y' = y + g(z), z' = z`. `J = [[1, 0, f'], [0, 1, g'], [0, 0, 1]]`,
/// `det J = 1`, normal transform `[[1, 0, 0], [0, 1, 0], [-f', -g', 1]]`; inverse
/// `x = x' - f(z'), y = y' - g(z')`.
#[derive(Clone, Debug, PartialEq)]
pub struct Translation {
    /// The selection axis (the course's `z`).
    pub axis: Axis,
    /// Shift `f` of the first perpendicular axis.
    pub f: ControlFunction,
    /// Shift `g` of the second perpendicular axis.
    pub g: ControlFunction,
}

impl Translation {
    /// Checks the control functions.
    ///
    /// # Errors
    /// A bad control function.
    pub fn validate(&self) -> Result<(), DeformError> {
        self.f.validate("translation f")?;
        self.g.validate("translation g")
    }
}

impl SelectionMap for Translation {
    fn selection(&self) -> Axis {
        self.axis
    }

    fn apply(&self, p: DVec3, s: f64) -> DVec3 {
        let [a, b, _] = self.axis.course_frame();
        let mut q = p;
        q[a] = p[a] + self.f.value(s);
        q[b] = p[b] + self.g.value(s);
        q
    }

    fn partials(&self, _p: DVec3, s: f64) -> (DMat3, DVec3) {
        let [a, b, _] = self.axis.course_frame();
        let mut ds = DVec3::ZERO;
        ds[a] = self.f.eval(s).1;
        ds[b] = self.g.eval(s).1;
        (DMat3::IDENTITY, ds)
    }

    fn inverse_map(&self, p: DVec3) -> Option<DVec3> {
        let [a, b, c] = self.axis.course_frame();
        let mut q = p;
        q[a] = p[a] - self.f.value(p[c]);
        q[b] = p[b] - self.g.value(p[c]);
        finite_point(q)
    }
}

/// Local pinching or swelling (course V.3.2.5): for `zmin <= z <= zmax`,
/// `x' = f(z) x, y' = f(z) y, z' = z` (a pinch where `f < 1`, a swell where `f > 1`,
/// symmetric about the selection axis); the identity outside. Inside
/// `J = [[f, 0, f' x], [0, f, f' y], [0, 0, 1]]`, `det J = f^2`; inverse
/// `x = x' / f(z'), y = y' / f(z')`. The map is continuous across the ends when
/// `f(zmin) = f(zmax) = 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Pinch {
    /// The selection axis (the course's `z`).
    pub axis: Axis,
    /// Lower end of the region.
    pub zmin: f64,
    /// Upper end of the region.
    pub zmax: f64,
    /// The ratio `f`.
    pub f: ControlFunction,
}

impl Pinch {
    /// Checks the numbers and the control function.
    ///
    /// # Errors
    /// A number not finite, `zmin > zmax`, or a bad control function.
    pub fn validate(&self) -> Result<(), DeformError> {
        finite("pinch zmin", self.zmin)?;
        finite("pinch zmax", self.zmax)?;
        if self.zmin > self.zmax {
            return Err(DeformError::InvalidParameter {
                what: "pinch region length zmax - zmin".into(),
                requirement: "at least 0",
                value: self.zmax - self.zmin,
            });
        }
        self.f.validate("pinch f")
    }

    fn inside(&self, s: f64) -> bool {
        self.zmin <= s && s <= self.zmax
    }
}

impl SelectionMap for Pinch {
    fn selection(&self) -> Axis {
        self.axis
    }

    fn apply(&self, p: DVec3, s: f64) -> DVec3 {
        if !self.inside(s) {
            return p;
        }
        let [a, b, _] = self.axis.course_frame();
        let f = self.f.value(s);
        let mut q = p;
        q[a] = f * p[a];
        q[b] = f * p[b];
        q
    }

    fn partials(&self, p: DVec3, s: f64) -> (DMat3, DVec3) {
        if !self.inside(s) {
            return (DMat3::IDENTITY, DVec3::ZERO);
        }
        let [a, b, _] = self.axis.course_frame();
        let (f, df) = self.f.eval(s);
        let mut m = DMat3::IDENTITY;
        set(&mut m, a, a, f);
        set(&mut m, b, b, f);
        let mut ds = DVec3::ZERO;
        ds[a] = df * p[a];
        ds[b] = df * p[b];
        (m, ds)
    }

    fn inverse_map(&self, p: DVec3) -> Option<DVec3> {
        let [a, b, c] = self.axis.course_frame();
        if !self.inside(p[c]) {
            return finite_point(p);
        }
        let f = self.f.value(p[c]);
        if f == 0.0 {
            return None;
        }
        let mut q = p;
        q[a] = p[a] / f;
        q[b] = p[b] / f;
        finite_point(q)
    }
}
