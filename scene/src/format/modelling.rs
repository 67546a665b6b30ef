//! The modelling objects of `[[objects]]` (course II and III, the thesis' object types):
//! Bezier and B-spline surfaces, bilinear, ruled and revolution surfaces, the three sweeps of
//! a closed curve, and fractal terrain, each built by `kernel::surface` or `kernel::terrain`.

use glam::{DVec2, DVec3};
use imsynth_kernel::curve::{BSplineCurve2, KnotKind};
use imsynth_kernel::mesh::Mesh;
use imsynth_kernel::surface::{
    bezier_surface_mesh, bilinear_mesh, bspline_surface_mesh, revolution_mesh, ruled_mesh, Axis,
    ConicalSweep, RotationalSweep, TranslationalSweep,
};
use imsynth_kernel::terrain::{fractal_heightfield, fractal_mountain, tin_mesh, Subdivision};

use super::check::{dvec3, finite, invalid, positive, Invalid};
use super::file::{AxisName, KnotsEntry, KnotsName, ObjectEntry, ObjectKind, SubdivisionName};
use super::locate::FieldPath;

/// Defaults of the modelling parameters.
pub mod defaults {
    /// Tessellation cells along u and v (`div_u`, `div_v`).
    pub const DIVISIONS: u32 = 16;
    /// Curve and surface order (cubic).
    pub const ORDER: usize = 4;
    /// Terrain subdivision levels (65 x 65 samples).
    pub const LEVELS: u32 = 6;
    /// Terrain extent in x and z.
    pub const EXTENT: [f64; 2] = [10.0, 10.0];
    /// Terrain initial displacement amplitude.
    pub const AMPLITUDE: f64 = 2.0;
    /// Hurst exponent.
    pub const HURST: f64 = 0.8;
    /// Random seed.
    pub const SEED: u64 = 1;
    /// Terrain vertical error of the Delaunay mesh.
    pub const EPSILON: f64 = 0.05;
    /// Terrain vertex budget.
    pub const MAX_VERTICES: usize = 200_000;
    /// Mountain height.
    pub const MAX_HEIGHT: f64 = 1.0;
}

/// The parameters each modelling kind allows and requires, or `None` for other kinds.
#[must_use]
pub fn params(kind: ObjectKind) -> Option<(&'static [&'static str], &'static [&'static str])> {
    use ObjectKind as K;
    Some(match kind {
        K::BezierSurface => (
            &["points", "count_u", "count_v", "div_u", "div_v"],
            &["points", "count_u", "count_v"],
        ),
        K::BsplineSurface => (
            &[
                "points", "count_u", "count_v", "order_u", "order_v", "knots_u", "knots_v",
                "div_u", "div_v",
            ],
            &["points", "count_u", "count_v"],
        ),
        K::Bilinear => (&["corners", "div_u", "div_v"], &["corners"]),
        K::Ruled => (
            &["curve0", "curve1", "order", "knots", "div_u", "div_v"],
            &["curve0", "curve1"],
        ),
        K::Revolution => (
            &["points", "order", "knots", "axis", "div_u", "div_v"],
            &["points"],
        ),
        K::TranslationalSweep => (
            &["curve", "order", "direction", "distance", "div_u", "div_v"],
            &["curve", "distance"],
        ),
        K::RotationalSweep => (
            &["curve", "order", "angle_deg", "div_u", "div_v"],
            &["curve", "angle_deg"],
        ),
        K::ConicalSweep => (
            &["curve", "order", "apex", "top_scale", "div_u", "div_v"],
            &["curve", "apex"],
        ),
        K::Terrain => (
            &[
                "levels",
                "extent",
                "amplitude",
                "hurst",
                "seed",
                "subdivision",
                "epsilon",
                "max_vertices",
            ],
            &[],
        ),
        K::Heightfield => (
            &[
                "levels",
                "extent",
                "amplitude",
                "hurst",
                "seed",
                "subdivision",
            ],
            &[],
        ),
        K::Mountain => (
            &["corners", "div_u", "div_v", "max_height", "hurst", "seed"],
            &["corners"],
        ),
        _ => return None,
    })
}

