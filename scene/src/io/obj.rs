//! Wavefront OBJ import and export (DESIGN §7; the course's lab "3D object (file format)":
//! `v`, `vt`, `vn` and `f v/vt/vn ...` lines, `o` objects).
//!
//! Import parses with `tobj` (triangulate: polygons become fans `(0, i, i+1)`; single index:
//! one vertex per distinct `v/vt/vn` triple) and adds the checks `tobj` does not make, in a scan
//! of the text before it:
//! - every coordinate of `v` (after the optional `w` division), `vt` and `vn` is finite,
//!   else [`ObjError::InvalidData`] naming the line and the element's 1-based number;
//! - every index of every `f` line refers to an element defined before that line (relative,
//!   negative indices resolved as `tobj` does), else [`ObjError::InvalidData`]. This also keeps
//!   `tobj` 4.0.5 from overflowing its index arithmetic on a huge index (a panic with overflow
//!   checks on);
//! - `l` (polyline) lines are ignored with a warning (`tobj` would read `l 1 2 3` as a
//!   triangle).
//!
//! After `tobj`: triangles with fewer than three distinct vertex positions are dropped and
//! counted (this includes what `tobj` makes of `f 1` and `f 1 2` — the triangles `(1, 1, 1)` and
//! `(1, 2, 2)` — and of repeated indices as in `f 1 1 2`); missing normals are computed as the
//! normalised average of the incident face normals (course IX.7.1.3,
//! [`Mesh::vertex_normals`]); given normals are normalised; missing uvs are `(0, 0)`. A model
//! with normals or uvs on only some of its vertices cannot be matched up (`tobj` packs them),
//! so they are all recomputed or zeroed, with a warning. A file without triangles is an error.
//!
//! Materials: `mtllib` files are not read. Each triangle's material index is the index, in
//! [`ObjImport::material_names`], of the `usemtl` name in force at its face, names numbered in
//! the order their first face appears (`""` for faces before any `usemtl`).
//!
//! Export: [`to_obj_string`] writes `v`, `vn`, `vt` and `f a/a/a ...` lines whose numbers parse
//! back to the same `f32`s; [`write_obj`] writes it atomically. A write-then-parse round trip
//! gives the same triangles and attributes; vertices come back in `tobj`'s order (first use by
//! a face) and unused vertices are not kept.

use std::fmt::Write as _;
use std::path::Path;

use glam::{Vec2, Vec3};
use imsynth_kernel::mesh::Mesh;

use crate::error::ObjError;
use crate::io::atomic_write::write_bytes_atomically;
use crate::io::input::{read_input, InputKind};

/// A mesh read from an OBJ file, with what was changed on the way.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjImport {
    /// The triangles, in file order (all objects and groups together), with normals and uvs
    /// for every vertex; passes [`Mesh::validate`]. Vertices are numbered by `tobj`: in order
    /// of first use within each object or group, one per distinct `v/vt/vn` triple.
    pub mesh: Mesh,
    /// Material names: `mesh.materials[t]` indexes this list (`usemtl` names in the order of
    /// their first face; `""` stands for faces before any `usemtl`).
    pub material_names: Vec<String>,
    /// What was ignored, dropped or filled in, one sentence each.
    pub warnings: Vec<String>,
    /// Number of triangles (after triangulation) dropped for having fewer than three distinct
    /// vertex positions.
    pub dropped_faces: usize,
}

/// Reads an OBJ file: [`parse_obj`] on its text, named by its path in messages. Bytes that are
/// not UTF-8 are replaced by U+FFFD (with a warning); UTF-16 files are refused.
///
/// # Errors
/// [`ObjError::Io`] if it cannot be read or is not a regular file, [`ObjError::InvalidData`]
/// over [`MAX_MESH_FILE_BYTES`](crate::io::input::MAX_MESH_FILE_BYTES), otherwise as
/// [`parse_obj`].
pub fn load_obj(path: &Path) -> Result<ObjImport, ObjError> {
    let bytes = read_input(path, InputKind::Mesh, "read")?;
    parse_obj_bytes(&bytes, &path.display().to_string())
}

/// [`parse_obj`] on raw bytes. Text that is not UTF-8 (a Latin-1 name or comment, say) is
/// read with the invalid bytes replaced by U+FFFD, with a warning naming the first such line;
/// UTF-16 (recognised by its byte-order mark) is refused.
pub fn parse_obj_bytes(bytes: &[u8], origin: &str) -> Result<ObjImport, ObjError> {
    if bytes.starts_with(&[0xfe, 0xff]) || bytes.starts_with(&[0xff, 0xfe]) {
        let what = "UTF-16 text is not supported (convert the file to UTF-8)".to_owned();
        return Err(invalid(origin, what, "byte 0".into()));
    }
    match std::str::from_utf8(bytes) {
        Ok(text) => parse_obj(text, origin),
        Err(e) => {
            let line = 1 + bytes[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            let mut import = parse_obj(&String::from_utf8_lossy(bytes), origin)?;
            import.warnings.insert(
                0,
                format!("line {line}: not UTF-8; invalid bytes replaced by U+FFFD"),
            );
            Ok(import)
        }
    }
}

/// Parses OBJ text (see the module doc for the checks and repairs); `origin` names the text
/// in messages. A leading byte-order mark is skipped.
///
/// # Errors
/// [`ObjError::Parse`] for what `tobj` rejects, [`ObjError::InvalidData`] for non-finite
/// numbers, indices out of range, or no triangles left.
pub fn parse_obj(text: &str, origin: &str) -> Result<ObjImport, ObjError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    check_line_ends(text, origin)?;
    let scan = scan(text, origin)?;
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        // Keep points and two-vertex faces as degenerate triangles, so they are counted.
        ignore_points: false,
        ignore_lines: false,
    };
    let no_materials = |_: &Path| Ok((Vec::new(), Default::default()));
    let (models, _) = tobj::load_obj_buf(&mut scan.text.as_bytes(), &options, no_materials)
        .map_err(|source| ObjError::Parse {
            file: origin.to_owned(),
            location: scan
                .rejected_line
                .map_or_else(|| "whole file".to_owned(), |n| format!("line {n}")),
            source,
        })?;
    assemble(&models, scan, origin)
}

