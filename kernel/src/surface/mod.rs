//! Parametric surfaces (course III.4, II.2.3, II.7) and their tessellation into meshes.
//!
//! A surface is `p(s, t)` on a rectangle of parameters (course III.4.1), with the partial
//! derivatives `dp/ds`, `dp/dt` and the normal `n = normalize(dp/ds x dp/dt)`
//! ([`ParametricSurface`]). Types:
//!
//! - [`BezierSurface`] and [`BSplineSurface`]: tensor products (course III.4.2, III.4.3; the
//!   thesis' `SBSPLINE`), control point `P_ij` at index `i * count_t + j` (`i` along `s`, `j`
//!   along `t`: geomdl's `ctrlpts` order with `size_u = count_s`, `size_v = count_t`).
//! - [`BilinearSurface`] (the thesis' `SBILINEAL`) and [`RuledSurface`] between two B-spline
//!   curves (the thesis' `SBIPARAMETRICA`).
//! - [`RevolutionSurface`]: a B-spline profile rotated about the x, y or z axis (the thesis'
//!   `SREVOLUCION`).
//! - [`TranslationalSweep`], [`RotationalSweep`], [`ConicalSweep`]: solids swept by a closed
//!   plane curve (course II.7.1 - II.7.3), with caps.
//!
//! One-call builders taking plain parameters: [`bspline_surface_mesh`],
//! [`bezier_surface_mesh`], [`bilinear_mesh`], [`ruled_mesh`], [`revolution_mesh`]; the sweeps'
//! `solid` methods (their curve from [`BSplineCurve::periodic`] of a closed control polygon).
//!
//! [`tessellate`] samples any of them on a `(divisions_s + 1) x (divisions_t + 1)` grid into a
//! [`Mesh`] with per-vertex normals (the surface's analytic normal) and uvs (`u` along `s`,
//! `v` along `t`, both in `[0, 1]`). Triangles are counter-clockwise seen from the side the
//! normal `dp/ds x dp/dt` points to. Triangles with two coincident corners (at a pole or a
//! collapsed edge) are dropped, and a surface closed in `s` gets a seam whose two columns are
//! bit-identical, so welding equal positions gives a watertight mesh.
//!
//! The thesis' curve types read as: `UNIFORME` = [`KnotVector::uniform`], `NO_UNIFORME` =
//! [`KnotVector::open_uniform`] (clamped; the thesis' example "montania1" needs its borders
//! interpolated). This is our reading: the thesis does not define its knots.
//!
//! [`BSplineCurve::periodic`]: crate::curve::BSplineCurve::periodic
//! [`KnotVector::uniform`]: crate::curve::KnotVector::uniform
//! [`KnotVector::open_uniform`]: crate::curve::KnotVector::open_uniform

mod build;
mod revolution;
mod simple;
mod sweep;
mod tensor;

use glam::{DVec3, Vec2, Vec3};

use crate::curve::CurveError;
use crate::mesh::Mesh;

pub use build::{
    bezier_surface_mesh, bilinear_mesh, bspline_surface_mesh, revolution_mesh, ruled_mesh,
};
pub use revolution::{Axis, RevolutionSurface};
pub use simple::{BilinearSurface, RuledSurface};
pub use sweep::{ConicalSweep, RotationalSweep, TranslationalSweep, MAX_CAP_SAMPLES};
pub use tensor::{BSplineSurface, BezierSurface};

/// Most vertices [`tessellate`] builds (64 Mi); larger divisions are refused.
pub const MAX_TESSELLATION_VERTICES: u64 = 1 << 26;

