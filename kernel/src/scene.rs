//! What a renderer takes (DESIGN §1): a camera, lights, materials, textures and objects, all
//! validated. Built by `imsynth_scene::format` from TOML or by code; both renderers (CPU reference
//! and GPU kernels) read exactly this. The materials, lights and shading modes are the course's
//! (IX); their illumination model is [`crate::shade`].

use crate::mesh::Mesh;
use glam::{DMat4, Vec3};

/// How a surface is shaded (course IX.7).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadingMode {
    /// One intensity per face, from the face normal at the face centroid (IX.7.1.1).
    Flat,
    /// Intensities computed at the vertices and interpolated (IX.7.1.3).
    Gouraud,
    /// Normals interpolated, intensity per pixel (IX.7.1.4).
    #[default]
    Phong,
}

/// Surface material: colour and the course's coefficients.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Linear RGB base colour (multiplies the ambient and diffuse terms).
    pub color: Vec3,
    /// Ambient coefficient Ka.
    pub ka: f32,
    /// Diffuse coefficient Kd.
    pub kd: f32,
    /// Specular coefficient Ks.
    pub ks: f32,
    /// Specular exponent n.
    pub shininess: f32,
    /// Index into the scene's textures; the texel (bilinear, repeat) replaces `color`.
    pub texture: Option<u32>,
    /// Mirror reflectivity in [0, 1] (ray tracer).
    pub reflectivity: f32,
    /// Transparency in [0, 1] (ray tracer).
    pub transparency: f32,
    /// Index of refraction (ray tracer).
    pub ior: f32,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            color: Vec3::splat(0.8),
            ka: 0.2,
            kd: 0.7,
            ks: 0.3,
            shininess: 32.0,
            texture: None,
            reflectivity: 0.0,
            transparency: 0.0,
            ior: 1.5,
        }
    }
}

/// A light source (course IX.3). Colours are linear RGB intensities Ip.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Parallel light travelling along `direction` (from the light towards the scene).
    Directional {
        /// Travel direction (need not be unit).
        direction: Vec3,
        /// Intensity Ip.
        color: Vec3,
    },
    /// Point light with attenuation `1 / (c + l d + q d^2)`, capped at 1.
    Point {
        /// World position.
        position: Vec3,
        /// Intensity Ip.
        color: Vec3,
        /// Constant, linear and quadratic attenuation (c, l, q).
        attenuation: [f32; 3],
    },
    /// Spot light: a point light limited to a cone, with the Warn factor `cos(angle)^exponent`.
    Spot {
        /// World position.
        position: Vec3,
        /// Cone axis direction (from the light).
        direction: Vec3,
        /// Intensity Ip.
        color: Vec3,
        /// Constant, linear and quadratic attenuation (c, l, q).
        attenuation: [f32; 3],
        /// Half-angle of the cone in radians.
        cutoff: f32,
        /// Falloff exponent.
        exponent: f32,
    },
}

/// An RGBA texture in linear colour, row 0 at v = 0 (the top of the image).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Texels, row-major.
    pub texels: Vec<[f32; 4]>,
}

/// A camera: world-to-view and view-to-clip (Vulkan clip space) transforms.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// World to view (camera at the origin looking down -z, y up).
    pub view: DMat4,
    /// View to clip (see `kernel::projection`).
    pub projection: DMat4,
    /// Whether the projection is parallel (rays and view vectors are parallel).
    pub parallel: bool,
}

/// One object: a mesh placed in the world with a shading mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Name from the scene file (for errors and ids).
    pub name: String,
    /// The mesh in object space.
    pub mesh: Mesh,
    /// Object to world.
    pub transform: DMat4,
    /// Shading mode.
    pub shading: ShadingMode,
}

/// A complete scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Background colour (linear RGBA).
    pub background: [f32; 4],
    /// The camera.
    pub camera: Camera,
    /// Ambient intensity Ia.
    pub ambient: Vec3,
    /// Light sources.
    pub lights: Vec<Light>,
    /// Materials, indexed by the meshes' per-triangle material indices.
    pub materials: Vec<Material>,
    /// Textures, indexed by `Material::texture`.
    pub textures: Vec<Texture>,
    /// Objects; object `i` has id `i + 1`.
    pub objects: Vec<Object>,
    /// Whether back-facing triangles are dropped.
    pub cull_backfaces: bool,
}

