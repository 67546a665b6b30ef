//! Cylindrical free-form deformation (course V.5, after Péroche): a grid of control points in
//! cylindrical coordinates, blended by uniform cubic B-splines, with angular wrap-around.
//!
//! 1. The local cylindrical system: a frame `(O, S, T, U)` (as in [`super::ffd`], any
//!    parallelepiped basis; `S` and `T` span the section, `U` the axis) gives the local
//!    Cartesian `(s, t, u)`; then `r = sqrt(s^2 + t^2)`,
//!    `alpha = atan2(t, s)` taken in `[0, 2 pi)` (the course's six quadrant cases, with
//!    `alpha = 0` for `s = t = 0`; the extracted text reads "arctg s/t", but its cases and its
//!    back map `s = r cos(2 pi a / m)` require `t/s`), `a = alpha m / (2 pi)`, `h = u`.
//! 2. The grid `P_ijk = (r, a, h) = (i, j, k)`, `0 <= i <= l`, `0 <= j < m`, `0 <= k <= n`:
//!    `(l + 1) m (n + 1)` control points, one unit apart in `(r, a, h)`; so `|S|` and `|T|` are
//!    the radial spacing and `|U|` the height spacing.
//! 3. The deformed cylindrical point is the uniform cubic B-spline blend
//!    `(r', a', h') = sum_i sum_j sum_k N_i(r) N_j(a) N_k(h) P_{i, j + sign(j, m), k}`, the
//!    course's `sign` wrapping the angular index into `[0, m)`. Written with displacements
//!    `D_ijk = P_ijk - (i, j, k)`, `(r', a', h') = (r, a, h) + sum N N N D`, where wrapping is
//!    just `D_{i, j mod m, k}` (the course's wrap with the angle unwrapped, `a_{j+m} = a_j + m`).
//!    The radial and height ends use the linearly extrapolated phantom layers
//!    `D_{-1} = 2 D_0 - D_1`, `D_{l+1} = 2 D_l - D_{l-1}` (and likewise in `h`), so the blend
//!    has linear precision up to the grid's ends: an undisplaced grid is the identity, up to
//!    the rounding of the polar round trip (about `1e-15` relative in `f64`).
//! 4. Back to the world: `s' = r' cos(2 pi a'/m)`, `t' = r' sin(2 pi a'/m)`, `u' = h'`,
//!    `P' = O + s' S + t' T + u' U`.
//!
//! Points outside the grid (`r > l`, `h < 0` or `h > n`) are left where they are, with
//! `J = I`. The polar map is singular on the axis: at `r = 0` the Jacobian is the one at
//! [`AXIS_RADIUS`] on the ray `a = 0` (the course's `a = 0` for `s = t = 0`).

use std::f64::consts::TAU;

use glam::{DMat3, DVec3};

use super::drag::outer;
use super::error::DeformError;
use super::ffd::{check_divisions, ControlLattice, Parallelepiped};
use super::Deform;

/// Radius (in grid units) at which the Jacobian is evaluated for points on the axis. The polar
/// map's Jacobian divides by `r`, so the `f32` GPU kernel loses about `eps_f32 / r` of it:
/// at `1e-6` its normals on the axis were `3e-2` off the `f64` ones, at `1e-3` they agree to
/// about `1e-4` (`tests/tests/deform_gpu_cpu.rs`), while the one-sided value along `a = 0` moves by
/// `O(1e-3)` from its limit.
pub const AXIS_RADIUS: f64 = 1e-3;

/// Radius (in grid units) below which a globally deformed control point counts as on the axis
/// ([`CylindricalFfd::deformed_by`] keeps its angle there).
const ON_AXIS: f64 = 1e-9;