/// Which of the modelling fields `entry` sets, for the allowed/required check.
#[must_use]
pub fn present(entry: &ObjectEntry) -> Vec<(&'static str, bool)> {
    vec![
        ("points", entry.points.is_some()),
        ("count_u", entry.count_u.is_some()),
        ("count_v", entry.count_v.is_some()),
        ("order_u", entry.order_u.is_some()),
        ("order_v", entry.order_v.is_some()),
        ("order", entry.order.is_some()),
        ("knots_u", entry.knots_u.is_some()),
        ("knots_v", entry.knots_v.is_some()),
        ("knots", entry.knots.is_some()),
        ("div_u", entry.div_u.is_some()),
        ("div_v", entry.div_v.is_some()),
        ("corners", entry.corners.is_some()),
        ("curve0", entry.curve0.is_some()),
        ("curve1", entry.curve1.is_some()),
        ("axis", entry.axis.is_some()),
        ("curve", entry.curve.is_some()),
        ("direction", entry.direction.is_some()),
        ("distance", entry.distance.is_some()),
        ("angle_deg", entry.angle_deg.is_some()),
        ("apex", entry.apex.is_some()),
        ("top_scale", entry.top_scale.is_some()),
        ("levels", entry.levels.is_some()),
        ("extent", entry.extent.is_some()),
        ("amplitude", entry.amplitude.is_some()),
        ("hurst", entry.hurst.is_some()),
        ("seed", entry.seed.is_some()),
        ("subdivision", entry.subdivision.is_some()),
        ("epsilon", entry.epsilon.is_some()),
        ("max_vertices", entry.max_vertices.is_some()),
        ("max_height", entry.max_height.is_some()),
    ]
}

fn knot_kind(k: Option<&KnotsEntry>) -> KnotKind {
    match k {
        None | Some(KnotsEntry::Named(KnotsName::OpenUniform)) => KnotKind::OpenUniform,
        Some(KnotsEntry::Named(KnotsName::Uniform)) => KnotKind::Uniform,
        Some(KnotsEntry::Explicit(v)) => KnotKind::Explicit(v.clone()),
    }
}

fn points3(path: &FieldPath, name: &str, v: Option<&Vec<[f64; 3]>>) -> Result<Vec<DVec3>, Invalid> {
    let p = path.key(name);
    let v = v.map_or(&[][..], Vec::as_slice);
    v.iter()
        .enumerate()
        .map(|(i, &q)| dvec3(&p.index(i), q))
        .collect()
}

fn curve2(path: &FieldPath, entry: &ObjectEntry) -> Result<BSplineCurve2, Invalid> {
    let p = path.key("curve");
    let pts = entry
        .curve
        .as_deref()
        .unwrap_or_default()
        .iter()
        .enumerate()
        .map(|(i, q)| {
            Ok(DVec2::new(
                finite(&p.index(i), q[0])?,
                finite(&p.index(i), q[1])?,
            ))
        })
        .collect::<Result<Vec<_>, Invalid>>()?;
    BSplineCurve2::periodic(&pts, entry.order.unwrap_or(defaults::ORDER)).map_err(|e| Invalid {
        field: p,
        message: e.to_string(),
    })
}

fn divisions(entry: &ObjectEntry) -> (u32, u32) {
    (
        entry.div_u.unwrap_or(defaults::DIVISIONS),
        entry.div_v.unwrap_or(defaults::DIVISIONS),
    )
}

