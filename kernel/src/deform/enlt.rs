//! Extended non-linear transformations (thesis 2.4.1, A.4): a translation, scaling or rotation
//! whose parameter is a control function of the *selection* coordinate and which acts on the
//! *application* axis. "Any of Barr's transformations can be expressed as the composition of
//! transformations with the same selection axis but with different application axis": a
//! taper along `z` is the scaling of `x` by `f(z)` followed by the scaling of `y` by `g(z)`.
//! With a constant control function they are the thesis' constant transformations.

use glam::{DMat3, DVec3};

use super::barr::{finite_point, rotate, set};
use super::control::{ControlFunction, Shape};
use super::error::DeformError;
use super::{Axis, SelectionMap};

/// The thesis' transformation classes (A.4: TRASLACION, ESCALADO, ROTACION).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EnltKind {
    /// `p'[app] = p[app] + f(s)`.
    Translation,
    /// `p'[app] = f(s) p[app]`.
    Scaling,
    /// Rotation about the application axis (right-handed, counter-clockwise seen from its
    /// positive end) by the angle `f(s)` in radians.
    Rotation,
}

/// An extended non-linear transformation (thesis 2.4.1): `kind` applied along `application`
/// with the parameter `f(s)`, `s` the coordinate on `selection`.
#[derive(Clone, Debug, PartialEq)]
pub struct Enlt {
    /// Translation, scaling or rotation.
    pub kind: EnltKind,
    /// The coordinate fed to `f`.
    pub selection: Axis,
    /// The coordinate changed (the rotation axis for a rotation).
    pub application: Axis,
    /// The control function.
    pub f: ControlFunction,
}

impl Enlt {
    /// Checks the control function.
    ///
    /// # Errors
    /// A bad control function.
    pub fn validate(&self) -> Result<(), DeformError> {
        self.f.validate("ENLT f")
    }

    /// Whether `s` is unchanged by the map, so the inverse can read it from the image: the
    /// function is constant, or the application leaves the selection coordinate alone.
    fn keeps_selection(&self) -> bool {
        let changes_selection = match self.kind {
            EnltKind::Translation | EnltKind::Scaling => self.selection == self.application,
            EnltKind::Rotation => self.selection != self.application,
        };
        matches!(self.f.shape, Shape::Constant(_)) || !changes_selection
    }
}

impl SelectionMap for Enlt {
    fn selection(&self) -> Axis {
        self.selection
    }

    fn apply(&self, p: DVec3, s: f64) -> DVec3 {
        let app = self.application.index();
        let f = self.f.value(s);
        let mut q = p;
        match self.kind {
            EnltKind::Translation => q[app] = p[app] + f,
            EnltKind::Scaling => q[app] = f * p[app],
            EnltKind::Rotation => q = rotate(p, app, f).0,
        }
        q
    }

    fn partials(&self, p: DVec3, s: f64) -> (DMat3, DVec3) {
        let app = self.application.index();
        let (f, df) = self.f.eval(s);
        let mut ds = DVec3::ZERO;
        match self.kind {
            EnltKind::Translation => {
                ds[app] = df;
                (DMat3::IDENTITY, ds)
            }
            EnltKind::Scaling => {
                let mut m = DMat3::IDENTITY;
                set(&mut m, app, app, f);
                ds[app] = df * p[app];
                (m, ds)
            }
            EnltKind::Rotation => {
                let (_, r, dq) = rotate(p, app, f);
                (r, dq * df)
            }
        }
    }

    /// Defined when `s` can be read back from the image (see [`EnltKind`]): the translation
    /// or scaling of another axis than the selection one, the rotation about the selection
    /// axis (a twist), or any constant transformation. `None` otherwise and for a zero scale.
    fn inverse_map(&self, p: DVec3) -> Option<DVec3> {
        if !self.keeps_selection() {
            return None;
        }
        let app = self.application.index();
        let f = self.f.value(p[self.selection.index()]);
        let mut q = p;
        match self.kind {
            EnltKind::Translation => q[app] = p[app] - f,
            EnltKind::Scaling if f == 0.0 => return None,
            EnltKind::Scaling => q[app] = p[app] / f,
            EnltKind::Rotation => q = rotate(p, app, -f).0,
        }
        finite_point(q)
    }
}