/// Refuses a carriage return that is not followed by a line feed (classic Mac OS line ends):
/// `tobj` and the scan split lines at line feeds only, so such a file would read as one long
/// line and fail with a misleading message. The line counts each such return as a line end.
fn check_line_ends(text: &str, origin: &str) -> Result<(), ObjError> {
    let bytes = text.as_bytes();
    let Some(at) =
        (0..bytes.len()).find(|&i| bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n'))
    else {
        return Ok(());
    };
    let line = 1 + bytes[..at]
        .iter()
        .enumerate()
        .filter(|&(i, &b)| b == b'\n' || (b == b'\r' && bytes[i + 1] != b'\n'))
        .count();
    Err(invalid(
        origin,
        "a carriage return without a line feed ends the line (classic Mac OS line ends); \
         convert the file to LF or CRLF line ends"
            .into(),
        format!("line {line}"),
    ))
}

/// An [`ObjError::InvalidData`].
fn invalid(file: &str, what: String, location: String) -> ObjError {
    ObjError::InvalidData {
        file: file.to_owned(),
        what,
        location,
    }
}

/// One `f` line as the scan sees it.
struct FaceLine {
    /// 1-based line number.
    line: usize,
    /// Index into the material names.
    material: u32,
    /// How many triangles `tobj` makes of it: 1 for 1 to 3 vertices, `k - 2` for `k >= 3`.
    triangles: usize,
}

/// What the scan before `tobj` found.
struct Scan {
    /// The text to give `tobj`: the input with `l` lines emptied.
    text: String,
    faces: Vec<FaceLine>,
    material_names: Vec<String>,
    warnings: Vec<String>,
    /// The first line `tobj` will reject (1-based), if the scan found one.
    rejected_line: Option<usize>,
}

/// The element kinds a face index refers to, in `v/vt/vn` order.
const ELEMENTS: [&str; 3] = ["vertex", "texture coordinate", "normal"];

/// Checks numbers and face indices line by line, the lines split and keyed as `tobj` does
/// (`lines()`, first whitespace-separated word). At the first line `tobj` will reject, the
/// checks stop (the text is still copied), so `tobj` reports the file's first error.
fn scan(text: &str, file: &str) -> Result<Scan, ObjError> {
    let mut counts = [0_usize; 3];
    let mut out = Scan {
        text: String::with_capacity(text.len()),
        faces: Vec::new(),
        material_names: Vec::new(),
        warnings: Vec::new(),
        rejected_line: None,
    };
    let mut material = "";
    let mut polylines = 0_usize;
    let mut checking = true;
    for (number, line) in text.lines().enumerate() {
        let number = number + 1;
        let keyword = line.split_whitespace().next();
        if checking {
            match check_line(line, number, &mut counts, &mut material, &mut out) {
                Ok(Accepted::Yes) => {}
                Ok(Accepted::NotByTobj) => {
                    checking = false;
                    out.rejected_line = Some(number);
                }
                Err(what) => return Err(invalid(file, what, format!("line {number}"))),
            }
        }
        match keyword {
            Some("mtllib") => out
                .warnings
                .push(format!("line {number}: material library not read ({line})")),
            Some("l") => polylines += 1,
            _ => {}
        }
        if keyword != Some("l") {
            out.text.push_str(line);
        }
        out.text.push('\n');
    }
    if polylines > 0 {
        out.warnings
            .push(format!("{polylines} polyline ('l') elements ignored"));
    }
    Ok(out)
}

/// Whether `tobj` will accept a line the scan found no fault in.
enum Accepted {
    Yes,
    NotByTobj,
}

/// Checks line `number`: counts `v`, `vt`, `vn` elements and checks their numbers, checks `f`
/// indices and records the face, follows `usemtl`.
fn check_line<'a>(
    line: &'a str,
    number: usize,
    counts: &mut [usize; 3],
    material: &mut &'a str,
    out: &mut Scan,
) -> Result<Accepted, String> {
    let mut words = line.split_whitespace();
    let slot = match words.next() {
        Some("v") => 0,
        Some("vt") => 1,
        Some("vn") => 2,
        Some("f") => {
            let mut vertices = 0;
            for token in words {
                vertices += 1;
                if !check_indices(token, *counts)? {
                    return Ok(Accepted::NotByTobj);
                }
            }
            if vertices == 0 {
                return Ok(Accepted::NotByTobj);
            }
            let index = match out.material_names.iter().position(|m| m == material) {
                Some(i) => i,
                None => {
                    out.material_names.push((*material).to_owned());
                    out.material_names.len() - 1
                }
            };
            let material = u32::try_from(index).map_err(|_| "too many materials".to_owned())?;
            out.faces.push(FaceLine {
                line: number,
                material,
                triangles: vertices.max(3) - 2,
            });
            return Ok(Accepted::Yes);
        }
        Some("usemtl") => {
            // tobj takes the text after the first space and rejects an empty name.
            if line.split_once(' ').unwrap_or_default().1.trim().is_empty() {
                return Ok(Accepted::NotByTobj);
            }
            // The keyword is the whole first word, so the rest is the (possibly spaced) name.
            *material = line
                .trim_start()
                .get("usemtl".len()..)
                .map_or("", str::trim);
            return Ok(Accepted::Yes);
        }
        _ => return Ok(Accepted::Yes),
    };
    let Some(values) = element_values(slot, &mut words) else {
        return Ok(Accepted::NotByTobj);
    };
    counts[slot] += 1;
    if values.iter().any(|x| !x.is_finite()) {
        return Err(format!(
            "{} {} has a non-finite coordinate {values:?}",
            ELEMENTS[slot], counts[slot]
        ));
    }
    Ok(Accepted::Yes)
}

