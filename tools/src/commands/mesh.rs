//! `imsynth mesh KIND [KEY=VALUE ...] --out FILE.obj`: any primitive, surface or terrain of the
//! scene format written as an OBJ file, so the meshes can be used in other tools. The
//! parameters are exactly the scene file's `[[objects]]` fields for that kind, written as
//! TOML values (`radius=1.5`, `points=[[0,0,0],[1,0,0]]`, `transforms=[{scale=[2,2,2]}]`).

use std::path::Path;

use imsynth_scene::format::{parse_scene, Overrides};
use imsynth_scene::io::obj::write_obj;
use imsynth_scene::ObjError;
use imsynth_scene::{Error, FileError};

/// Name used for the command line in error messages.
const ORIGIN: &str = "<command line>";

/// The scene text of a one-object scene for `kind` with `params` (`KEY=VALUE` each).
///
/// # Errors
/// A parameter without `=`, or one that tries to start a new table.
pub fn object_toml(kind: &str, params: &[String]) -> Result<String, Error> {
    let mut text = format!("[[objects]]\nkind = {}\n", toml_string(kind));
    for p in params {
        let (key, value) = p
            .split_once('=')
            .ok_or_else(|| Error::Request(format!("parameter '{p}' is not KEY=VALUE")))?;
        let key = key.trim();
        if key.is_empty() || !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(Error::Request(format!(
                "parameter name '{key}' is not a field name"
            )));
        }
        if value.contains('\n') {
            return Err(Error::Request(format!(
                "parameter '{key}' spans several lines"
            )));
        }
        text.push_str(&format!("{key} = {}\n", value.trim()));
    }
    Ok(text)
}

fn toml_string(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// Builds the mesh (its `transforms` applied) and writes it to `out` atomically.
///
/// # Errors
/// A usage error, an invalid kind or parameter (bad input, with the field), or an I/O error.
pub fn mesh(kind: &str, params: &[String], out: &Path, base_dir: &Path) -> Result<usize, Error> {
    // A scene needs a camera; this one is never used (it comes after the object so error
    // lines count from the first parameter).
    let text = format!(
        "{}[camera]\nlook_at = {{ eye = [0, 0, 1], target = [0, 0, 0] }}\n",
        object_toml(kind, params)?
    );
    let loaded = parse_scene(&text, Path::new(ORIGIN), base_dir, &Overrides::default())?;
    let object = loaded
        .scene
        .objects
        .first()
        .ok_or_else(|| Error::Internal("the object was not built".into()))?;
    let mesh = object.mesh.transformed(object.transform);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(FileError::on("create the folder", dir))?;
    }
    write_obj(&mesh, out).map_err(|e| match e {
        ObjError::Io(f) => Error::File(f),
        other => Error::Internal(other.to_string()),
    })?;
    Ok(mesh.triangles.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_become_object_fields() {
        let t = object_toml("sphere", &["radius=2".into(), "npv = 5".into()]).expect("valid");
        assert_eq!(t, "[[objects]]\nkind = \"sphere\"\nradius = 2\nnpv = 5\n");
    }

    #[test]
    fn malformed_parameters_are_usage_errors() {
        for bad in ["radius", "=3", "a.b=1", "x=1\n[image]"] {
            assert!(
                matches!(object_toml("cube", &[bad.into()]), Err(Error::Request(_))),
                "{bad}"
            );
        }
    }
}