/// What is wrong with a surface's definition, a parameter or a tessellation request.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SurfaceError {
    /// A curve of the surface is invalid.
    #[error(transparent)]
    Curve(#[from] CurveError),
    /// The control grid does not have `count_s * count_t` points.
    #[error("a {count_s} x {count_t} control grid needs {expected} points, got {found}")]
    ControlGrid {
        /// Points along `s`.
        count_s: usize,
        /// Points along `t`.
        count_t: usize,
        /// `count_s * count_t`.
        expected: usize,
        /// Points given.
        found: usize,
    },
    /// A point or vector has a NaN or infinite coordinate.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A real parameter is out of its range.
    #[error("{what} must be {requirement}, got {value}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// `(s, t)` is outside the surface's parameter rectangle (or NaN).
    #[error("parameter ({s}, {t}) is outside the domain [{s0}, {s1}] x [{t0}, {t1}]")]
    ParameterOutOfDomain {
        /// `s` given.
        s: f64,
        /// `t` given.
        t: f64,
        /// Domain start in `s`.
        s0: f64,
        /// Domain end in `s`.
        s1: f64,
        /// Domain start in `t`.
        t0: f64,
        /// Domain end in `t`.
        t1: f64,
    },
    /// A number of divisions is too small.
    #[error("{what} must be at least {minimum}, got {value}")]
    TooFewDivisions {
        /// Which parameter.
        what: &'static str,
        /// Smallest accepted value.
        minimum: u32,
        /// The value given.
        value: u32,
    },
    /// A number of divisions is too large.
    #[error("{what} must be at most {maximum}, got {value}")]
    TooManyDivisions {
        /// Which parameter.
        what: &'static str,
        /// Largest accepted value.
        maximum: u32,
        /// The value given.
        value: u32,
    },
    /// A tessellation would have too many vertices.
    #[error("{count} vertices exceed the limit of {limit}")]
    TooManyVertices {
        /// Vertices asked for (`u128`: `(u32::MAX + 1)^2` does not fit `u64`).
        count: u128,
        /// The limit.
        limit: u64,
    },
    /// The tessellation would not fit the host memory budget.
    #[error(transparent)]
    Memory(#[from] crate::memory::MemoryError),
    /// The curve of a sweep is not closed.
    #[error("the swept curve is not closed: its ends are {gap} apart")]
    NotClosed {
        /// Distance between `C(start)` and `C(end)`.
        gap: f64,
    },
    /// The region of a rotational sweep touches or crosses the rotation axis.
    #[error("the control points of a rotational sweep must lie strictly on one side of the axis")]
    CrossesAxis,
    /// A cap could not be triangulated: the sampled curve is not a simple polygon.
    #[error("the swept curve, sampled at {samples} points, is not a simple polygon")]
    NotSimple {
        /// Number of samples.
        samples: usize,
    },
}

/// Parameter rectangle `[s0, s1] x [t0, t1]` of a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParameterDomain {
    /// `[s0, s1]`.
    pub s: (f64, f64),
    /// `[t0, t1]`.
    pub t: (f64, f64),
}

impl ParameterDomain {
    /// `Err(ParameterOutOfDomain)` unless `(s, t)` is in the rectangle.
    ///
    /// # Errors
    /// [`SurfaceError::ParameterOutOfDomain`] (also for NaN).
    pub fn check(&self, s: f64, t: f64) -> Result<(), SurfaceError> {
        let inside = |x: f64, (a, b): (f64, f64)| x >= a && x <= b;
        if inside(s, self.s) && inside(t, self.t) {
            Ok(())
        } else {
            Err(self.out_of_domain(s, t))
        }
    }

    /// The [`SurfaceError::ParameterOutOfDomain`] for `(s, t)`.
    pub(crate) fn out_of_domain(&self, s: f64, t: f64) -> SurfaceError {
        SurfaceError::ParameterOutOfDomain {
            s,
            t,
            s0: self.s.0,
            s1: self.s.1,
            t0: self.t.0,
            t1: self.t.1,
        }
    }
}

/// A point of a surface with its first partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// `p(s, t)`.
    pub position: DVec3,
    /// `dp/ds`.
    pub ds: DVec3,
    /// `dp/dt`.
    pub dt: DVec3,
}

impl SurfacePoint {
    /// `normalize(dp/ds x dp/dt)`, or `None` where the parametrisation is degenerate: the two
    /// partials are parallel or one is zero (the sine of their angle below `1e-9`).
    #[must_use]
    pub fn normal(&self) -> Option<DVec3> {
        let n = self.ds.cross(self.dt);
        let scale = self.ds.length() * self.dt.length();
        (scale > 0.0 && n.length() > 1e-9 * scale).then(|| n / n.length())
    }
}

/// A parametric surface `p(s, t)` (course III.4.1).
pub trait ParametricSurface {
    /// The parameter rectangle.
    #[must_use]
    fn domain(&self) -> ParameterDomain;

