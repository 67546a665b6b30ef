//! `[[objects]]` to `kernel::scene::Object`: the lab's primitives (`kernel::mesh`) or an OBJ
//! file (`crate::obj`), a material, a shading mode, and the object-to-world transform composed
//! from `transforms` in list order (`T = Tn * ... * T1`, first listed applied first;
//! `kernel::transform::Transform3`, Course IV.4).

use std::path::Path;

use glam::{DMat4, DVec3};

use imsynth_kernel::mesh::{cone, cylinder, sphere, subdivided_cube, torus, Mesh};
use imsynth_kernel::scene::Object;
use imsynth_kernel::scene::ShadingMode;
use imsynth_kernel::transform::Transform3;

use super::check::{
    check_params, direction, dvec3, finite, invalid, positive, within_range, Invalid,
};
use super::file::{ObjectEntry, ObjectKind, ShadingName, TransformStep};
use super::locate::FieldPath;
use super::materials::Materials;

/// Defaults of the primitives' parameters: every primitive fits the unit cube `[-0.5, 0.5]³`.
pub mod defaults {
    /// Cube side (`size`).
    pub const SIZE: f64 = 1.0;
    /// Sphere, cylinder and cone `radius`.
    pub const RADIUS: f64 = 0.5;
    /// Cylinder and cone `height`.
    pub const HEIGHT: f64 = 1.0;
    /// Torus `inner_radius` (of the hole).
    pub const INNER_RADIUS: f64 = 0.25;
    /// Torus `outer_radius`.
    pub const OUTER_RADIUS: f64 = 0.5;
    /// Sphere points per meridian, poles included (`npv`).
    pub const SPHERE_NPV: u32 = 17;
    /// Cylinder and cone points per side line (`npv`).
    pub const SIDE_NPV: u32 = 2;
    /// Points around the axis of a sphere, cylinder or cone (`nph`).
    pub const NPH: u32 = 32;
    /// Subdivided cube points per edge (`npx`, `npy`, `npz`).
    pub const CUBE_POINTS: u32 = 5;
    /// Torus points around the axis (`n_major`).
    pub const N_MAJOR: u32 = 32;
    /// Torus points around the tube (`n_minor`).
    pub const N_MINOR: u32 = 16;
}

/// Converts object `entry` (`objects[i]`); OBJ paths are relative to `base_dir`. Warnings (from
/// the OBJ import) are appended to `warnings`.
///
/// # Errors
/// A missing, extra or invalid field, an unknown material, or an OBJ file that cannot be read.
pub fn build_object(
    entry: &ObjectEntry,
    i: usize,
    materials: &mut Materials,
    base_dir: &Path,
    warnings: &mut Vec<String>,
) -> Result<Object, Invalid> {
    let path = FieldPath::root().key("objects").index(i);
    let name = entry
        .name
        .clone()
        .unwrap_or_else(|| format!("objects[{i}]"));
    let material = materials.index_of(entry.material.as_deref(), &path.key("material"))?;
    let mut mesh = build_mesh(entry, &path, base_dir, &name, warnings)?;
    mesh.materials = vec![material; mesh.triangles.len()];
    mesh.validate().map_err(|e| Invalid {
        field: path.clone(),
        message: e.to_string(),
    })?;
    let shading = match entry.shading {
        Some(ShadingName::Flat) => ShadingMode::Flat,
        Some(ShadingName::Gouraud) => ShadingMode::Gouraud,
        Some(ShadingName::Phong) => ShadingMode::Phong,
        None => ShadingMode::default(),
    };
    let transform = compose(&entry.transforms, &path.key("transforms"))?;
    let field = if entry.transforms.is_empty() {
        path.clone()
    } else {
        path.key("transforms")
    };
    let (lo, hi) = transformed_bounds(&mesh, &transform.matrix());
    within_range(&field, "the transformed bounding box ", lo, hi)?;
    Ok(Object {
        name,
        mesh,
        transform: transform.matrix(),
        shading,
    })
}