/// The values of a `v` (`x y z`, `x y z w` divided by `w`, or `x y z r g b`), `vt` (`u v`,
/// more ignored) or `vn` (`x y z`, more ignored) line, as `tobj` reads them; `None` if `tobj`
/// rejects the line.
pub(crate) fn element_values(
    slot: usize,
    words: &mut std::str::SplitWhitespace,
) -> Option<Vec<f32>> {
    let n = [3, 2, 3][slot];
    let mut values = words
        .by_ref()
        .take(n)
        .map(|w| w.parse::<f32>().ok())
        .collect::<Option<Vec<f32>>>()?;
    if values.len() < n {
        return None;
    }
    if slot == 0 {
        let extra: Vec<&str> = words.take(4).collect();
        match extra[..] {
            [] | [_, _, _] => {}
            [w] => {
                let w = w.parse::<f32>().ok().filter(|&w| w != 0.0)?;
                values.iter_mut().for_each(|x| *x /= w);
            }
            _ => return None,
        }
    }
    Some(values)
}

/// Checks the `v/vt/vn` indices of one face vertex against the numbers of elements defined so
/// far; negative indices count back from the last one (`tobj`'s rule: `count + index`).
/// `Ok(false)` if `tobj` rejects the token (a part that is not an integer, a fourth part).
fn check_indices(token: &str, counts: [usize; 3]) -> Result<bool, String> {
    for (slot, part) in token
        .split('/')
        .enumerate()
        .filter(|(_, part)| !part.is_empty())
    {
        let (Some(&count), Ok(index)) = (counts.get(slot), part.parse::<isize>()) else {
            return Ok(false);
        };
        // `count` is at most the number of lines, far below isize::MAX; no overflow either way.
        let resolved = if index < 0 {
            count as isize + index
        } else {
            index - 1
        };
        if resolved < 0 || resolved as usize >= count {
            return Err(format!(
                "{} index {index} is out of range ({count} defined before this line)",
                ELEMENTS[slot]
            ));
        }
    }
    Ok(true)
}

