//! Deforming an OBJ file in place (`imsynth deform`): every `v` line keeps its place and its
//! number, so vertex `i` of the output is vertex `i` of the input deformed (what a user
//! comparing against another tool, or attaching data by vertex index, needs), and faces, `vt`,
//! groups, materials and comments are copied unchanged. The file is checked by
//! [`crate::io::obj::parse_obj`] first.
//!
//! Normals: a `vn` line is a direction used by face corners, possibly at several positions
//! with different Jacobians, so each distinct (position, normal) pair of the faces gets its own
//! deformed normal `normalize(det(J) J^-T n)` at that position. These replace the file's `vn`
//! lines (written where its first `vn` line was) and the corners' normal indices are rewritten
//! (absolute, 1-based); a file without `vn` lines gets none. Where the Jacobian is singular
//! (a bend's centre of curvature, a convergent drag's point) the rule gives no direction: such a
//! corner gets the normalised sum of the Newell normals of the deformed faces it belongs to
//! (the input's normal if that is zero too), and is counted. A `v x y z w` line is written as
//! its point `x/w y/w z/w`; vertex colours after `x y z` are kept.

use std::collections::HashMap;
use std::fmt::Write as _;

use glam::Vec3;
use imsynth_kernel::mesh::Mesh;

use crate::error::ObjError;
use crate::io::obj::{element_values, parse_obj};

/// The geometry of an OBJ text that deformation changes.
struct Geometry {
    /// `v` points, in file order.
    positions: Vec<Vec3>,
    /// `vn` directions, in file order.
    normals: Vec<Vec3>,
    /// Distinct `(position, normal)` index pairs of the face corners, in order of first use.
    corners: Vec<(usize, usize)>,
    /// Their indices in `corners`.
    corner_index: HashMap<(usize, usize), usize>,
    /// Every face: its positions and, where given, its corners (indices in `corners`).
    faces: Vec<Vec<(usize, Option<usize>)>>,
}

/// What [`deform_obj_text`] made.
pub struct DeformedObj {
    /// The OBJ text.
    pub text: String,
    /// Number of `v` points.
    pub vertices: usize,
    /// Corners whose normal came from the deformed faces (singular Jacobian).
    pub repaired_normals: usize,
}

/// A 1-based or negative (relative) OBJ index, resolved against the `count` elements defined
/// so far (checked by [`parse_obj`] already).
fn resolve(part: &str, count: usize) -> Option<usize> {
    let index = part.parse::<isize>().ok()?;
    let resolved = if index < 0 {
        count as isize + index
    } else {
        index - 1
    };
    usize::try_from(resolved).ok().filter(|&i| i < count)
}

fn geometry(text: &str, file: &str) -> Result<Geometry, ObjError> {
    let bad = |line: usize, what: &str| ObjError::InvalidData {
        file: file.to_owned(),
        what: what.to_owned(),
        location: format!("line {line}"),
    };
    let mut g = Geometry {
        positions: Vec::new(),
        normals: Vec::new(),
        corners: Vec::new(),
        corner_index: HashMap::new(),
        faces: Vec::new(),
    };
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some(keyword @ ("v" | "vn")) => {
                let slot = if keyword == "v" { 0 } else { 2 };
                let v = element_values(slot, &mut words)
                    .ok_or_else(|| bad(number + 1, "unreadable element"))?;
                let p = Vec3::new(v[0], v[1], v[2]);
                if slot == 0 {
                    g.positions.push(p);
                } else {
                    g.normals.push(p);
                }
            }
            Some("f") => {
                let mut face = Vec::new();
                for token in words {
                    let mut parts = token.split('/');
                    let v = resolve(parts.next().unwrap_or_default(), g.positions.len())
                        .ok_or_else(|| bad(number + 1, "face index out of range"))?;
                    let Some(n) = parts.nth(1).filter(|n| !n.is_empty()) else {
                        face.push((v, None));
                        continue;
                    };
                    let pair = (
                        v,
                        resolve(n, g.normals.len())
                            .ok_or_else(|| bad(number + 1, "face index out of range"))?,
                    );
                    let next = g.corners.len();
                    let k = *g.corner_index.entry(pair).or_insert(next);
                    if k == next {
                        g.corners.push(pair);
                    }
                    face.push((v, Some(k)));
                }
                g.faces.push(face);
            }
            _ => {}
        }
    }
    Ok(g)
}

