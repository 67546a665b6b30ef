//! Global and free deformations (course chapter V) and the thesis' hierarchical extended
//! non-linear transformations (thesis 2.4, A.3, A.4).
//!
//! Every deformation is a map `F: R^3 -> R^3`, `P' = F(P)` (course V.2), with the interface of
//! DESIGN §5, the [`Deform`] trait: [`Deform::map`], [`Deform::jacobian`] (`J = dF/dP`, the
//! columns are the images of the unit tangents), [`Deform::normal`] (`det(J) J^-T n`, Barr's
//! normal transform, course V.3.1, unnormalised) and [`Deform::inverse`] where the course gives
//! one. Modelling is done in `f64`; [`gpu`] holds the `f32` twin of the GPU kernel.
//!
//! # Conventions (course V.3, with the text's garbled formulas re-derived)
//!
//! The course states each of Barr's deformations (A. H. Barr, "Global and local deformations
//! of solid primitives", SIGGRAPH 1984) in one fixed frame; here each has a *selection axis*
//! (thesis 2.4.1: the coordinate fed to the control function) so it can run along x, y or z.
//! For the deformations with one axis (taper, twist, translation, pinch) the course's `z` is
//! the selection axis `c` and the course's `(x, y)` are the next two axes in cyclic order
//! `(a, b) = (c + 1, c + 2) mod 3`: `z -> (x, y)`, `x -> (y, z)`, `y -> (z, x)`. The
//! permutation is a rotation, so handedness (the sign of a twist) is kept.
//!
//! - **Taper** (V.3.2.1): `x' = f(z) x, y' = g(z) y, z' = z`; `det J = f(z) g(z)`;
//!   inverse `x = x'/f(z'), y = y'/g(z')`.
//! - **Twist** (V.3.2.2): `theta = f(z)`, `x' = x cos(theta) - y sin(theta)`,
//!   `y' = x sin(theta) + y cos(theta)`, `z' = z`: a counter-clockwise rotation seen from `+z`
//!   (right-handed about `+z`) for `theta > 0`; `det J = 1`; inverse: angle `-f(z')`.
//! - **Bend** (V.3.2.3): along `y` (the selection axis) towards `z` (the application axis),
//!   `x` unchanged, bend region `[ymin, ymax]`, centre of bend `y0`, bending rate `k` (radians
//!   per unit length, `1/k` the radius), `y^ = clamp(y, ymin, ymax)`, `theta = k (y^ - y0)`:
//!   `y' = -sin(theta) (z - 1/k) + y0 + cos(theta) (y - y^)` and
//!   `z' = cos(theta) (z - 1/k) + 1/k + sin(theta) (y - y^)` (the last terms vanish inside the
//!   region, which gives the course's three regions). `det J = 1 - k z` inside the region and
//!   `1` outside. (The extracted course text prints "det J = 1+kz", but its own Jacobian and
//!   normal matrices, whose minus signs the extraction dropped, give `1 - kz`, as Barr does.)
//! - **Translation** (V.3.2.4): `T = (f(z), g(z), 0)`, `x' = x + f(z), y' = y + g(z)`;
//!   `det J = 1`; inverse `x = x' - f(z'), y = y' - g(z')`.
//! - **Pinch / swell** (V.3.2.5): inside `zmin <= z <= zmax`, `x' = f(z) x, y' = f(z) y`;
//!   the identity outside; `det J = f(z)^2`.
//! - **Point drag** (V.3.2.6) of `A` to `A'` with radius `R`, `d = |M - A|`: uniform
//!   `P = M + (1 - d/R) (A' - A)`, convergent `P = M + (1 - (d/R)^u)^v (A' - M)`, both for
//!   `d < R` (the identity beyond; at `d = R` both agree).
//! - **FFD** (V.4, Sederberg and Parry 1986), **cylindrical FFD** (V.5) and the global
//!   deformation of their control points (V.6): see [`ffd`] and [`cylindrical`].
//!
//! # Stacks, initial lists, hierarchies and time
//!
//! A [`stack::ResolvedStack`] applies deformations in order with the thesis' two vertex lists
//! (2.4.1): control functions read the selection coordinate from the *initial* list, the
//! transformation moves the *final* list, and a step marked `actualize` copies the final list
//! into the initial one (thesis A.4, "actualization"). [`anim`] describes stacks whose numbers
//! may be functions of a master clock and of each other (thesis 2.4.3, A.3), hierarchies
//! (2.4.2), and [`anim::deform_mesh`] deforms a mesh at a time.

pub mod anim;
pub mod barr;
pub mod control;
pub mod cylindrical;
pub mod drag;
pub mod enlt;
mod error;
pub mod ffd;
pub mod gpu;
pub mod stack;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod testutil;

use glam::{DMat3, DVec3};

