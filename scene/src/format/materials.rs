//! `[[materials]]` to `kernel::shade::Material` (Course IX: Ka, Kd, Ks, n) and their textures,
//! and the lookup of an object's material by name.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use imsynth_kernel::scene::{Material, Texture};

use super::check::{color, in_range, invalid, positive, to_f32, Invalid};
use super::file::MaterialEntry;
use super::locate::FieldPath;
use crate::io::png::load_texture;

/// The material an object without `material` uses: the one named so, else
/// `Material::default()`.
pub const DEFAULT_MATERIAL: &str = "default";

/// The scene's materials and textures, with the names objects refer to.
#[derive(Debug, Default)]
pub struct Materials {
    /// Materials in file order (plus the built-in default when an object needs it).
    pub materials: Vec<Material>,
    /// Textures, each image file loaded once.
    pub textures: Vec<Texture>,
    names: HashMap<String, u32>,
}

/// `x` in [0, 1] as f32.
fn unit(path: &FieldPath, x: f64) -> Result<f32, Invalid> {
    to_f32(path, in_range(path, x, 0.0, 1.0)?)
}

/// Converts `entries` (`materials[i]`), loading each texture relative to `base_dir`.
///
/// # Errors
/// A duplicate name, a value out of range, or a texture that cannot be read.
pub fn build_materials(entries: &[MaterialEntry], base_dir: &Path) -> Result<Materials, Invalid> {
    let mut out = Materials::default();
    let mut texture_files: HashMap<PathBuf, u32> = HashMap::new();
    let d = Material::default();
    for (i, e) in entries.iter().enumerate() {
        let path = FieldPath::root().key("materials").index(i);
        let f = |name: &str| path.key(name);
        if let Some(first) = out.names.get(&e.name) {
            return invalid(
                &f("name"),
                format!(
                    "duplicate material name '{}' (first: materials[{first}])",
                    e.name
                ),
            );
        }
        let rgb = color(
            &f("color"),
            e.color.unwrap_or(d.color.as_dvec3().to_array()),
        )?;
        if rgb.max_element() > 1.0 {
            return invalid(
                &f("color"),
                format!("components must be in [0, 1], got {:?}", rgb.to_array()),
            );
        }
        let texture = match &e.texture {
            Some(file) => {
                let resolved = base_dir.join(file);
                let next = u32::try_from(out.textures.len()).unwrap_or(u32::MAX);
                Some(match texture_files.get(&resolved) {
                    Some(&t) => t,
                    None => {
                        let tex = load_texture(&resolved).map_err(|e| Invalid {
                            field: f("texture"),
                            message: e.to_string(),
                        })?;
                        out.textures.push(tex);
                        texture_files.insert(resolved, next);
                        next
                    }
                })
            }
            None => None,
        };
        let shininess = e.shininess.map_or(Ok(f64::from(d.shininess)), |n| {
            in_range(&f("shininess"), n, 0.0, f64::from(f32::MAX))
        })?;
        let ior = e
            .ior
            .map_or(Ok(f64::from(d.ior)), |n| positive(&f("ior"), n))?;
        let reflectivity = e
            .reflectivity
            .map_or(Ok(d.reflectivity), |k| unit(&f("reflectivity"), k))?;
        let transparency = e
            .transparency
            .map_or(Ok(d.transparency), |k| unit(&f("transparency"), k))?;
        if reflectivity + transparency > 1.0 {
            let field = if e.transparency.is_some() {
                "transparency"
            } else {
                "reflectivity"
            };
            return invalid(
                &f(field),
                format!(
                    "reflectivity + transparency = {} exceeds 1 (the light a surface reflects \
                     and transmits is at most what reaches it)",
                    reflectivity + transparency
                ),
            );
        }
        out.materials.push(Material {
            color: rgb,
            ka: e.ka.map_or(Ok(d.ka), |k| unit(&f("ka"), k))?,
            kd: e.kd.map_or(Ok(d.kd), |k| unit(&f("kd"), k))?,
            ks: e.ks.map_or(Ok(d.ks), |k| unit(&f("ks"), k))?,
            shininess: to_f32(&f("shininess"), shininess)?,
            texture,
            reflectivity,
            transparency,
            ior: to_f32(&f("ior"), ior)?,
        });
        out.names
            .insert(e.name.clone(), u32::try_from(i).unwrap_or(u32::MAX));
    }
    Ok(out)
}

impl Materials {
    /// The index of material `name` (`field` is the object's `material` field), or of the
    /// default material when `name` is `None` (added on first use if no material is named
    /// [`DEFAULT_MATERIAL`]).
    ///
    /// # Errors
    /// `name` is not a defined material.
    pub fn index_of(&mut self, name: Option<&str>, field: &FieldPath) -> Result<u32, Invalid> {
        let key = name.unwrap_or(DEFAULT_MATERIAL);
        if let Some(&i) = self.names.get(key) {
            return Ok(i);
        }
        if let Some(name) = name {
            let mut known: Vec<&str> = self.names.keys().map(String::as_str).collect();
            known.sort_unstable();
            let known = if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            };
            return invalid(
                field,
                format!("unknown material '{name}' (defined: {known})"),
            );
        }
        let i = u32::try_from(self.materials.len()).unwrap_or(u32::MAX);
        self.materials.push(Material::default());
        self.names.insert(DEFAULT_MATERIAL.to_string(), i);
        Ok(i)
    }
}