/// The uniform cubic B-spline basis on one span, `w` in `[0, 1]`: the weights of control points
/// `i - 1, i, i + 1, i + 2` for the parameter `i + w`, `((1-w)^3, 3w^3 - 6w^2 + 4,
/// -3w^3 + 3w^2 + 3w + 1, w^3) / 6`, and their derivatives.
#[must_use]
pub fn cubic_basis(w: f64) -> ([f64; 4], [f64; 4]) {
    let v = 1.0 - w;
    let (w2, w3) = (w * w, w * w * w);
    (
        [
            v * v * v / 6.0,
            (3.0 * w3 - 6.0 * w2 + 4.0) / 6.0,
            (-3.0 * w3 + 3.0 * w2 + 3.0 * w + 1.0) / 6.0,
            w3 / 6.0,
        ],
        [
            -0.5 * v * v,
            0.5 * (3.0 * w2 - 4.0 * w),
            0.5 * (-3.0 * w2 + 2.0 * w + 1.0),
            0.5 * w2,
        ],
    )
}

/// The span `i0` in `[0, last - 1]` holding `x` in `[0, last]` and the local parameter.
fn span(x: f64, last: usize) -> (usize, f64) {
    // `as` saturates; x is in range here.
    let i0 = (x.floor().max(0.0) as usize).min(last - 1);
    (i0, x - i0 as f64)
}

/// The grid layers and weights that make layer `i` in `-1..=last + 1`: itself, or the
/// phantom `2 D_0 - D_1` / `2 D_last - D_{last-1}`.
fn layers(i: isize, last: usize) -> [(usize, f64); 2] {
    if i < 0 {
        [(0, 2.0), (1, -1.0)]
    } else if i as usize > last {
        [(last, 2.0), (last - 1, -1.0)]
    } else {
        [(i as usize, 1.0), (0, 0.0)]
    }
}

/// A cylindrical FFD grid (course V.5).
#[derive(Clone, Debug, PartialEq)]
pub struct CylindricalFfd {
    lattice: ControlLattice,
}

impl std::ops::Deref for CylindricalFfd {
    type Target = ControlLattice;

    fn deref(&self) -> &ControlLattice {
        &self.lattice
    }
}

impl std::ops::DerefMut for CylindricalFfd {
    fn deref_mut(&mut self) -> &mut ControlLattice {
        &mut self.lattice
    }
}

impl CylindricalFfd {
    /// The undisplaced grid `P_ijk = (i, j, k)` with `divisions = [l, m, n]` (`l, n >= 1`,
    /// `m >= 3` angular points) on `frame`.
    ///
    /// # Errors
    /// A degenerate frame or divisions out of range.
    pub fn new(frame: Parallelepiped, divisions: [usize; 3]) -> Result<Self, DeformError> {
        frame.validate("cylindrical FFD")?;
        check_divisions(divisions)?;
        let [l, m, n] = divisions;
        if m < 3 {
            return Err(DeformError::InvalidCount {
                what: "angular control points m".into(),
                requirement: "at least 3".into(),
                value: m,
            });
        }
        let mut points = Vec::with_capacity((l + 1) * m * (n + 1));
        for i in 0..=l {
            for j in 0..m {
                for k in 0..=n {
                    points.push(DVec3::new(i as f64, j as f64, k as f64));
                }
            }
        }
        Ok(Self {
            lattice: ControlLattice {
                frame,
                divisions,
                counts: [l + 1, m, n + 1],
                points,
            },
        })
    }

    /// The undisplaced grid filling the cylinder of axis from `base` along `axis` (any length,
    /// normalised here), `radius` and `height`: `U = height/n` along the axis,
    /// `S, T = radius/l` along two perpendicular unit vectors with `S x T` along the axis.
    ///
    /// # Errors
    /// A zero axis, a radius or height not positive, or divisions out of range.
    pub fn around(
        base: DVec3,
        axis: DVec3,
        radius: f64,
        height: f64,
        divisions: [usize; 3],
    ) -> Result<Self, DeformError> {
        let [l, _, n] = divisions;
        let up = axis.normalize_or_zero();
        let helper = if up.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let e1 = helper.cross(up).normalize_or_zero();
        let e2 = up.cross(e1);
        let (radial, step) = (radius / l.max(1) as f64, height / n.max(1) as f64);
        Self::new(
            Parallelepiped {
                origin: base,
                s: e1 * radial,
                t: e2 * radial,
                u: up * step,
            },
            divisions,
        )
    }