/// The world-space bounding box of `mesh` placed by the affine `transform`: the box of its
/// object-space box's eight corners (an affine map keeps every vertex inside it).
fn transformed_bounds(mesh: &Mesh, transform: &DMat4) -> (DVec3, DVec3) {
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for p in &mesh.positions {
        lo = lo.min(p.as_dvec3());
        hi = hi.max(p.as_dvec3());
    }
    if mesh.positions.is_empty() {
        return (DVec3::ZERO, DVec3::ZERO);
    }
    let (mut out_lo, mut out_hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for k in 0..8 {
        let corner = DVec3::select(glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0), hi, lo);
        let q = transform.transform_point3(corner);
        if !q.is_finite() {
            return (q, q);
        }
        out_lo = out_lo.min(q);
        out_hi = out_hi.max(q);
    }
    (out_lo, out_hi)
}

/// The object-to-world transform of `steps`: `T = Tn * ... * T1`.
fn compose(steps: &[TransformStep], path: &FieldPath) -> Result<Transform3, Invalid> {
    let mut total = Transform3::identity();
    for (k, step) in steps.iter().enumerate() {
        let p = path.index(k).key(step.key());
        let angle = |a: f64| finite(&p, a).map(f64::to_radians);
        let nonzero = |t: Option<Transform3>| {
            t.ok_or_else(|| Invalid {
                field: p.clone(),
                message: "factors must be nonzero".into(),
            })
        };
        let t = match *step {
            TransformStep::Translate(v) => Transform3::translation(dvec3(&p, v)?),
            TransformStep::Scale(e) => nonzero(Transform3::scaling(dvec3(&p, e)?))?,
            TransformStep::ScaleAbout { center, factors } => {
                let c = dvec3(&p.key("center"), center)?;
                let e = dvec3(&p.key("factors"), factors)?;
                Transform3::scaling_about(c, e).ok_or_else(|| Invalid {
                    field: p.key("factors"),
                    message: "must be nonzero".into(),
                })?
            }
            TransformStep::RotateXDeg(a) => Transform3::rotation_x(angle(a)?),
            TransformStep::RotateYDeg(a) => Transform3::rotation_y(angle(a)?),
            TransformStep::RotateZDeg(a) => Transform3::rotation_z(angle(a)?),
            TransformStep::RotateAxis {
                point,
                axis,
                angle_deg,
            } => {
                let point = dvec3(&p.key("point"), point)?;
                let axis = direction(&p.key("axis"), axis)?;
                let a = finite(&p.key("angle_deg"), angle_deg)?.to_radians();
                Transform3::rotation_about_axis(point, axis, a).ok_or_else(|| Invalid {
                    field: p.key("axis"),
                    message: "must be a nonzero direction".into(),
                })?
            }
        };
        total = total.then(t);
    }
    if !total.matrix().is_finite() || !total.inverse_matrix().is_finite() {
        return invalid(path, "the composed transform overflows");
    }
    Ok(total)
}

/// A point count of at least `min`, or its default.
fn points(
    path: &FieldPath,
    name: &str,
    value: Option<u32>,
    default: u32,
    min: u32,
) -> Result<u32, Invalid> {
    let n = value.unwrap_or(default);
    if n < min {
        return invalid(&path.key(name), format!("must be at least {min}, got {n}"));
    }
    Ok(n)
}

/// The fields object kind `kind` allows and requires (besides `kind`, `name`, `material`,
/// `shading`, `transforms` and the deformation fields every object has).
#[must_use]
pub fn kind_fields(kind: ObjectKind) -> (&'static [&'static str], &'static [&'static str]) {
    use ObjectKind as K;
    match kind {
        K::Cube => (&["center", "size"], &[]),
        K::SubdividedCube => (&["center", "size", "npx", "npy", "npz"], &[]),
        K::Sphere => (&["center", "radius", "npv", "nph"], &[]),
        K::Cylinder | K::Cone => (&["center", "radius", "height", "npv", "nph"], &[]),
        K::Torus => (
            &[
                "center",
                "inner_radius",
                "outer_radius",
                "n_major",
                "n_minor",
            ],
            &[],
        ),
        K::Obj => (&[], &["path"]),
        kind => super::modelling::params(kind).unwrap_or((&[], &[])),
    }
}

