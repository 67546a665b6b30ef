//! The lattices of free-form deformations (course V.4) and cylindrical FFDs (course V.5):
//! their frame, divisions and the control points `moves` displaces.

use std::collections::HashMap;

use glam::DVec3;
use imsynth_kernel::deform::cylindrical::CylindricalFfd;
use imsynth_kernel::deform::ffd::{Ffd, Parallelepiped};
use serde::Deserialize;

use super::super::check::{dvec3, invalid, Invalid};
use super::super::fixed;
use super::super::locate::FieldPath;
use super::entries::DeformEntry;
use super::params::ParamEntry;

/// Most control points per lattice axis (`divisions` + 1); the GPU kernel takes Bernstein
/// degrees up to `imsynth_kernel::deform::gpu::MAX_FFD_DEGREE`.
pub const MAX_LATTICE_POINTS: usize = 64;

/// One control point moved: `index = [i, j, k]` and either `to` (the new point) or `by` (the
/// displacement). FFD points are world coordinates; cylindrical grid points are grid
/// coordinates `(r, a, h)`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveEntry {
    /// `[i, j, k]`.
    #[serde(deserialize_with = "fixed::array")]
    pub index: [usize; 3],
    /// New position.
    #[serde(default, deserialize_with = "fixed::option")]
    pub to: Option<[f64; 3]>,
    /// Displacement.
    #[serde(default, deserialize_with = "fixed::option")]
    pub by: Option<[f64; 3]>,
}

/// `divisions`, each in `min..=MAX_LATTICE_POINTS - 1` (`min` 1; 3 for the angular points).
fn divisions(e: &DeformEntry, path: &FieldPath, min_m: usize) -> Result<[usize; 3], Invalid> {
    let d = e.divisions.unwrap_or([1, 1, 1]);
    let max = MAX_LATTICE_POINTS - 1;
    for (i, (&v, lo)) in d.iter().zip([1, min_m, 1]).enumerate() {
        if !(lo..=max).contains(&v) {
            return invalid(
                &path.key("divisions").index(i),
                format!("must be in {lo}..={max}, got {v}"),
            );
        }
    }
    Ok(d)
}

/// The frame from `origin, s, t, u`, all four required together.
fn explicit_frame(e: &DeformEntry, path: &FieldPath) -> Result<Option<Parallelepiped>, Invalid> {
    let parts = [("origin", e.origin), ("s", e.s), ("t", e.t), ("u", e.u)];
    if parts.iter().all(|(_, v)| v.is_none()) {
        return Ok(None);
    }
    let mut v = [DVec3::ZERO; 4];
    for (slot, (name, value)) in v.iter_mut().zip(parts) {
        match value {
            Some(x) => *slot = dvec3(&path.key(name), x)?,
            None => return invalid(&path.key(name), "origin, s, t and u go together"),
        }
    }
    Ok(Some(Parallelepiped {
        origin: v[0],
        s: v[1],
        t: v[2],
        u: v[3],
    }))
}

/// Applies `moves` with `set(i, j, k, current -> new)`.
fn apply_moves(
    e: &DeformEntry,
    path: &FieldPath,
    mut get: impl FnMut([usize; 3]) -> Option<DVec3>,
    mut set: impl FnMut([usize; 3], DVec3) -> bool,
) -> Result<(), Invalid> {
    let mut moved: HashMap<[usize; 3], usize> = HashMap::new();
    for (n, m) in e.moves.iter().enumerate() {
        let at = path.key("moves").index(n);
        if let Some(first) = moved.insert(m.index, n) {
            return invalid(
                &at.key("index"),
                format!(
                    "{:?} is moved already by {}: each control point is moved at most once",
                    m.index,
                    path.key("moves").index(first)
                ),
            );
        }
        let Some(current) = get(m.index) else {
            return invalid(
                &at.key("index"),
                format!("{:?} is outside the lattice", m.index),
            );
        };
        let new = match (m.to, m.by) {
            (Some(to), None) => dvec3(&at.key("to"), to)?,
            (None, Some(by)) => current + dvec3(&at.key("by"), by)?,
            _ => return invalid(&at, "give exactly one of `to` and `by`"),
        };
        if !set(m.index, new) {
            return invalid(&at, "the moved point is not finite");
        }
    }
    Ok(())
}