    /// A grid with given control points `(r, a, h)`, in [`ControlLattice::index`] order.
    ///
    /// # Errors
    /// As [`CylindricalFfd::new`], the wrong number of points or a point not finite.
    pub fn from_points(
        frame: Parallelepiped,
        divisions: [usize; 3],
        points: Vec<DVec3>,
    ) -> Result<Self, DeformError> {
        let lattice = Self::new(frame, divisions)?
            .lattice
            .with_points("cylindrical FFD control points", points)?;
        Ok(Self { lattice })
    }

    /// The cylindrical coordinates `(r, a, h)` of a world point.
    #[must_use]
    pub fn cylindrical(&self, p: DVec3) -> DVec3 {
        let l = self.frame.local(p);
        let m = self.divisions[1] as f64;
        let mut alpha = l.y.atan2(l.x);
        if alpha < 0.0 {
            alpha += TAU;
        }
        let a = alpha * m / TAU;
        DVec3::new(l.x.hypot(l.y), if a >= m { a - m } else { a }, l.z)
    }

    /// The world point of cylindrical coordinates `c = (r, a, h)`.
    #[must_use]
    pub fn world(&self, c: DVec3) -> DVec3 {
        let phi = TAU * c.y / self.divisions[1] as f64;
        let (sin, cos) = phi.sin_cos();
        self.frame.world(DVec3::new(c.x * cos, c.x * sin, c.z))
    }

    /// Course V.6 on this grid: control points moved by the global deformation `d` in world
    /// space, read back in cylindrical coordinates with each angle unwrapped to the one
    /// nearest its old value; a point that lands on the axis keeps its old angle, and one
    /// given with a negative radius keeps that form (`(-r, a + m/2)`), so the identity gives
    /// back every point.
    ///
    /// # Errors
    /// A deformed control point that is not finite.
    pub fn deformed_by(&self, d: &impl Deform) -> Result<Self, DeformError> {
        let m = self.divisions[1] as f64;
        let points: Vec<DVec3> = self
            .points
            .iter()
            .map(|&c| {
                let mut moved = self.cylindrical(d.map(self.world(c)));
                // A point given with a negative radius (moved inwards past the axis) keeps that
                // form: (r, a) and (-r, a + m/2) are the same point.
                if c.x < 0.0 {
                    moved = DVec3::new(-moved.x, moved.y + 0.5 * m, moved.z);
                }
                // On the axis the angle is undefined (read back as 0): the point keeps its own,
                // so the radial layer i = 0 is not collapsed onto a = 0.
                let turn = if moved.x.abs() > ON_AXIS {
                    (moved.y - c.y + 0.5 * m).rem_euclid(m) - 0.5 * m
                } else {
                    0.0
                };
                DVec3::new(moved.x, c.y + turn, moved.z)
            })
            .collect();
        let lattice = self
            .lattice
            .clone()
            .with_points("globally deformed cylindrical control point", points)?;
        Ok(Self { lattice })
    }

    /// Displacement `D` of layer `(i, j, k)` with phantom radial and height layers and the
    /// angular index wrapped.
    fn displacement(&self, i: isize, j: isize, k: isize) -> DVec3 {
        let [l, m, n] = self.divisions;
        let jw = j.rem_euclid(m as isize) as usize;
        let mut d = DVec3::ZERO;
        for (ii, wi) in layers(i, l) {
            for (kk, wk) in layers(k, n) {
                if wi * wk != 0.0 {
                    let idx = (ii * m + jw) * (n + 1) + kk;
                    d += wi * wk * (self.points[idx] - DVec3::new(ii as f64, jw as f64, kk as f64));
                }
            }
        }
        d
    }