/// Newell's normal of a polygon (twice its vector area): `sum (p_i - p_0) x (p_(i+1) - p_0)`.
fn polygon_normal(points: &[Vec3]) -> Vec3 {
    let Some(&p0) = points.first() else {
        return Vec3::ZERO;
    };
    points
        .windows(2)
        .map(|w| (w[0] - p0).cross(w[1] - p0))
        .sum()
}

/// The deformed corner normals, those without a direction (zero or not finite) replaced by
/// the sum of the deformed faces' normals around them, else by the input's; and how many were.
fn repair_normals(g: &Geometry, positions: &[Vec3], deformed: &[Vec3]) -> (Vec<Vec3>, usize) {
    let usable = |n: &Vec3| n.is_finite() && n.length_squared() > 0.0;
    let mut normals: Vec<Vec3> = deformed.to_vec();
    let broken: Vec<usize> = (0..normals.len())
        .filter(|&k| !usable(&normals[k]))
        .collect();
    if broken.is_empty() {
        return (normals, 0);
    }
    let mut sums = vec![Vec3::ZERO; normals.len()];
    for face in &g.faces {
        let points: Vec<Vec3> = face
            .iter()
            .map(|&(v, _)| positions.get(v).copied().unwrap_or(Vec3::ZERO))
            .collect();
        let n = polygon_normal(&points);
        for &(_, k) in face {
            if let Some(k) = k {
                sums[k] += n;
            }
        }
    }
    for &k in &broken {
        let from_faces = sums[k].normalize_or_zero();
        normals[k] = if usable(&from_faces) {
            from_faces
        } else {
            g.normals[g.corners[k].1].normalize_or_zero()
        };
    }
    (normals, broken.len())
}

/// A point set to deform: the `v` points (no normals), then one point per corner pair with
/// its normal.
fn to_mesh(g: &Geometry) -> Mesh {
    let mut positions = g.positions.clone();
    let mut normals = vec![Vec3::ZERO; positions.len()];
    for &(v, n) in &g.corners {
        positions.push(g.positions[v]);
        normals.push(g.normals[n]);
    }
    Mesh {
        positions,
        normals,
        ..Mesh::default()
    }
}

/// `text` (an OBJ file named `file`) with every point deformed by `deform`, which maps a point
/// set with normals ([`Mesh`] without triangles) to the same set deformed.
///
/// # Errors
/// What [`parse_obj`] refuses, what `deform` fails with, or (an internal error) output that
/// does not parse back.
pub fn deform_obj_text<E: From<ObjError>>(
    text: &str,
    file: &str,
    deform: impl FnOnce(&Mesh) -> Result<Mesh, E>,
) -> Result<DeformedObj, E> {
    parse_obj(text, file)?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let g = geometry(text, file)?;
    let deformed = deform(&to_mesh(&g))?;
    let count = g.positions.len();
    let positions = deformed.positions.get(..count).unwrap_or_default();
    let (normals, repaired_normals) = repair_normals(
        &g,
        positions,
        deformed.normals.get(count..).unwrap_or_default(),
    );
    let mut out = String::with_capacity(text.len() + 64);
    let (mut next_v, mut normals_written) = (0_usize, false);
    let (mut seen_v, mut seen_n) = (0_usize, 0_usize);
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let p = positions.get(next_v).copied().unwrap_or(Vec3::NAN);
                next_v += 1;
                seen_v += 1;
                let rest: Vec<&str> = words.skip(3).collect();
                let _ = write!(out, "v {} {} {}", p.x, p.y, p.z);
                if rest.len() == 3 {
                    let _ = write!(out, " {}", rest.join(" "));
                }
                out.push('\n');
            }
            Some("vn") => {
                seen_n += 1;
                if !normals_written {
                    normals_written = true;
                    for n in &normals {
                        let _ = writeln!(out, "vn {} {} {}", n.x, n.y, n.z);
                    }
                }
            }
            Some("f") => {
                out.push('f');
                for token in words {
                    out.push(' ');
                    let parts: Vec<&str> = token.split('/').collect();
                    let pair = match parts.as_slice() {
                        [v, _, n] if !n.is_empty() => resolve(v, seen_v).zip(resolve(n, seen_n)),
                        _ => None,
                    };
                    match pair.and_then(|p| g.corner_index.get(&p)) {
                        Some(&k) => {
                            let _ = write!(out, "{}/{}/{}", parts[0], parts[1], k + 1);
                        }
                        None => out.push_str(token),
                    }
                }
                out.push('\n');
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    Ok(DeformedObj {
        text: out,
        vertices: count,
        repaired_normals,
    })
}