    /// `p(s, t)`, `dp/ds` and `dp/dt`.
    ///
    /// # Errors
    /// [`SurfaceError::ParameterOutOfDomain`].
    fn evaluate(&self, s: f64, t: f64) -> Result<SurfacePoint, SurfaceError>;

    /// The unit normal `normalize(dp/ds x dp/dt)`. Where that is degenerate (a pole, a
    /// collapsed edge) the limit is approximated by the average of the normals at the points
    /// moved by `1e-6` of the domain towards its interior in `s`, in `t` and in both; `None` if
    /// those are degenerate too.
    ///
    /// # Errors
    /// [`SurfaceError::ParameterOutOfDomain`].
    fn normal(&self, s: f64, t: f64) -> Result<Option<DVec3>, SurfaceError> {
        let point = self.evaluate(s, t)?;
        if let Some(n) = point.normal() {
            return Ok(Some(n));
        }
        let d = self.domain();
        let inward = |x: f64, (a, b): (f64, f64)| {
            let h = 1e-6 * (b - a);
            if x - a < b - x {
                x + h
            } else {
                x - h
            }
        };
        let (s1, t1) = (inward(s, d.s), inward(t, d.t));
        let mut sum = DVec3::ZERO;
        for (a, b) in [(s1, t), (s, t1), (s1, t1)] {
            if let Some(n) = self.evaluate(a, b)?.normal() {
                sum += n;
            }
        }
        Ok(sum.try_normalize())
    }

    /// Whether `p(s0, t) = p(s1, t)` for every `t` (a full revolution, a closed swept curve):
    /// [`tessellate`] then makes the last column of vertices a bit-identical copy of the first.
    #[must_use]
    fn closed_in_s(&self) -> bool {
        false
    }

    /// Whether `p(s, t0) = p(s, t1)` for every `s`: the last row of vertices is then a copy of
    /// the first.
    #[must_use]
    fn closed_in_t(&self) -> bool {
        false
    }
}

/// `x` mapped from `[a, b]` onto `[0, 1]`.
fn unit(x: f64, (a, b): (f64, f64)) -> f64 {
    (x - a) / (b - a)
}

/// Checks the divisions and returns the vertex count `(ns + 1) (nt + 1)`.
fn grid_vertex_count(divisions_s: u32, divisions_t: u32) -> Result<usize, SurfaceError> {
    for (what, value) in [("divisions_s", divisions_s), ("divisions_t", divisions_t)] {
        if value == 0 {
            return Err(SurfaceError::TooFewDivisions {
                what,
                minimum: 1,
                value,
            });
        }
    }
    // In u128: (u32::MAX + 1)^2 = 2^64 wraps to 0 in u64 (issue 11 item 4).
    let count = (u128::from(divisions_s) + 1) * (u128::from(divisions_t) + 1);
    if count > u128::from(MAX_TESSELLATION_VERTICES) {
        return Err(SurfaceError::TooManyVertices {
            count,
            limit: MAX_TESSELLATION_VERTICES,
        });
    }
    crate::mesh::check_mesh_memory("surface", count)?;
    // Fits: below 2^26.
    Ok(count as usize)
}

/// `f64` position to `f32`, with `-0.0` made `+0.0` so equal positions are bit-identical.
fn to_f32(p: DVec3) -> Vec3 {
    p.as_vec3() + Vec3::ZERO
}

