//! Free-form deformation of a parallelepiped (course V.4; T. W. Sederberg and S. R. Parry,
//! "Free-form deformation of solid geometric models", SIGGRAPH 1986) and the global
//! deformation of its control points (course V.6).
//!
//! 1. The local frame `(P0, S, T, U)` of any parallelepiped (not only axis-aligned):
//!    `P = P0 + s S + t T + u U` with
//!    `s = (T x U) . (P - P0) / ((T x U) . S)`, `t = (S x U) . (P - P0) / ((S x U) . T)`,
//!    `u = (S x T) . (P - P0) / ((S x T) . U)`.
//! 2. A lattice of `(l+1)(m+1)(n+1)` control points, `l, m, n` divisions along `S, T, U`:
//!    undisplaced, `P_ijk = P0 + (i/l) S + (j/m) T + (k/n) U`.
//! 3. The deformed point is the trivariate Bernstein polynomial
//!    `X(s, t, u) = sum_i B_{l,i}(s) sum_j B_{m,j}(t) sum_k B_{n,k}(u) P_ijk`,
//!    `B_{n,i}(s) = C(n, i) (1 - s)^(n - i) s^i`. The course evaluates it on control points
//!    expressed in the local frame and maps the result back with `P0 + s S + t T + u U`;
//!    since the Bernstein polynomials sum to 1 that is the same as storing the control points
//!    in world coordinates, which is what is done here.
//! 4. Its Jacobian from the Bernstein derivatives
//!    `dB_{n,i}/ds = n (B_{n-1,i-1}(s) - B_{n-1,i}(s))`:
//!    `J = X_s grad(s)^T + X_t grad(t)^T + X_u grad(u)^T`, the gradients being the rows of
//!    `[S T U]^-1` (the cross products above divided by the triple product).
//!
//! Points outside the lattice (`(s, t, u)` not in `[0, 1]^3`) are left where they are
//! (Sederberg and Parry: only the points inside are deformed), with `J = I`; the deformation
//! is continuous across the lattice's faces when the outer layer of control points is not
//! moved. An undisplaced lattice is the identity (linear precision of the Bernstein basis) and
//! an affinely displaced lattice gives that affine map inside the lattice.

use glam::{DMat3, DVec3};

use super::error::{finite, DeformError};
use super::Deform;

/// A parallelepiped's local frame `(P0, S, T, U)` (course V.4): `P = P0 + s S + t T + u U`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parallelepiped {
    /// The corner `P0` where `s = t = u = 0`.
    pub origin: DVec3,
    /// Edge `S` (`s` from 0 to 1).
    pub s: DVec3,
    /// Edge `T`.
    pub t: DVec3,
    /// Edge `U`.
    pub u: DVec3,
}

impl Parallelepiped {
    /// The axis-aligned box from `min` to `max`.
    #[must_use]
    pub fn axis_aligned(min: DVec3, max: DVec3) -> Self {
        let e = max - min;
        Self {
            origin: min,
            s: DVec3::X * e.x,
            t: DVec3::Y * e.y,
            u: DVec3::Z * e.z,
        }
    }

    /// Checks that the numbers are finite and the edges span a volume.
    ///
    /// # Errors
    /// A coordinate not finite, or coplanar edges ([`DeformError::DegenerateFrame`]).
    pub fn validate(&self, what: &'static str) -> Result<(), DeformError> {
        for (i, c) in [self.origin, self.s, self.t, self.u]
            .iter()
            .flat_map(|v| v.to_array())
            .enumerate()
        {
            finite(&format!("{what} frame coordinate {i}"), c)?;
        }
        let volume = self.s.dot(self.t.cross(self.u));
        let scale = self.s.length() * self.t.length() * self.u.length();
        if !(volume.abs() > 1e-12 * scale) || !volume.is_finite() {
            return Err(DeformError::DegenerateFrame { what, volume });
        }
        Ok(())
    }

    /// The local coordinates `(s, t, u)` of `p` by the course's cross-product formulas.
    #[must_use]
    pub fn local(&self, p: DVec3) -> DVec3 {
        let d = p - self.origin;
        let (tu, su, st) = (
            self.t.cross(self.u),
            self.s.cross(self.u),
            self.s.cross(self.t),
        );
        DVec3::new(
            tu.dot(d) / tu.dot(self.s),
            su.dot(d) / su.dot(self.t),
            st.dot(d) / st.dot(self.u),
        )
    }

    /// The world point `P0 + s S + t T + u U` of local coordinates `l = (s, t, u)`.
    #[must_use]
    pub fn world(&self, l: DVec3) -> DVec3 {
        self.origin + l.x * self.s + l.y * self.t + l.z * self.u
    }