/// The mesh of `entry`'s primitive or OBJ file.
fn build_mesh(
    entry: &ObjectEntry,
    path: &FieldPath,
    base_dir: &Path,
    name: &str,
    warnings: &mut Vec<String>,
) -> Result<Mesh, Invalid> {
    use defaults as d;
    use ObjectKind as K;
    let present: Vec<(&str, bool)> = [
        ("center", entry.center.is_some()),
        ("size", entry.size.is_some()),
        ("radius", entry.radius.is_some()),
        ("height", entry.height.is_some()),
        ("inner_radius", entry.inner_radius.is_some()),
        ("outer_radius", entry.outer_radius.is_some()),
        ("npv", entry.npv.is_some()),
        ("nph", entry.nph.is_some()),
        ("npx", entry.npx.is_some()),
        ("npy", entry.npy.is_some()),
        ("npz", entry.npz.is_some()),
        ("n_major", entry.n_major.is_some()),
        ("n_minor", entry.n_minor.is_some()),
        ("path", entry.path.is_some()),
    ]
    .into_iter()
    .chain(super::modelling::present(entry))
    .collect::<Vec<_>>();
    let (allowed, required) = kind_fields(entry.kind);
    check_params(
        path,
        &format!("kind = \"{}\"", entry.kind.name()),
        &present,
        allowed,
        required,
    )?;
    let center = dvec3(&path.key("center"), entry.center.unwrap_or_default())?;
    let length = |field: &str, v: Option<f64>, default: f64| {
        positive(&path.key(field), v.unwrap_or(default))
    };
    let mesh = match entry.kind {
        K::Cube => subdivided_cube(center, length("size", entry.size, d::SIZE)?, 2, 2, 2),
        K::SubdividedCube => {
            let n = |field, v| points(path, field, v, d::CUBE_POINTS, 2);
            let (x, y, z) = (
                n("npx", entry.npx)?,
                n("npy", entry.npy)?,
                n("npz", entry.npz)?,
            );
            subdivided_cube(center, length("size", entry.size, d::SIZE)?, x, y, z)
        }
        K::Sphere => sphere(
            center,
            length("radius", entry.radius, d::RADIUS)?,
            points(path, "npv", entry.npv, d::SPHERE_NPV, 3)?,
            points(path, "nph", entry.nph, d::NPH, 3)?,
        ),
        K::Cylinder | K::Cone => {
            let r = length("radius", entry.radius, d::RADIUS)?;
            let h = length("height", entry.height, d::HEIGHT)?;
            let npv = points(path, "npv", entry.npv, d::SIDE_NPV, 2)?;
            let nph = points(path, "nph", entry.nph, d::NPH, 3)?;
            if entry.kind == K::Cone {
                cone(center, r, h, npv, nph)
            } else {
                cylinder(center, r, h, npv, nph)
            }
        }
        K::Torus => {
            let inner = length("inner_radius", entry.inner_radius, d::INNER_RADIUS)?;
            let outer = length("outer_radius", entry.outer_radius, d::OUTER_RADIUS)?;
            if outer <= inner {
                return invalid(
                    &path.key("outer_radius"),
                    format!("must be > inner_radius ({inner}), got {outer}"),
                );
            }
            let major = points(path, "n_major", entry.n_major, d::N_MAJOR, 3)?;
            let minor = points(path, "n_minor", entry.n_minor, d::N_MINOR, 3)?;
            torus(center, inner, outer, major, minor)
        }
        K::Obj => {
            return obj_mesh(
                entry.path.as_deref().unwrap_or_default(),
                path,
                base_dir,
                name,
                warnings,
            )
        }
        _ => return super::modelling::modelling_mesh(entry, path),
    };
    mesh.map_err(|e| Invalid {
        field: path.clone(),
        message: e.to_string(),
    })
}