pub(super) fn lattice(e: &DeformEntry, path: &FieldPath) -> Result<Ffd, Invalid> {
    let d = divisions(e, path, 1)?;
    if (e.min.is_some() || e.max.is_some()) && [e.origin, e.s, e.t, e.u].iter().any(Option::is_some)
    {
        return invalid(
            &path.key("min"),
            "give either origin, s, t, u or min and max, not both",
        );
    }
    let frame = match (explicit_frame(e, path)?, e.min, e.max) {
        (Some(f), None, None) => f,
        (None, Some(lo), Some(hi)) => {
            let (lo, hi) = (dvec3(&path.key("min"), lo)?, dvec3(&path.key("max"), hi)?);
            if !hi.cmpgt(lo).all() {
                return invalid(
                    &path.key("max"),
                    format!("must be greater than min on every axis, got min {lo} and max {hi}"),
                );
            }
            Parallelepiped::axis_aligned(lo, hi)
        }
        _ => {
            return invalid(
                path,
                "an FFD lattice needs either origin, s, t, u or both min and max",
            )
        }
    };
    let ffd = Ffd::new(frame, d).or_else(|err| invalid(path, err.to_string()))?;
    let mut points = ffd.clone();
    apply_moves(
        e,
        path,
        |[i, j, k]| ffd.index(i, j, k).map(|x| ffd.points()[x]),
        |[i, j, k], p| points.set_point(i, j, k, p),
    )?;
    Ok(points)
}

pub(super) fn cylindrical_grid(
    e: &DeformEntry,
    path: &FieldPath,
) -> Result<CylindricalFfd, Invalid> {
    let d = divisions(e, path, 3)?;
    let grid = match (explicit_frame(e, path)?, e.base) {
        (Some(f), None) => {
            let extra = [
                ("radius", e.radius.is_some()),
                ("height", e.height.is_some()),
                ("up", e.up.is_some()),
            ];
            if let Some((name, _)) = extra.iter().find(|(_, given)| *given) {
                return invalid(
                    &path.key(name),
                    "only used with `base` (the frame origin, s, t, u gives the grid's size)",
                );
            }
            CylindricalFfd::new(f, d)
        }
        (None, Some(base)) => {
            let radius = match &e.radius {
                Some(ParamEntry::Value(r)) if *r > 0.0 && r.is_finite() => *r,
                _ => return invalid(&path.key("radius"), "must be a positive number with `base`"),
            };
            let height = match e.height {
                Some(h) if h > 0.0 && h.is_finite() => h,
                _ => return invalid(&path.key("height"), "must be a positive number with `base`"),
            };
            let up = dvec3(&path.key("up"), e.up.unwrap_or([0.0, 0.0, 1.0]))?;
            CylindricalFfd::around(dvec3(&path.key("base"), base)?, up, radius, height, d)
        }
        (Some(_), Some(_)) => {
            return invalid(
                &path.key("base"),
                "give either origin, s, t, u or base, radius and height, not both",
            )
        }
        (None, None) => {
            return invalid(
                path,
                "a cylindrical FFD needs either origin, s, t, u or base, radius and height",
            )
        }
    }
    .or_else(|err| invalid(path, err.to_string()))?;
    let mut moved = grid.clone();
    apply_moves(
        e,
        path,
        |[i, j, k]| grid.index(i, j, k).map(|x| grid.points()[x]),
        |[i, j, k], p| moved.set_point(i, j, k, p),
    )?;
    Ok(moved)
}