    /// The gradients of `s, t, u` with respect to the world point: the rows of `[S T U]^-1`,
    /// `(T x U) / ((T x U) . S)`, `(S x U) / ((S x U) . T)`, `(S x T) / ((S x T) . U)`.
    #[must_use]
    pub fn gradients(&self) -> [DVec3; 3] {
        let (tu, su, st) = (
            self.t.cross(self.u),
            self.s.cross(self.u),
            self.s.cross(self.t),
        );
        [
            tu / tu.dot(self.s),
            su / su.dot(self.t),
            st / st.dot(self.u),
        ]
    }

    /// `[S T U]`, the matrix from local to world directions.
    #[must_use]
    pub fn edges(&self) -> DMat3 {
        DMat3::from_cols(self.s, self.t, self.u)
    }

    /// `[S T U]^-1` (rows: [`Parallelepiped::gradients`]).
    #[must_use]
    pub fn inverse_edges(&self) -> DMat3 {
        let [gs, gt, gu] = self.gradients();
        DMat3::from_cols(gs, gt, gu).transpose()
    }
}

/// The Bernstein polynomials `B_{n,i}(s)`, `i = 0..=n`, and their derivatives, by the
/// recurrence `B_{r,i} = s B_{r-1,i-1} + (1 - s) B_{r-1,i}` (de Casteljau's triangle), the
/// derivatives from the degree `n - 1` row: `B'_{n,i} = n (B_{n-1,i-1} - B_{n-1,i})`.
#[must_use]
pub fn bernstein(n: usize, s: f64) -> (Vec<f64>, Vec<f64>) {
    let mut b = vec![0.0; n + 1];
    let mut lower = vec![0.0; n + 1];
    b[0] = 1.0;
    for r in 1..=n {
        if r == n {
            lower.copy_from_slice(&b);
        }
        for i in (1..=r).rev() {
            b[i] = s * b[i - 1] + (1.0 - s) * b[i];
        }
        b[0] *= 1.0 - s;
    }
    let nf = n as f64;
    let db = (0..=n)
        .map(|i| {
            let left = if i > 0 { lower[i - 1] } else { 0.0 };
            let right = if i < n { lower[i] } else { 0.0 };
            nf * (left - right)
        })
        .collect();
    (b, db)
}

/// The control points of a lattice on a frame, shared by [`Ffd`] and
/// [`super::cylindrical::CylindricalFfd`] (both dereference to it): `counts[0] x counts[1] x
/// counts[2]` points, `P_ijk` at index `(i counts[1] + j) counts[2] + k`.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlLattice {
    pub(super) frame: Parallelepiped,
    pub(super) divisions: [usize; 3],
    pub(super) counts: [usize; 3],
    pub(super) points: Vec<DVec3>,
}

impl ControlLattice {
    /// This lattice with the control points `points` instead (`what` names them in errors).
    ///
    /// # Errors
    /// The wrong number of points or a point not finite.
    pub(super) fn with_points(self, what: &str, points: Vec<DVec3>) -> Result<Self, DeformError> {
        if points.len() != self.points.len() {
            let [a, b, c] = self.counts;
            return Err(DeformError::InvalidCount {
                what: what.into(),
                requirement: format!("{a} x {b} x {c} = {}", self.points.len()),
                value: points.len(),
            });
        }
        check_points(what, &points)?;
        Ok(Self { points, ..self })
    }

    /// The frame.
    #[must_use]
    pub fn frame(&self) -> &Parallelepiped {
        &self.frame
    }

    /// `[l, m, n]`.
    #[must_use]
    pub fn divisions(&self) -> [usize; 3] {
        self.divisions
    }

    /// The control points, in [`ControlLattice::index`] order.
    #[must_use]
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }

    /// The index of `P_ijk`, `(i counts[1] + j) counts[2] + k` (an FFD: `(i (m + 1) + j)
    /// (n + 1) + k`; a cylindrical grid: `(i m + j) (n + 1) + k`), or `None` out of range.
    #[must_use]
    pub fn index(&self, i: usize, j: usize, k: usize) -> Option<usize> {
        let [a, b, c] = self.counts;
        (i < a && j < b && k < c).then(|| (i * b + j) * c + k)
    }

    /// Moves `P_ijk` to `p`; `false` (and no change) if the index is out of range or `p` is
    /// not finite.
    pub fn set_point(&mut self, i: usize, j: usize, k: usize, p: DVec3) -> bool {
        match self.index(i, j, k) {
            Some(idx) if p.is_finite() => {
                self.points[idx] = p;
                true
            }
            _ => false,
        }
    }
}

/// A free-form deformation lattice (course V.4).
#[derive(Clone, Debug, PartialEq)]
pub struct Ffd {
    lattice: ControlLattice,
}

impl std::ops::Deref for Ffd {
    type Target = ControlLattice;

    fn deref(&self) -> &ControlLattice {
        &self.lattice
    }
}

impl std::ops::DerefMut for Ffd {
    fn deref_mut(&mut self) -> &mut ControlLattice {
        &mut self.lattice
    }
}