/// Samples `surface` at `s_i = s0 + (s1 - s0) i / divisions_s`, `t_j` likewise (the ends
/// exactly), vertex `i * (divisions_t + 1) + j`, uv `((s_i - s0) / (s1 - s0), (t_j - t0) /
/// (t1 - t0))`, normal `normalize(dp/ds x dp/dt)`, or [`ParametricSurface::normal`] where that
/// is degenerate (zero where undefined). Each cell gives
/// the triangles `(i, j), (i+1, j), (i+1, j+1)` and `(i, j), (i+1, j+1), (i, j+1)`,
/// counter-clockwise around `dp/ds x dp/dt`; triangles with two equal corner positions are
/// dropped. A surface closed in `s` (or `t`) gets a last column (row) copied from the first.
/// Material 0.
///
/// # Errors
/// [`SurfaceError::TooFewDivisions`] (a division count of 0),
/// [`SurfaceError::TooManyVertices`] (above [`MAX_TESSELLATION_VERTICES`]), and any
/// evaluation error.
pub fn tessellate(
    surface: &(impl ParametricSurface + ?Sized),
    divisions_s: u32,
    divisions_t: u32,
) -> Result<Mesh, SurfaceError> {
    let count = grid_vertex_count(divisions_s, divisions_t)?;
    let (ns, nt) = (divisions_s as usize, divisions_t as usize);
    let domain = surface.domain();
    let mut mesh = Mesh {
        positions: Vec::with_capacity(count),
        normals: Vec::with_capacity(count),
        uvs: Vec::with_capacity(count),
        ..Mesh::default()
    };
    for i in 0..=ns {
        let s = crate::curve::lerp_index(domain.s.0, domain.s.1, i, ns);
        for j in 0..=nt {
            let t = crate::curve::lerp_index(domain.t.0, domain.t.1, j, nt);
            let copy = if i == ns && surface.closed_in_s() {
                Some(j)
            } else if j == nt && surface.closed_in_t() {
                Some(i * (nt + 1))
            } else {
                None
            };
            if let Some(k) = copy {
                mesh.positions.push(mesh.positions[k]);
                mesh.normals.push(mesh.normals[k]);
            } else {
                let p = surface.evaluate(s, t)?;
                // The surface's own `normal` only where the cross product is degenerate.
                let normal = match p.normal() {
                    Some(n) => n,
                    None => surface.normal(s, t)?.unwrap_or(DVec3::ZERO),
                };
                mesh.positions.push(to_f32(p.position));
                mesh.normals.push(normal.as_vec3());
            }
            mesh.uvs.push(Vec2::new(
                unit(s, domain.s) as f32,
                unit(t, domain.t) as f32,
            ));
        }
    }
    let index = |i: usize, j: usize| (i * (nt + 1) + j) as u32;
    for i in 0..ns {
        for j in 0..nt {
            let (a, b, c, d) = (
                index(i, j),
                index(i + 1, j),
                index(i + 1, j + 1),
                index(i, j + 1),
            );
            for tri in [[a, b, c], [a, c, d]] {
                let p = tri.map(|v| mesh.positions[v as usize]);
                if p[0] != p[1] && p[1] != p[2] && p[2] != p[0] {
                    mesh.triangles.push(tri);
                }
            }
        }
    }
    mesh.materials = vec![0; mesh.triangles.len()];
    Ok(mesh)
}

#[cfg(test)]
pub(crate) mod test_support {
    //! Checks shared by the surface and terrain tests.

    use std::collections::HashMap;

    use glam::DVec3;

    use super::ParametricSurface;
    use crate::mesh::Mesh;