/// Joins `tobj`'s models into one mesh, drops degenerate triangles, fills in normals and uvs.
fn assemble(models: &[tobj::Model], scan: Scan, file: &str) -> Result<ObjImport, ObjError> {
    let mut mesh = Mesh::default();
    let mut warnings = scan.warnings;
    let mut needs_normal = Vec::new();
    let (mut computed_normals, mut zero_uvs) = (0_usize, 0_usize);
    let mut faces = scan
        .faces
        .iter()
        .flat_map(|f| std::iter::repeat_n(f, f.triangles));
    let mut dropped_lines = Vec::new();
    let mismatch = || {
        invalid(
            file,
            "tobj's triangles do not match the file's faces".into(),
            "whole file".into(),
        )
    };
    for model in models {
        let m = &model.mesh;
        let base = mesh.positions.len();
        let count = m.positions.len() / 3;
        // All indices `base + i` (i < count) fit in u32 if `base + count` does.
        let offset = u32::try_from(base + count)
            .map(|_| base as u32)
            .map_err(|_| {
                invalid(
                    file,
                    "more vertices than u32 indices address".into(),
                    "whole file".into(),
                )
            })?;
        mesh.positions
            .extend(m.positions.chunks_exact(3).map(Vec3::from_slice));
        if m.normals.len() == 3 * count {
            for n in m.normals.chunks_exact(3).map(Vec3::from_slice) {
                let unit = n.normalize_or_zero();
                needs_normal.push(unit == Vec3::ZERO);
                mesh.normals.push(unit);
            }
        } else {
            if !m.normals.is_empty() {
                warnings.push(format!(
                    "object '{}': only some vertices have normals; all recomputed",
                    model.name
                ));
            }
            needs_normal.extend(std::iter::repeat_n(true, count));
            mesh.normals.extend(std::iter::repeat_n(Vec3::ZERO, count));
        }
        if m.texcoords.len() == 2 * count {
            mesh.uvs
                .extend(m.texcoords.chunks_exact(2).map(Vec2::from_slice));
        } else {
            if !m.texcoords.is_empty() {
                warnings.push(format!(
                    "object '{}': only some vertices have texture coordinates; all set to (0, 0)",
                    model.name
                ));
            }
            zero_uvs += count;
            mesh.uvs.extend(std::iter::repeat_n(Vec2::ZERO, count));
        }
        for tri in m.indices.chunks_exact(3) {
            let face = faces.next().ok_or_else(mismatch)?;
            // tobj's indices are below its model's vertex count, so the sum fits (checked above;
            // an index past it would still not panic here and fail validation below).
            let t = [tri[0], tri[1], tri[2]].map(|i| i.saturating_add(offset));
            let [a, b, c] = t.map(|i| mesh.positions.get(i as usize));
            if a == b || b == c || c == a {
                dropped_lines.push(face.line);
                continue;
            }
            mesh.triangles.push(t);
            mesh.materials.push(face.material);
        }
    }
    if faces.next().is_some() {
        return Err(mismatch());
    }
    if !dropped_lines.is_empty() {
        let mut lines = dropped_lines.clone();
        lines.dedup();
        let shown: Vec<String> = lines.iter().take(10).map(usize::to_string).collect();
        let more = if lines.len() > 10 { ", ..." } else { "" };
        warnings.push(format!(
            "dropped {} triangles with fewer than three distinct vertices (from lines {}{more})",
            dropped_lines.len(),
            shown.join(", ")
        ));
    }
    if mesh.triangles.is_empty() {
        return Err(invalid(file, "no triangles".into(), "whole file".into()));
    }
    if needs_normal.contains(&true) {
        let averaged = mesh.vertex_normals();
        for ((n, needed), computed) in mesh.normals.iter_mut().zip(&needs_normal).zip(averaged) {
            if *needed {
                *n = computed;
                computed_normals += 1;
            }
        }
        warnings.push(format!("{computed_normals} vertices had no usable normal: set to the average of their faces' normals"));
    }
    if zero_uvs > 0 {
        warnings.push(format!(
            "{zero_uvs} vertices had no texture coordinates: set to (0, 0)"
        ));
    }
    mesh.validate().map_err(|source| ObjError::InvalidMesh {
        file: file.to_owned(),
        source,
    })?;
    Ok(ObjImport {
        mesh,
        material_names: scan.material_names,
        warnings,
        dropped_faces: dropped_lines.len(),
    })
}

/// The mesh as OBJ text: a comment, `v`, `vn`, `vt` lines (each number printed with `f32`'s
/// `Display`, the shortest text that parses back to the same value), then `usemtl material_K`
/// wherever the material index changes and one `f a/a/a b/b/b c/c/c` line per triangle with
/// 1-based indices (`a//a`, `a/a` or `a` when the mesh lacks uvs, normals or both, i.e. when
/// their count differs from the positions'). Expects a valid mesh ([`write_obj`] checks).
#[must_use]
pub fn to_obj_string(mesh: &Mesh) -> String {
    let n = mesh.positions.len();
    let (has_uv, has_normal) = (mesh.uvs.len() == n, mesh.normals.len() == n);
    let mut out = String::new();
    let mut line = |args: std::fmt::Arguments| {
        writeln!(out, "{args}").expect("writing to a String cannot fail")
    };
    line(format_args!(
        "# imsynth mesh: {n} vertices, {} triangles",
        mesh.triangles.len()
    ));
    for p in &mesh.positions {
        line(format_args!("v {} {} {}", p.x, p.y, p.z));
    }
    for v in mesh.normals.iter().filter(|_| has_normal) {
        line(format_args!("vn {} {} {}", v.x, v.y, v.z));
    }
    for uv in mesh.uvs.iter().filter(|_| has_uv) {
        line(format_args!("vt {} {}", uv.x, uv.y));
    }
    let corner = |i: u32| {
        let k = u64::from(i) + 1;
        match (has_uv, has_normal) {
            (true, true) => format!("{k}/{k}/{k}"),
            (false, true) => format!("{k}//{k}"),
            (true, false) => format!("{k}/{k}"),
            (false, false) => k.to_string(),
        }
    };
    let mut current = None;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let material = mesh.materials.get(t).copied().unwrap_or(0);
        if current != Some(material) {
            line(format_args!("usemtl material_{material}"));
            current = Some(material);
        }
        line(format_args!(
            "f {} {} {}",
            corner(tri[0]),
            corner(tri[1]),
            corner(tri[2])
        ));
    }
    out
}

