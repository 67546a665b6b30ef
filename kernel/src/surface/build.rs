//! One-call mesh builders for the thesis' object types (Appendix A), taking plain parameters.

use glam::DVec3;

use super::{
    tessellate, Axis, BSplineSurface, BezierSurface, BilinearSurface, RevolutionSurface,
    RuledSurface, SurfaceError,
};
use crate::curve::{BSplineCurve3, KnotKind, KnotVector};
use crate::mesh::Mesh;

/// The mesh of a tensor-product B-spline surface (the thesis' `SBSPLINE`): a
/// `count_u x count_v` control grid (`P_ij` at `i * count_v + j`), orders `order_u`,
/// `order_v` (degree + 1), knot vectors of kinds `kind_u`, `kind_v` (`UNIFORME` =
/// [`KnotKind::Uniform`], `NO_UNIFORME` = [`KnotKind::OpenUniform`]), tessellated into
/// `divisions_u x divisions_v` cells ([`tessellate`]).
///
/// # Errors
/// Invalid orders or knots ([`SurfaceError::Curve`]), [`SurfaceError::ControlGrid`],
/// [`SurfaceError::NonFinite`], tessellation errors.
#[allow(clippy::too_many_arguments)]
pub fn bspline_surface_mesh(
    points: Vec<DVec3>,
    count_u: usize,
    count_v: usize,
    (order_u, kind_u): (usize, &KnotKind),
    (order_v, kind_v): (usize, &KnotKind),
    divisions_u: u32,
    divisions_v: u32,
) -> Result<Mesh, SurfaceError> {
    // The grid first: the knot vectors are as long as the counts, which the points bound.
    super::tensor::check_grid(&points, count_u, count_v)?;
    let knots_u = KnotVector::from_kind(kind_u, order_u, count_u)?;
    let knots_v = KnotVector::from_kind(kind_v, order_v, count_v)?;
    tessellate(
        &BSplineSurface::new(points, knots_u, knots_v)?,
        divisions_u,
        divisions_v,
    )
}

/// The mesh of a tensor-product Bezier surface of a `count_u x count_v` control grid
/// (`P_ij` at `i * count_v + j`), tessellated into `divisions_u x divisions_v` cells.
///
/// # Errors
/// [`SurfaceError::ControlGrid`], [`SurfaceError::NonFinite`], tessellation errors.
pub fn bezier_surface_mesh(
    points: Vec<DVec3>,
    count_u: usize,
    count_v: usize,
    divisions_u: u32,
    divisions_v: u32,
) -> Result<Mesh, SurfaceError> {
    tessellate(
        &BezierSurface::new(points, count_u, count_v)?,
        divisions_u,
        divisions_v,
    )
}

/// The mesh of the bilinear surface of four corners in the order `p00, p10, p01, p11` (the
/// thesis' `SBILINEAL`; `p(s, t)` as [`BilinearSurface`]), in `divisions_u x divisions_v` cells.
///
/// # Errors
/// [`SurfaceError::NonFinite`], tessellation errors.
pub fn bilinear_mesh(
    corners: [DVec3; 4],
    divisions_u: u32,
    divisions_v: u32,
) -> Result<Mesh, SurfaceError> {
    let [p00, p10, p01, p11] = corners;
    tessellate(
        &BilinearSurface::new(p00, p10, p01, p11)?,
        divisions_u,
        divisions_v,
    )
}

/// The mesh of the ruled surface between two B-spline curves of the same order and knot kind
/// (the thesis' `SBIPARAMETRICA`: its `NUM_PUNTOS_U` points per curve, `ORDEN_U`,
/// `TIPO_CURVA_EJE_U`), `divisions_u` cells along the curves and `divisions_v` across.
///
/// # Errors
/// Invalid curves ([`SurfaceError::Curve`]), tessellation errors.
pub fn ruled_mesh(
    curve0: Vec<DVec3>,
    curve1: Vec<DVec3>,
    order: usize,
    kind: &KnotKind,
    divisions_u: u32,
    divisions_v: u32,
) -> Result<Mesh, SurfaceError> {
    let curve = |points: Vec<DVec3>| {
        let knots = KnotVector::from_kind(kind, order, points.len())?;
        BSplineCurve3::new(points, knots)
    };
    tessellate(
        &RuledSurface::new(curve(curve0)?, curve(curve1)?),
        divisions_u,
        divisions_v,
    )
}