pub use anim::{deform_mesh, Hierarchy, MasterClock, Stack};
pub use control::{BSpline, ControlFunction, Domain, Extension, Shape};
pub use error::DeformError;
pub use stack::{Deformation, ResolvedStack, Step};

/// A deformation `P' = F(P)` of space (course V.2) with its Jacobian (course V.3.1).
pub trait Deform {
    /// The deformed point `P' = F(P)`.
    #[must_use]
    fn map(&self, p: DVec3) -> DVec3;

    /// The Jacobian `J = dF/dP` at `p` (course V.3.1): column `i` is `dF/dp_i`.
    #[must_use]
    fn jacobian(&self, p: DVec3) -> DMat3;

    /// Barr's normal transform `N = det(J) J^-T n` (course V.3.1), computed as the cofactor
    /// matrix of `J` so that it stays defined where `J` is singular. Not normalised: the caller
    /// normalises. It is the normal of the deformed surface with the same vertex order (for
    /// tangents `e1, e2`: `(J e1) x (J e2) = det(J) J^-T (e1 x e2)`).
    #[must_use]
    fn normal(&self, p: DVec3, n: DVec3) -> DVec3 {
        cofactor(self.jacobian(p)) * n
    }

    /// The point `P` with `F(P) = p`, where the course gives the inverse; `None` where it does
    /// not exist or is not given.
    #[must_use]
    fn inverse(&self, p: DVec3) -> Option<DVec3>;
}

/// A deformation driven by one coordinate, its *selection coordinate* `s` (thesis 2.4.1):
/// `P' = T(P; s)`. Barr's deformation is `F(P) = T(P; P[sel])`; in a stack with the thesis'
/// initial and final lists, `s` is read from the initial list and `P` from the final one
/// ([`stack::ResolvedStack`]). Every `SelectionMap` is a [`Deform`] through `F`, with
/// `J = dT/dP + (dT/ds) e_sel^T`.
pub trait SelectionMap {
    /// The selection axis.
    #[must_use]
    fn selection(&self) -> Axis;

    /// `T(p; s)`.
    #[must_use]
    fn apply(&self, p: DVec3, s: f64) -> DVec3;

    /// The partial derivatives `(dT/dP, dT/ds)` at `(p, s)`.
    #[must_use]
    fn partials(&self, p: DVec3, s: f64) -> (DMat3, DVec3);

    /// `F^-1(p)` where the course gives it (see each type).
    #[must_use]
    fn inverse_map(&self, p: DVec3) -> Option<DVec3>;
}

impl<T: SelectionMap> Deform for T {
    fn map(&self, p: DVec3) -> DVec3 {
        self.apply(p, p[self.selection().index()])
    }

    fn jacobian(&self, p: DVec3) -> DMat3 {
        let sel = self.selection().index();
        let (mut j, ds) = self.partials(p, p[sel]);
        *j.col_mut(sel) += ds;
        j
    }

    fn inverse(&self, p: DVec3) -> Option<DVec3> {
        self.inverse_map(p)
    }
}

/// A coordinate axis, used as a selection axis (which coordinate feeds a control function) or
/// an application axis (which coordinate a transformation changes), thesis 2.4.1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The x axis (index 0).
    X,
    /// The y axis (index 1).
    Y,
    /// The z axis (index 2).
    Z,
}

impl Axis {
    /// The component index: x 0, y 1, z 2.
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            Self::X => 0,
            Self::Y => 1,
            Self::Z => 2,
        }
    }

    /// The axis of component index `i` (taken modulo 3).
    #[must_use]
    pub fn from_index(i: usize) -> Self {
        match i % 3 {
            0 => Self::X,
            1 => Self::Y,
            _ => Self::Z,
        }
    }

    /// The course frame of a one-axis deformation whose course `z` is this axis: the indices
    /// `[a, b, c]` of the course's `x, y, z`, `a = c + 1, b = c + 2 (mod 3)` (a rotation of the
    /// axes, so handedness is kept).
    #[must_use]
    pub fn course_frame(self) -> [usize; 3] {
        let c = self.index();
        [(c + 1) % 3, (c + 2) % 3, c]
    }

    /// The unit vector along this axis.
    #[must_use]
    pub fn unit(self) -> DVec3 {
        let mut v = DVec3::ZERO;
        v[self.index()] = 1.0;
        v
    }
}

/// The cofactor matrix `cof(J) = det(J) J^-T`: for `J` with columns `a, b, c` its columns are
/// `b x c, c x a, a x b`. Defined for singular `J` too.
#[must_use]
pub fn cofactor(j: DMat3) -> DMat3 {
    let (a, b, c) = (j.x_axis, j.y_axis, j.z_axis);
    DMat3::from_cols(b.cross(c), c.cross(a), a.cross(b))
}