    /// The blended displacement and its derivatives `d/dr, d/da, d/dh` at `c = (r, a, h)`.
    fn blend(&self, c: DVec3) -> (DVec3, [DVec3; 3]) {
        let [l, m, n] = self.divisions;
        let (i0, wr) = span(c.x, l);
        let (k0, wh) = span(c.z, n);
        let (j0, wa) = span(c.y, m);
        let ((nr, dr), (na, da), (nh, dh)) = (cubic_basis(wr), cubic_basis(wa), cubic_basis(wh));
        let mut d = DVec3::ZERO;
        let mut g = [DVec3::ZERO; 3];
        for ii in 0..4 {
            for jj in 0..4 {
                for kk in 0..4 {
                    let disp = self.displacement(
                        i0 as isize + ii as isize - 1,
                        j0 as isize + jj as isize - 1,
                        k0 as isize + kk as isize - 1,
                    );
                    d += nr[ii] * na[jj] * nh[kk] * disp;
                    g[0] += dr[ii] * na[jj] * nh[kk] * disp;
                    g[1] += nr[ii] * da[jj] * nh[kk] * disp;
                    g[2] += nr[ii] * na[jj] * dh[kk] * disp;
                }
            }
        }
        (d, g)
    }

    /// Whether cylindrical coordinates lie in the grid.
    fn inside(&self, c: DVec3) -> bool {
        let [l, _, n] = self.divisions;
        c.x <= l as f64 && c.z >= 0.0 && c.z <= n as f64
    }
}

impl Deform for CylindricalFfd {
    fn map(&self, p: DVec3) -> DVec3 {
        let c = self.cylindrical(p);
        if !self.inside(c) {
            return p;
        }
        self.world(c + self.blend(c).0)
    }

    /// `J = [S T U] L [S T U]^-1`, with `L = d(s', t', u')/d(s, t, u)` the sum over the
    /// cylindrical components `Y` (of the image) and `X` (of the point) of
    /// `v_Y (dG_Y/dX) w_X^T`: the columns `v` of `d(s', t', u')/d(r', a', h')`
    /// (`e_r' = (cos phi', sin phi', 0)`, `(r'/c) e_phi'`, `e_h`), the rows `w` of
    /// `d(r, a, h)/d(s, t, u)` (`e_r`, `(c/r) e_alpha`, `e_h`), `c = m / (2 pi)`, and
    /// `dG/dX = I + dD/dX`. The angular pair is formed as `(r'/r) = 1 + D_r / r` so that an
    /// undisplaced grid gives `L = I` exactly.
    fn jacobian(&self, p: DVec3) -> DMat3 {
        let mut c = self.cylindrical(p);
        if !self.inside(c) {
            return DMat3::IDENTITY;
        }
        if c.x == 0.0 {
            c = DVec3::new(AXIS_RADIUS, 0.0, c.z);
        }
        let (d, g) = self.blend(c);
        let m = self.divisions[1] as f64;
        let per = m / TAU;
        let alpha = c.y / per;
        let phi = (c.y + d.y) / per;
        let (e_r, e_alpha) = (
            DVec3::new(alpha.cos(), alpha.sin(), 0.0),
            DVec3::new(-alpha.sin(), alpha.cos(), 0.0),
        );
        let (e_rp, e_phi) = (
            DVec3::new(phi.cos(), phi.sin(), 0.0),
            DVec3::new(-phi.sin(), phi.cos(), 0.0),
        );
        let r_image = c.x + d.x;
        let ratio = 1.0 + d.x / c.x;
        // Image columns v_Y and point rows w_X (without the factors handled together).
        let v = [e_rp, e_phi * (r_image / per), DVec3::Z];
        let w = [e_r, e_alpha * (per / c.x), DVec3::Z];
        let mut l = DMat3::ZERO;
        for (y, vy) in v.iter().enumerate() {
            for (x, wx) in w.iter().enumerate() {
                let dg = g[x][y] + if x == y { 1.0 } else { 0.0 };
                l += if (x, y) == (1, 1) {
                    outer(e_phi * (ratio * dg), e_alpha)
                } else {
                    outer(*vy * dg, *wx)
                };
            }
        }
        self.frame.edges() * l * self.frame.inverse_edges()
    }

    fn inverse(&self, _p: DVec3) -> Option<DVec3> {
        None
    }
}