/// The mesh of OBJ file `file` (relative to `base_dir`), its import warnings prefixed with the
/// object's name.
fn obj_mesh(
    file: &str,
    path: &FieldPath,
    base_dir: &Path,
    name: &str,
    warnings: &mut Vec<String>,
) -> Result<Mesh, Invalid> {
    let resolved = base_dir.join(file);
    let import = crate::io::obj::load_obj(&resolved).map_err(|e| Invalid {
        field: path.key("path"),
        message: e.to_string(),
    })?;
    warnings.extend(
        import
            .warnings
            .into_iter()
            .map(|w| format!("object '{name}' ({}): {w}", resolved.display())),
    );
    if import.mesh.triangles.is_empty() {
        return invalid(
            &path.key("path"),
            format!("'{}' has no valid triangles", resolved.display()),
        );
    }
    Ok(import.mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn steps(text: &str) -> Vec<TransformStep> {
        #[derive(serde::Deserialize)]
        struct T {
            transforms: Vec<TransformStep>,
        }
        toml::from_str::<T>(text).unwrap().transforms
    }

    #[test]
    fn transforms_apply_in_list_order() {
        // Translate then rotate: (1, 0, 0) -> (2, 0, 0) -> (0, 2, 0).
        let t = compose(
            &steps("transforms = [{translate = [1, 0, 0]}, {rotate_z_deg = 90}]"),
            &FieldPath::root(),
        )
        .unwrap();
        let p = t.apply_point(DVec3::new(1.0, 0.0, 0.0));
        assert!((p - DVec3::new(0.0, 2.0, 0.0)).length() < 1e-12, "{p}");
        // Rotate then translate: (1, 0, 0) -> (0, 1, 0) -> (1, 1, 0).
        let t = compose(
            &steps("transforms = [{rotate_z_deg = 90}, {translate = [1, 0, 0]}]"),
            &FieldPath::root(),
        )
        .unwrap();
        let p = t.apply_point(DVec3::new(1.0, 0.0, 0.0));
        assert!((p - DVec3::new(1.0, 1.0, 0.0)).length() < 1e-12, "{p}");
    }

    #[test]
    fn every_transform_step_matches_its_kernel_constructor() {
        let text = "transforms = [{scale = [2, 3, 4]}, {scale_about = {center = [1, 1, 1], factors = [2, 2, 2]}}, \
                    {rotate_x_deg = 30}, {rotate_y_deg = 40}, {rotate_axis = {point = [1, 0, 0], axis = [0, 0, 2], angle_deg = 90}}]";
        let t = compose(&steps(text), &FieldPath::root()).unwrap();
        let expected = Transform3::scaling(DVec3::new(2.0, 3.0, 4.0))
            .unwrap()
            .then(Transform3::scaling_about(DVec3::ONE, DVec3::splat(2.0)).unwrap())
            .then(Transform3::rotation_x(30f64.to_radians()))
            .then(Transform3::rotation_y(40f64.to_radians()))
            .then(Transform3::rotation_about_axis(DVec3::X, DVec3::Z, 90f64.to_radians()).unwrap());
        let diff = (t.matrix() - expected.matrix())
            .abs()
            .to_cols_array()
            .into_iter()
            .fold(0.0, f64::max);
        assert!(diff < 1e-12, "{diff}");
    }

    #[test]
    fn zero_scale_is_rejected_with_its_field() {
        let e = compose(
            &steps("transforms = [{translate = [0, 0, 0]}, {scale = [1, 0, 1]}]"),
            &FieldPath::root().key("t"),
        )
        .unwrap_err();
        assert_eq!(e.field.to_string(), "t[1].scale");
    }
}