/// The mesh of a modelling object (`params(entry.kind)` is `Some`).
///
/// # Errors
/// Invalid parameters, each naming its field; kernel errors name the object.
pub fn modelling_mesh(entry: &ObjectEntry, path: &FieldPath) -> Result<Mesh, Invalid> {
    use ObjectKind as K;
    let (du, dv) = divisions(entry);
    let fail = |e: &dyn std::fmt::Display| Invalid {
        field: path.clone(),
        message: e.to_string(),
    };
    let corners = || -> Result<[DVec3; 4], Invalid> {
        let c = entry.corners.unwrap_or_default();
        let p = path.key("corners");
        Ok([
            dvec3(&p.index(0), c[0])?,
            dvec3(&p.index(1), c[1])?,
            dvec3(&p.index(2), c[2])?,
            dvec3(&p.index(3), c[3])?,
        ])
    };
    let hurst = entry.hurst.unwrap_or(defaults::HURST);
    let seed = entry.seed.unwrap_or(defaults::SEED);
    match entry.kind {
        K::BezierSurface => {
            let pts = points3(path, "points", entry.points.as_ref())?;
            bezier_surface_mesh(
                pts,
                entry.count_u.unwrap_or(0),
                entry.count_v.unwrap_or(0),
                du,
                dv,
            )
            .map_err(|e| fail(&e))
        }
        K::BsplineSurface => {
            let pts = points3(path, "points", entry.points.as_ref())?;
            let u = (
                entry.order_u.unwrap_or(defaults::ORDER),
                &knot_kind(entry.knots_u.as_ref()),
            );
            let v = (
                entry.order_v.unwrap_or(defaults::ORDER),
                &knot_kind(entry.knots_v.as_ref()),
            );
            bspline_surface_mesh(
                pts,
                entry.count_u.unwrap_or(0),
                entry.count_v.unwrap_or(0),
                u,
                v,
                du,
                dv,
            )
            .map_err(|e| fail(&e))
        }
        K::Bilinear => bilinear_mesh(corners()?, du, dv).map_err(|e| fail(&e)),
        K::Ruled => {
            let c0 = points3(path, "curve0", entry.curve0.as_ref())?;
            let c1 = points3(path, "curve1", entry.curve1.as_ref())?;
            ruled_mesh(
                c0,
                c1,
                entry.order.unwrap_or(defaults::ORDER),
                &knot_kind(entry.knots.as_ref()),
                du,
                dv,
            )
            .map_err(|e| fail(&e))
        }
        K::Revolution => {
            let profile = points3(path, "points", entry.points.as_ref())?;
            let axis = match entry.axis.unwrap_or(AxisName::Y) {
                AxisName::X => Axis::X,
                AxisName::Y => Axis::Y,
                AxisName::Z => Axis::Z,
            };
            revolution_mesh(
                profile,
                entry.order.unwrap_or(defaults::ORDER),
                &knot_kind(entry.knots.as_ref()),
                axis,
                du,
                dv,
            )
            .map_err(|e| fail(&e))
        }
        K::TranslationalSweep => {
            let dir = dvec3(
                &path.key("direction"),
                entry.direction.unwrap_or([0.0, 0.0, 1.0]),
            )?;
            let distance = positive(&path.key("distance"), entry.distance.unwrap_or(0.0))?;
            TranslationalSweep::new(curve2(path, entry)?, dir, distance)
                .and_then(|s| s.solid(du, dv))
                .map_err(|e| fail(&e))
        }
        K::RotationalSweep => {
            let angle =
                finite(&path.key("angle_deg"), entry.angle_deg.unwrap_or(0.0))?.to_radians();
            RotationalSweep::new(curve2(path, entry)?, angle)
                .and_then(|s| s.solid(du, dv))
                .map_err(|e| fail(&e))
        }
        K::ConicalSweep => {
            let apex = dvec3(&path.key("apex"), entry.apex.unwrap_or_default())?;
            let top = finite(&path.key("top_scale"), entry.top_scale.unwrap_or(0.0))?;
            ConicalSweep::new(curve2(path, entry)?, apex, top)
                .and_then(|s| s.solid(du, dv))
                .map_err(|e| fail(&e))
        }
        K::Terrain | K::Heightfield => {
            let extent = entry.extent.unwrap_or(defaults::EXTENT);
            let size = DVec2::new(
                positive(&path.key("extent").index(0), extent[0])?,
                positive(&path.key("extent").index(1), extent[1])?,
            );
            let method = match entry.subdivision.unwrap_or(SubdivisionName::DiamondSquare) {
                SubdivisionName::Midpoint => Subdivision::MidpointDisplacement,
                SubdivisionName::DiamondSquare => Subdivision::DiamondSquare,
            };
            let levels = entry.levels.unwrap_or(defaults::LEVELS);
            let amplitude = entry.amplitude.unwrap_or(defaults::AMPLITUDE);
            let field = fractal_heightfield(levels, size, amplitude, hurst, seed, method)
                .map_err(|e| fail(&e))?;
            if entry.kind == K::Heightfield {
                return field.to_mesh().map_err(|e| fail(&e));
            }
            let eps = entry.epsilon.unwrap_or(defaults::EPSILON);
            if !(eps >= 0.0 && eps.is_finite()) {
                return invalid(
                    &path.key("epsilon"),
                    format!("must be finite and >= 0, got {eps}"),
                );
            }
            tin_mesh(
                &field,
                eps,
                entry.max_vertices.unwrap_or(defaults::MAX_VERTICES),
            )
            .map_err(|e| fail(&e))
        }
        K::Mountain => fractal_mountain(
            corners()?,
            du,
            dv,
            entry.max_height.unwrap_or(defaults::MAX_HEIGHT),
            hurst,
            seed,
        )
        .map_err(|e| fail(&e)),
        _ => invalid(path, "not a modelling object"),
    }
}