/// Writes [`to_obj_string`] to `path` atomically (DESIGN §7, [`crate::io::atomic_write`]): into a
/// temporary file in the same folder, synced, then renamed over `path`.
///
/// # Errors
/// [`ObjError::InvalidMesh`] if the mesh fails [`Mesh::validate`] (nothing is written),
/// [`ObjError::Io`] if writing or renaming fails (no temporary file remains, `path` is
/// unchanged).
pub fn write_obj(mesh: &Mesh, path: &Path) -> Result<(), ObjError> {
    mesh.validate().map_err(|source| ObjError::InvalidMesh {
        file: path.display().to_string(),
        source,
    })?;
    Ok(write_bytes_atomically(
        path,
        to_obj_string(mesh).as_bytes(),
    )?)
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use glam::{DVec3, Vec2, Vec3};
    use imsynth_kernel::mesh::{sphere, unit_cube, Mesh};
    use proptest::prelude::*;

    use super::{
        load_obj, parse_obj, parse_obj_bytes, to_obj_string, write_obj, ObjError, ObjImport,
    };

    fn parse(text: &str) -> Result<ObjImport, ObjError> {
        parse_obj(text, "test.obj")
    }

    /// The `(what, location)` of an [`ObjError::InvalidData`], panicking on anything else.
    fn invalid_data(result: Result<ObjImport, ObjError>) -> (String, String) {
        match result {
            Err(ObjError::InvalidData {
                file,
                what,
                location,
            }) => {
                assert_eq!(file, "test.obj");
                (what, location)
            }
            other => panic!("expected InvalidData, got {other:?}"),
        }
    }

    /// A sphere (material 0) and a cube (material 1) in one mesh.
    fn sample_mesh() -> Mesh {
        let mut mesh = sphere(DVec3::new(0.25, -1.0, 3.0), 1.5, 7, 9).expect("valid sphere");
        let mut cube = unit_cube();
        cube.materials.fill(1);
        mesh.append(&cube).expect("fits");
        mesh
    }

    /// Asserts that `b` has the same triangles as `a` (same corners in the same order, same
    /// materials): positions and uvs bit for bit, normals within f32 renormalisation.
    fn assert_same_triangles(a: &Mesh, b: &Mesh) {
        assert_eq!(a.triangle_count(), b.triangle_count());
        assert_eq!(a.materials, b.materials);
        for (t, (ta, tb)) in a.triangles.iter().zip(&b.triangles).enumerate() {
            for (&i, &j) in ta.iter().zip(tb) {
                let (i, j) = (i as usize, j as usize);
                assert_eq!(a.positions[i], b.positions[j], "triangle {t}");
                assert_eq!(a.uvs[i], b.uvs[j], "triangle {t}");
                assert!(
                    (a.normals[i] - b.normals[j]).length() < 1e-6,
                    "triangle {t}"
                );
            }
        }
    }

    /// A fresh empty folder under the system's temporary folder.
    fn scratch_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("imsynth-obj-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temporary folder");
        dir
    }

    #[test]
    fn round_trip_write_then_parse_gives_the_same_mesh() {
        let mesh = sample_mesh();
        let import = parse(&to_obj_string(&mesh)).expect("own output parses");
        assert_same_triangles(&mesh, &import.mesh);
        assert_eq!(import.material_names, ["material_0", "material_1"]);
        assert_eq!(import.dropped_faces, 0);
        assert!(import.warnings.is_empty(), "{:?}", import.warnings);

        // Through a file, written atomically: no temporary file is left next to it.
        let dir = scratch_dir("round-trip");
        let path = dir.join("mesh.obj");
        write_obj(&mesh, &path).expect("written");
        write_obj(&mesh, &path).expect("overwritten");
        let loaded = load_obj(&path).expect("read back");
        assert_same_triangles(&mesh, &loaded.mesh);
        let names: Vec<_> = std::fs::read_dir(&dir)
            .expect("listing")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names, ["mesh.obj"]);
        std::fs::remove_dir_all(&dir).expect("cleanup");
    }

    #[test]
    fn f32_text_round_trips_exactly() {
        let awkward = [
            0.1_f32,
            -0.0,
            1e-30,
            3.402_823_5e38,
            f32::MIN_POSITIVE,
            1.0 / 3.0,
            16_777_217.0,
        ];
        let mesh = Mesh {
            positions: vec![
                Vec3::new(awkward[0], awkward[1], awkward[2]),
                Vec3::new(awkward[3], awkward[4], awkward[5]),
                Vec3::splat(awkward[6]),
            ],
            normals: vec![Vec3::Z; 3],
            uvs: vec![
                Vec2::new(0.1, 0.7),
                Vec2::new(1.0 / 3.0, 2.0 / 3.0),
                Vec2::ZERO,
            ],
            triangles: vec![[0, 1, 2]],
            materials: vec![0],
        };
        assert_same_triangles(&mesh, &parse(&to_obj_string(&mesh)).expect("parses").mesh);
    }

    #[test]
    fn non_finite_coordinates_are_errors_naming_the_vertex() {
        let face = "f 1 2 3\n";
        for (text, element) in [
            ("v 0 0 0\nv 1 nan 0\nv 0 1 0\n", "vertex 2"),
            ("v 0 0 0\nv 1 0 0\nv 0 inf 0\n", "vertex 3"),
            ("v 1e39 0 0\nv 1 0 0\nv 0 1 0\n", "vertex 1"),
            ("v 0 0 0\nv 1 0 0 1e-45\nv 0 1 0\n", "vertex 2"),
            ("v 0 0 0\nv 1 0 0 NaN\nv 0 1 0\n", "vertex 2"),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 -inf\n", "normal 1"),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt NaN 0\n",
                "texture coordinate 2",
            ),
        ] {
            let (what, location) = invalid_data(parse(&format!("{text}{face}")));
            assert!(
                what.contains(element) && what.contains("non-finite"),
                "{what}"
            );
            let line = text.lines().position(|l| {
                l.contains("nan")
                    || l.contains("inf")
                    || l.contains("NaN")
                    || l.contains("e3")
                    || l.contains("e-45")
            });
            assert_eq!(location, format!("line {}", line.expect("bad line") + 1));
        }
    }

    #[test]
    fn indices_out_of_range_are_errors() {
        let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
        for face in [
            "f 1 2 4",
            "f 0 1 2",
            "f -4 1 2",
            "f 1/2 2/1 3/1",
            "f 1//2 2//1 3//1",
            "f 1 2 9223372036854775807",
            "f 1/1/9000000000000000000 2/1/1 3/1/1",
            "f 1/-5/1 2/1/1 3/1/1",
        ] {
            let (what, location) = invalid_data(parse(&format!("{v}{face}\n")));
            assert!(what.contains("out of range"), "{face}: {what}");
            assert_eq!(location, "line 6");
        }
        // Relative indices count back from the last element defined.
        let ok = parse(&format!("{v}f -3/-1/-1 -2/1/1 -1/1/1\n")).expect("relative indices");
        assert_eq!(ok.mesh.triangle_count(), 1);
        // A number too large for an index is tobj's parse error.
        assert!(matches!(
            parse(&format!("{v}f 1 2 99999999999999999999\n")),
            Err(ObjError::Parse { .. })
        ));
    }

    #[test]
    fn tobj_turns_short_and_repeated_faces_into_degenerate_triangles() {
        // What tobj 4.0.5 itself does, which our check relies on.
        let options = tobj::LoadOptions {
            single_index: true,
            triangulate: true,
            ..Default::default()
        };
        let indices = |text: &str| {
            let (models, _) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| {
                Ok((Vec::new(), Default::default()))
            })
            .expect("tobj parses");
            models
                .into_iter()
                .flat_map(|m| m.mesh.indices)
                .collect::<Vec<u32>>()
        };
        let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        assert_eq!(indices(&format!("{v}f 1 2\n")), [0, 1, 1]);
        assert_eq!(indices(&format!("{v}f 1 1 2\n")), [0, 0, 1]);
        assert_eq!(indices(&format!("{v}f 3\n")), [0, 0, 0]);
        assert_eq!(
            indices(&format!("{v}l 1 2 3\n")),
            [0, 1, 2],
            "tobj reads polylines as faces"
        );
    }

    #[test]
    fn faces_with_fewer_than_three_distinct_vertices_are_dropped_and_counted() {
        // A duplicated position (vertex 4 = vertex 1) counts as the same vertex.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 0\nf 1 2\nf 1 1 2\nf 3\nf 1 2 3\nf 4 1 2\nf 1 2 3 3\n";
        let import = parse(text).expect("two good triangles");
        // tobj shares the vertices of equal `v/vt/vn` triples.
        assert_eq!(import.mesh.triangles, [[0, 1, 2], [0, 1, 2]]);
        // f 1 2, f 1 1 2, f 3, f 4 1 2, and the second fan triangle (1, 3, 3) of f 1 2 3 3.
        assert_eq!(import.dropped_faces, 5);
        let warning = import
            .warnings
            .iter()
            .find(|w| w.contains("dropped 5 triangles"))
            .expect("a warning");
        assert!(warning.contains("lines 5, 6, 7, 9, 10"), "{warning}");
        // Nothing left: an error.
        let (what, _) = invalid_data(parse("v 0 0 0\nv 1 0 0\nf 1 2\nf 1 1 1\n"));
        assert_eq!(what, "no triangles");
    }

    #[test]
    fn polygons_are_triangulated_as_fans() {
        let quad = parse("v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nf 1 2 3 4\n").expect("quad");
        assert_eq!(quad.mesh.triangles, [[0, 1, 2], [0, 2, 3]]);
        assert!((quad.mesh.area() - 2.0).abs() < 1e-12);
        // A regular pentagon, counter-clockwise seen from +z.
        let ring: String = (0..5)
            .map(|k| {
                let a = std::f32::consts::TAU * k as f32 / 5.0;
                format!("v {} {} 0\n", a.cos(), a.sin())
            })
            .collect();
        let pentagon = parse(&format!("{ring}f 1 2 3 4 5\n")).expect("pentagon");
        assert_eq!(pentagon.mesh.triangles, [[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
        for t in 0..3 {
            assert!((pentagon.mesh.face_normal(t) - Vec3::Z).length() < 1e-6);
        }
        let area = 2.5 * (std::f64::consts::TAU / 5.0).sin();
        assert!((pentagon.mesh.area() - area).abs() < 1e-6);
    }

    #[test]
    fn missing_normals_are_computed_and_missing_uvs_are_zero() {
        let import =
            parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\n").expect("two faces");
        let n = &import.mesh.normals;
        // tobj numbers vertices in order of first use: v1, v3, v2, v4.
        let both = (Vec3::NEG_Z + Vec3::NEG_Y).normalize();
        assert_eq!(
            n[..],
            [both, Vec3::NEG_Z, both, Vec3::NEG_Y],
            "averages of the incident faces"
        );
        assert!(import.mesh.uvs.iter().all(|&uv| uv == Vec2::ZERO));
        assert!(import
            .warnings
            .iter()
            .any(|w| w.contains("no usable normal")));
        assert!(import
            .warnings
            .iter()
            .any(|w| w.contains("no texture coordinates")));
        // Given normals are normalised; zero ones are computed.
        let given = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 2\nvn 0 0 0\nf 1//1 2//1 3//2\n")
            .expect("parses");
        assert_eq!(given.mesh.normals, [Vec3::Z, Vec3::Z, Vec3::Z]);
        // Normals on some vertices of an object only: all recomputed, with a warning.
        let mixed =
            parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 1 0 0\nf 1//1 2//1 3//1\nf 2 4 3\n")
                .expect("parses");
        assert!(
            mixed.mesh.normals.iter().all(|&n| n == Vec3::Z),
            "{:?}",
            mixed.mesh.normals
        );
        assert!(mixed
            .warnings
            .iter()
            .any(|w| w.contains("only some vertices have normals")));
    }

    #[test]
    fn empty_or_faceless_files_are_errors() {
        for text in [
            "",
            "\n\n",
            "# nothing\n",
            "v 1 2 3\nv 4 5 6\n",
            "\u{feff}",
            "o thing\ng group\n",
        ] {
            assert_eq!(
                invalid_data(parse(text)),
                ("no triangles".to_owned(), "whole file".to_owned()),
                "{text:?}"
            );
        }
    }

    #[test]
    fn parse_io_and_encoding_errors_name_the_file() {
        let parse_error = parse("v 1 2\nf 1 1 1\n").expect_err("two coordinates");
        assert!(matches!(
            parse_error,
            ObjError::Parse {
                source: tobj::LoadError::PositionParseError,
                ..
            }
        ));
        assert!(
            parse_error
                .to_string()
                .starts_with("test.obj: line 1: OBJ parse error"),
            "{parse_error}"
        );
        let later =
            parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nvn 1 x 0\n").expect_err("a bad normal");
        assert!(
            later.to_string().starts_with("test.obj: line 5: "),
            "{later}"
        );
        // Carriage returns alone as line ends are named as such, with their line.
        for (text, line) in [
            ("v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r", 1),
            ("v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\rf 1 2 3\r", 3),
        ] {
            let (what, location) = invalid_data(parse(text));
            assert!(what.contains("carriage return"), "{what}");
            assert_eq!(location, format!("line {line}"));
        }
        let missing = PathBuf::from("/nonexistent/imsynth/none.obj");
        let io = load_obj(&missing).expect_err("no such file");
        assert!(
            matches!(io, ObjError::Io(_))
                && io.to_string().contains("/nonexistent/imsynth/none.obj"),
            "{io}"
        );
        // Latin-1 in a name: read with a replacement character and a warning naming the line.
        let latin1 = parse_obj_bytes(
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl caf\xe9\nf 1 2 3\n",
            "test.obj",
        )
        .expect("readable despite the bad byte");
        assert_eq!(latin1.material_names, ["caf\u{fffd}"]);
        assert!(
            latin1.warnings[0].starts_with("line 4: not UTF-8"),
            "{:?}",
            latin1.warnings
        );
        // A bad byte inside a number is tobj's parse error; UTF-16 is refused.
        assert!(matches!(
            parse_obj_bytes(b"v 0 \xff 0\nf 1 1 1\n", "test.obj"),
            Err(ObjError::Parse { .. })
        ));
        let utf16 = parse_obj_bytes(b"\xfe\xff\x00v\x00 \x001", "test.obj");
        assert!(
            matches!(utf16, Err(ObjError::InvalidData { ref location, .. }) if location == "byte 0"),
            "{utf16:?}"
        );
        // A byte-order mark is skipped, CRLF line ends are fine.
        let bom =
            parse("\u{feff}v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n").expect("BOM and CRLF");
        assert_eq!(bom.mesh.positions[1], Vec3::X);
    }

    #[test]
    fn polylines_are_ignored_and_materials_follow_usemtl() {
        let text = "mtllib scene.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nl 1 2 3\nf 1 2 3\n\
                    usemtl red paint\nf 2 4 3\ng other\nusemtl blue\nf 1 2 4\nusemtl red paint\nf 1 2 3 4\n";
        let import = parse(text).expect("parses");
        assert_eq!(import.material_names, ["", "red paint", "blue"]);
        assert_eq!(import.mesh.materials, [0, 1, 2, 1, 1]);
        assert!(import.warnings.iter().any(|w| w.contains("1 polyline")));
        assert!(import
            .warnings
            .iter()
            .any(|w| w.contains("material library not read")));
    }

    #[test]
    fn write_obj_rejects_an_invalid_mesh_and_leaves_nothing() {
        let dir = scratch_dir("invalid");
        let mut mesh = unit_cube();
        mesh.positions[0].x = f32::NAN;
        let path = dir.join("bad.obj");
        assert!(matches!(
            write_obj(&mesh, &path),
            Err(ObjError::InvalidMesh { .. })
        ));
        // A folder that does not exist: an I/O error, no temporary file.
        let nowhere = dir.join("missing").join("x.obj");
        assert!(matches!(
            write_obj(&unit_cube(), &nowhere),
            Err(ObjError::Io(_))
        ));
        assert_eq!(std::fs::read_dir(&dir).expect("listing").count(), 0);
        std::fs::remove_dir_all(&dir).expect("cleanup");
    }

    /// A small valid OBJ with most features: groups, materials, quads, relative indices,
    /// `v/vt/vn`, `v//vn` and `w`.
    const SEED: &str =
        "# seed\nmtllib m.mtl\no box\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1\nv 0 0 1\n\
        v 1 0 1\nv 1 1 1\nv 0 2 2 2\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 -1\nvn 0 0 1\nusemtl a\n\
        f 1/1/1 4/2/1 3/3/1 2/1/1\nf 5//2 6//2 7//2 8//2\ng side\nusemtl b\nf -8 -7 -3 -4\n\
        f 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8 \n";

    /// Nasty replacements for one whitespace-separated token.
    const TOKENS: [&str; 17] = [
        "nan",
        "inf",
        "-inf",
        "1e39",
        "0",
        "-1",
        "-99",
        "99",
        "4294967296",
        "9223372036854775807",
        "-9223372036854775808",
        "1//",
        "/",
        "1/2/3/4",
        // Relative and huge texture/normal indices (tobj's own arithmetic overflows on these).
        "1/-9/1",
        "1//-9",
        "1/1/6148914691236517206",
    ];

    #[derive(Clone, Debug)]
    enum Mutation {
        FlipByte(usize, u8),
        Truncate(usize),
        DuplicateLine(usize),
        ReplaceToken(usize, usize),
    }

    fn mutation() -> impl Strategy<Value = Mutation> {
        prop_oneof![
            (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::FlipByte(i, b)),
            any::<usize>().prop_map(Mutation::Truncate),
            any::<usize>().prop_map(Mutation::DuplicateLine),
            (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Mutation::ReplaceToken(i, t)),
        ]
    }

    fn mutate(text: &[u8], m: &Mutation) -> Vec<u8> {
        let mut out = text.to_vec();
        if out.is_empty() {
            return out;
        }
        match *m {
            Mutation::FlipByte(i, b) => {
                let i = i % out.len();
                out[i] ^= b.max(1);
            }
            Mutation::Truncate(n) => out.truncate(n % out.len()),
            Mutation::DuplicateLine(i) => {
                let lines: Vec<&[u8]> = text.split(|&b| b == b'\n').collect();
                let line = lines[i % lines.len()].to_vec();
                let at = lines
                    .iter()
                    .take(i % lines.len())
                    .map(|l| l.len() + 1)
                    .sum::<usize>()
                    .min(out.len());
                out.splice(at..at, line.into_iter().chain([b'\n']));
            }
            Mutation::ReplaceToken(i, t) => {
                // Word `i / lines` of line `i % lines` (words separated by single spaces).
                let s = String::from_utf8_lossy(text);
                let mut lines: Vec<Vec<&str>> =
                    s.split('\n').map(|l| l.split(' ').collect()).collect();
                let count = lines.len();
                let words = &mut lines[i % count];
                let k = (i / count) % words.len();
                words[k] = TOKENS[t];
                out = lines
                    .iter()
                    .map(|l| l.join(" "))
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into_bytes();
            }
        }
        out
    }

    /// Ok must be a valid, non-empty mesh; errors are fine; a panic fails the test.
    fn check_outcome(result: Result<ObjImport, ObjError>) -> Result<(), TestCaseError> {
        if let Ok(import) = result {
            prop_assert_eq!(import.mesh.validate(), Ok(()));
            prop_assert!(import.mesh.triangle_count() > 0);
            prop_assert!(import
                .mesh
                .materials
                .iter()
                .all(|&m| (m as usize) < import.material_names.len()));
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn obj_parser_never_panics_on_random_bytes_or_mutations(
            bytes in prop::collection::vec(any::<u8>(), 0..256),
            mutations in prop::collection::vec(mutation(), 1..5),
        ) {
            check_outcome(parse_obj_bytes(&bytes, "random.obj"))?;
            check_outcome(parse_obj(&String::from_utf8_lossy(&bytes), "random.obj"))?;
            let mutated = mutations.iter().fold(SEED.as_bytes().to_vec(), |text, m| mutate(&text, m));
            check_outcome(parse_obj_bytes(&mutated, "mutated.obj"))?;
            check_outcome(parse_obj(&String::from_utf8_lossy(&mutated), "mutated.obj"))?;
        }
    }

    #[test]
    fn seed_is_valid() {
        let import = parse(SEED).expect("the seed parses");
        assert_eq!(import.mesh.triangle_count(), 12);
        assert!(
            (import.mesh.signed_volume() - 1.0).abs() < 1e-6,
            "closed, outward: {}",
            import.mesh.signed_volume()
        );
        assert_eq!(import.material_names, ["a", "b"]);
    }
}