/// A scene that renderers cannot use, with the offending part named.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SceneError {
    /// Image size zero or too large.
    #[error("image size {width}x{height} is invalid (each side 1..=16384)")]
    ImageSize {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// A mesh is inconsistent.
    #[error("object '{object}': {reason}")]
    Mesh {
        /// Object name.
        object: String,
        /// What is wrong.
        reason: String,
    },
    /// A value is not finite or out of range.
    #[error("{what}: {reason}")]
    Value {
        /// Which value.
        what: String,
        /// What is wrong.
        reason: String,
    },
}

/// Largest image side accepted by the renderers.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Largest magnitude of a world coordinate the renderers accept, `2^24`: every vertex after
/// its transforms (and deformations), the eye, the target and the light positions. With it
/// the f32 products of the ray tracer's triangle test (three coordinate differences) and of
/// the z-buffer's resolve stay far from overflow, and f32 still holds every integer
/// (docs/scene-format.md, "Accepted ranges").
pub const MAX_COORDINATE: f64 = 16_777_216.0;

/// Whether every component of `p` is finite and at most [`MAX_COORDINATE`] in magnitude.
#[must_use]
pub fn in_coordinate_range(p: [f64; 3]) -> bool {
    p.iter().all(|x| x.abs() <= MAX_COORDINATE)
}

impl Scene {
    /// Checks everything the renderers index or divide by: image size, finite matrices and
    /// vertex data, indices and per-attribute counts, material and texture indices.
    ///
    /// # Errors
    /// The first problem found, naming the object or value.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.width == 0
            || self.height == 0
            || self.width > MAX_IMAGE_SIDE
            || self.height > MAX_IMAGE_SIDE
        {
            return Err(SceneError::ImageSize {
                width: self.width,
                height: self.height,
            });
        }
        let value = |what: &str, reason: &str| SceneError::Value {
            what: what.into(),
            reason: reason.into(),
        };
        if !self.camera.view.is_finite() || !self.camera.projection.is_finite() {
            return Err(value("camera", "matrix is not finite"));
        }
        for (i, m) in self.materials.iter().enumerate() {
            if let Some(t) = m.texture {
                let ok = self.textures.get(t as usize).is_some_and(|t| {
                    t.width > 0
                        && t.height > 0
                        && t.texels.len() == t.width as usize * t.height as usize
                });
                if !ok {
                    return Err(value(
                        &format!("material {i}"),
                        &format!("texture {t} is missing or malformed"),
                    ));
                }
            }
        }
        for obj in &self.objects {
            let mesh_err = |reason: String| SceneError::Mesh {
                object: obj.name.clone(),
                reason,
            };
            let m = &obj.mesh;
            let n = m.positions.len();
            if m.normals.len() != n || m.uvs.len() != n {
                return Err(mesh_err(format!(
                    "{n} positions but {} normals and {} uvs",
                    m.normals.len(),
                    m.uvs.len()
                )));
            }
            if m.materials.len() != m.triangles.len() {
                return Err(mesh_err(format!(
                    "{} triangles but {} material indices",
                    m.triangles.len(),
                    m.materials.len()
                )));
            }
            if !obj.transform.is_finite() {
                return Err(mesh_err("transform is not finite".into()));
            }
            if m.positions.iter().chain(&m.normals).any(|v| !v.is_finite())
                || m.uvs.iter().any(|v| !v.is_finite())
            {
                return Err(mesh_err("vertex data is not finite".into()));
            }
            if let Some(t) = m
                .triangles
                .iter()
                .find(|t| t.iter().any(|&i| i as usize >= n))
            {
                return Err(mesh_err(format!(
                    "triangle {t:?} indexes past {n} vertices"
                )));
            }
            if let Some(&mat) = m
                .materials
                .iter()
                .find(|&&k| k as usize >= self.materials.len())
            {
                return Err(mesh_err(format!(
                    "material {mat} does not exist ({} defined)",
                    self.materials.len()
                )));
            }
        }
        Ok(())
    }
}