impl Ffd {
    /// The undisplaced lattice with `divisions = [l, m, n]` (each at least 1) on `frame`:
    /// `P_ijk = P0 + (i/l) S + (j/m) T + (k/n) U`.
    ///
    /// # Errors
    /// A degenerate frame or a zero division.
    pub fn new(frame: Parallelepiped, divisions: [usize; 3]) -> Result<Self, DeformError> {
        frame.validate("FFD lattice")?;
        check_divisions(divisions)?;
        let [l, m, n] = divisions;
        let mut points = Vec::with_capacity((l + 1) * (m + 1) * (n + 1));
        for i in 0..=l {
            for j in 0..=m {
                for k in 0..=n {
                    points.push(frame.world(DVec3::new(
                        i as f64 / l as f64,
                        j as f64 / m as f64,
                        k as f64 / n as f64,
                    )));
                }
            }
        }
        Ok(Self {
            lattice: ControlLattice {
                frame,
                divisions,
                counts: [l + 1, m + 1, n + 1],
                points,
            },
        })
    }

    /// A lattice with given control points in world coordinates, in
    /// [`ControlLattice::index`] order.
    ///
    /// # Errors
    /// A degenerate frame, a zero division, the wrong number of points or a point not finite.
    pub fn from_points(
        frame: Parallelepiped,
        divisions: [usize; 3],
        points: Vec<DVec3>,
    ) -> Result<Self, DeformError> {
        let lattice = Self::new(frame, divisions)?
            .lattice
            .with_points("FFD control points", points)?;
        Ok(Self { lattice })
    }

    /// Course V.6: the lattice whose control points are moved by the global deformation `d`
    /// (a few parameters instead of many control points); the object is then deformed by the
    /// new lattice.
    ///
    /// # Errors
    /// A deformed control point that is not finite.
    pub fn deformed_by(&self, d: &impl Deform) -> Result<Self, DeformError> {
        let points: Vec<DVec3> = self.points.iter().map(|&p| d.map(p)).collect();
        let lattice = self
            .lattice
            .clone()
            .with_points("globally deformed FFD control point", points)?;
        Ok(Self { lattice })
    }

    /// Whether local coordinates lie in the lattice `[0, 1]^3`.
    fn inside(l: DVec3) -> bool {
        l.cmpge(DVec3::ZERO).all() && l.cmple(DVec3::ONE).all()
    }

    /// `X(s, t, u)` and its partial derivatives `X_s, X_t, X_u`.
    fn evaluate(&self, l: DVec3) -> (DVec3, [DVec3; 3]) {
        let [nl, nm, nn] = self.divisions;
        let ((bs, ds), (bt, dt), (bu, du)) =
            (bernstein(nl, l.x), bernstein(nm, l.y), bernstein(nn, l.z));
        let mut x = DVec3::ZERO;
        let mut d = [DVec3::ZERO; 3];
        for i in 0..=nl {
            for j in 0..=nm {
                for k in 0..=nn {
                    let p = self.points[(i * (nm + 1) + j) * (nn + 1) + k];
                    x += bs[i] * bt[j] * bu[k] * p;
                    d[0] += ds[i] * bt[j] * bu[k] * p;
                    d[1] += bs[i] * dt[j] * bu[k] * p;
                    d[2] += bs[i] * bt[j] * du[k] * p;
                }
            }
        }
        (x, d)
    }
}

/// Checks that every division is at least 1.
pub(crate) fn check_divisions(divisions: [usize; 3]) -> Result<(), DeformError> {
    for (axis, &d) in ["l", "m", "n"].iter().zip(&divisions) {
        if d == 0 {
            return Err(DeformError::InvalidCount {
                what: format!("lattice divisions {axis}"),
                requirement: "at least 1".into(),
                value: d,
            });
        }
    }
    Ok(())
}

/// Checks that every point is finite.
pub(crate) fn check_points(what: &str, points: &[DVec3]) -> Result<(), DeformError> {
    match points.iter().position(|p| !p.is_finite()) {
        Some(i) => Err(DeformError::InvalidParameter {
            what: format!("{what} {i}"),
            requirement: "finite",
            value: f64::NAN,
        }),
        None => Ok(()),
    }
}

impl Deform for Ffd {
    fn map(&self, p: DVec3) -> DVec3 {
        let l = self.frame.local(p);
        if Self::inside(l) {
            self.evaluate(l).0
        } else {
            p
        }
    }

    fn jacobian(&self, p: DVec3) -> DMat3 {
        let l = self.frame.local(p);
        if !Self::inside(l) {
            return DMat3::IDENTITY;
        }
        let (_, [xs, xt, xu]) = self.evaluate(l);
        DMat3::from_cols(xs, xt, xu) * self.frame.inverse_edges()
    }

    fn inverse(&self, _p: DVec3) -> Option<DVec3> {
        None
    }
}