    /// Checks that welding equal positions leaves every edge shared by exactly two
    /// triangles that traverse it in opposite directions (a closed, consistently oriented
    /// surface). Returns the number of welded vertices.
    pub fn assert_watertight(mesh: &Mesh) -> usize {
        let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
        let weld: Vec<u32> = mesh
            .positions
            .iter()
            .map(|p| {
                let key = p.to_array().map(f32::to_bits);
                let next = ids.len() as u32;
                *ids.entry(key).or_insert(next)
            })
            .collect();
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &mesh.triangles {
            let w = t.map(|v| weld[v as usize]);
            assert!(
                w[0] != w[1] && w[1] != w[2] && w[0] != w[2],
                "degenerate triangle {t:?}"
            );
            for e in 0..3 {
                *edges.entry((w[e], w[(e + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            assert_eq!(n, 1, "directed edge {a}->{b} used {n} times");
            assert_eq!(
                edges.get(&(b, a)),
                Some(&1),
                "edge {a}->{b} has no opposite: hole"
            );
        }
        ids.len()
    }

    /// Signed volume `sum p0 . (p1 x p2) / 6` in `f64`.
    pub fn signed_volume(mesh: &Mesh) -> f64 {
        mesh.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| mesh.positions[v as usize].as_dvec3());
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Checks, at a grid of interior parameters, that the normal is a unit vector
    /// perpendicular to both partial derivatives.
    pub fn assert_normals_perpendicular(surface: &impl ParametricSurface, n: usize) {
        let d = surface.domain();
        for i in 0..=n {
            for j in 0..=n {
                let s = d.s.0 + (d.s.1 - d.s.0) * (i as f64 + 0.5) / (n as f64 + 1.0);
                let t = d.t.0 + (d.t.1 - d.t.0) * (j as f64 + 0.5) / (n as f64 + 1.0);
                let p = surface.evaluate(s, t).unwrap();
                let Some(normal) = surface.normal(s, t).unwrap() else {
                    continue;
                };
                assert!((normal.length() - 1.0).abs() < 1e-12);
                for (name, v) in [("ds", p.ds), ("dt", p.dt)] {
                    let cos = normal.dot(v) / v.length().max(1e-300);
                    assert!(cos.abs() < 1e-9, "normal . {name} = {cos} at ({s}, {t})");
                }
            }
        }
    }

    /// Checks the analytic partial derivatives against central differences at interior
    /// parameters.
    pub fn assert_partials_match_differences(surface: &impl ParametricSurface, n: usize, tol: f64) {
        let d = surface.domain();
        let hs = 1e-6 * (d.s.1 - d.s.0);
        let ht = 1e-6 * (d.t.1 - d.t.0);
        for i in 0..n {
            for j in 0..n {
                let s = d.s.0 + (d.s.1 - d.s.0) * (i as f64 + 0.37) / n as f64;
                let t = d.t.0 + (d.t.1 - d.t.0) * (j as f64 + 0.41) / n as f64;
                let p = surface.evaluate(s, t).unwrap();
                let pos = |a: f64, b: f64| surface.evaluate(a, b).unwrap().position;
                let fd_s = (pos(s + hs, t) - pos(s - hs, t)) / (2.0 * hs);
                let fd_t = (pos(s, t + ht) - pos(s, t - ht)) / (2.0 * ht);
                let scale = 1.0 + p.ds.length() + p.dt.length();
                assert!(
                    (fd_s - p.ds).length() < tol * scale,
                    "ds at ({s},{t}): {fd_s} vs {}",
                    p.ds
                );
                assert!(
                    (fd_t - p.dt).length() < tol * scale,
                    "dt at ({s},{t}): {fd_t} vs {}",
                    p.dt
                );
            }
        }
    }

    /// A unit-free check that a mesh's vertex normals agree with its triangles' winding: the
    /// sum over triangles of `face normal . mean vertex normal` is positive for all but a few.
    pub fn assert_winding_matches_normals(mesh: &Mesh) {
        let mut bad = 0;
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize].as_dvec3());
            let face = (b - a).cross(c - a);
            let vn: DVec3 = t.iter().map(|&v| mesh.normals[v as usize].as_dvec3()).sum();
            if face.dot(vn) <= 0.0 {
                bad += 1;
            }
        }
        assert!(
            bad * 100 <= mesh.triangles.len(),
            "{bad} of {} triangles wound against their normals",
            mesh.triangles.len()
        );
    }
}

#[cfg(test)]
mod size_limits {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn the_largest_divisions_are_refused_not_wrapped() {
        // (2^32)^2 = 2^64 wrapped to 0 in u64 and passed the limit.
        match grid_vertex_count(u32::MAX, u32::MAX) {
            Err(SurfaceError::TooManyVertices { count, .. }) => assert_eq!(count, 1u128 << 64),
            other => panic!("expected TooManyVertices, got {other:?}"),
        }
    }

    proptest! {
        /// Every pair of divisions up to `u32::MAX` gives the exact count or the limit error.
        #[test]
        fn grid_vertex_count_is_exact_or_refused(
            s in prop_oneof![1u32..9000, 1u32..],
            t in prop_oneof![1u32..9000, 1u32..],
        ) {
            let exact = (u128::from(s) + 1) * (u128::from(t) + 1);
            match grid_vertex_count(s, t) {
                Ok(n) => prop_assert_eq!(n as u128, exact),
                Err(SurfaceError::TooManyVertices { count, limit }) => {
                    prop_assert_eq!(count, exact);
                    prop_assert!(count > u128::from(limit));
                }
                Err(e) => prop_assert!(false, "unexpected {e}"),
            }
        }
    }
}