/// The mesh of the surface of revolution of a B-spline profile (the thesis' `SREVOLUCION`:
/// `NUM_PUNTOS_V` profile points, `ORDEN_V`, `TIPO_CURVA_EJE_V`, `EJE_REVOLUCION`), with
/// `divisions_u` cells around the axis and `divisions_v` along the profile. The thesis'
/// `NUM_PUNTOS_U = 0` ("no B-spline fitted") is `order = 2` with [`KnotKind::OpenUniform`]
/// (the polyline through the points).
///
/// # Errors
/// Invalid profile ([`SurfaceError::Curve`]), tessellation errors.
pub fn revolution_mesh(
    profile: Vec<DVec3>,
    order: usize,
    kind: &KnotKind,
    axis: Axis,
    divisions_u: u32,
    divisions_v: u32,
) -> Result<Mesh, SurfaceError> {
    let knots = KnotVector::from_kind(kind, order, profile.len())?;
    let surface = RevolutionSurface::new(BSplineCurve3::new(profile, knots)?, axis);
    tessellate(&surface, divisions_u, divisions_v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::test_support::{assert_watertight, assert_winding_matches_normals};

    #[test]
    fn thesis_examples_build() {
        // "montania1" of the thesis (Appendix A.6), its garbled "(-500 1000,-500)" read as
        // (-500, 1000, -500) and the missing 25th point as (1000, -200, 1000).
        let rows = [
            [
                (-1000.0, 0.0, -1000.0),
                (-500.0, 0.0, -1000.0),
                (0.0, 0.0, -1000.0),
                (500.0, 0.0, -1000.0),
                (1000.0, 0.0, -1000.0),
            ],
            [
                (-1500.0, 0.0, -500.0),
                (-500.0, 1000.0, -500.0),
                (0.0, 0.0, 500.0),
                (500.0, 800.0, -500.0),
                (1000.0, 0.0, -500.0),
            ],
            [
                (-1500.0, 0.0, -250.0),
                (-500.0, 50.0, 250.0),
                (0.0, 0.0, 0.0),
                (500.0, 100.0, -250.0),
                (1000.0, 0.0, -250.0),
            ],
            [
                (-1500.0, 0.0, 500.0),
                (-500.0, 0.0, 500.0),
                (0.0, 0.0, 500.0),
                (500.0, 0.0, 500.0),
                (1000.0, 0.0, 500.0),
            ],
            [
                (-1000.0, -200.0, 1000.0),
                (-500.0, -200.0, 1000.0),
                (0.0, -200.0, 1000.0),
                (500.0, -200.0, 1000.0),
                (1000.0, -200.0, 1000.0),
            ],
        ];
        let points: Vec<DVec3> = rows
            .iter()
            .flatten()
            .map(|&(x, y, z)| DVec3::new(x, y, z))
            .collect();
        let clamped = KnotKind::OpenUniform;
        let mesh = bspline_surface_mesh(points.clone(), 5, 5, (3, &clamped), (3, &clamped), 30, 30)
            .unwrap();
        mesh.validate().unwrap();
        assert_eq!(mesh.positions.len(), 31 * 31);
        // Clamped in both directions: the corners are interpolated.
        assert_eq!(mesh.positions[0], glam::Vec3::new(-1000.0, 0.0, -1000.0));
        assert!(
            bspline_surface_mesh(points.clone(), 5, 4, (3, &clamped), (3, &clamped), 30, 30)
                .is_err()
        );
        assert!(bspline_surface_mesh(points, 5, 5, (6, &clamped), (3, &clamped), 30, 30).is_err());

        let square = [DVec3::ZERO, DVec3::X, DVec3::Z, DVec3::new(1.0, 0.0, 1.0)];
        let quad = bilinear_mesh(square, 4, 4).unwrap();
        assert_winding_matches_normals(&quad);
        assert!(bezier_surface_mesh(vec![DVec3::ZERO; 6], 2, 3, 4, 4).is_ok());
        let c0 = vec![DVec3::ZERO, DVec3::X, DVec3::new(2.0, 1.0, 0.0)];
        let c1 = vec![
            DVec3::Z,
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(2.0, 1.0, 1.0),
        ];
        assert!(ruled_mesh(c0, c1, 3, &KnotKind::Uniform, 10, 2).is_ok());
        let profile = vec![
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let closed = revolution_mesh(profile, 2, &KnotKind::OpenUniform, Axis::Y, 16, 9).unwrap();
        assert_watertight(&closed);
    }
}
