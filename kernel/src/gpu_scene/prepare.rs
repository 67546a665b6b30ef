//! Flattening a [`Scene`] into the arrays both z-buffer paths read: world-space vertices
//! (object transforms applied in f64, rounded once to f32), per-triangle data, materials,
//! lights, texels and the frame constants. CPU-only; the GPU path uploads the result.

use super::layout::{light_kind, GpuLight, GpuMaterial, Mat4Columns, SceneParams, TriInfo};
use crate::scene::{Light, ShadingMode};
use crate::scene::{Scene, SceneError};
use glam::{DMat4, DVec4, Vec2, Vec3};

/// Guard-band pixel extent: fixed-point coordinates stay within +-2^15 pixels, so 24.8
/// fixed point fits i32 and edge functions fit i64 with room to spare.
pub const GUARD_PIXELS: f64 = 32768.0;

/// The flattened scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Prepared {
    /// Frame constants.
    pub params: SceneParams,
    /// World positions, xyz packed.
    pub positions: Vec<f32>,
    /// World unit normals, xyz packed.
    pub normals: Vec<f32>,
    /// Texture coordinates, uv packed.
    pub uvs: Vec<f32>,
    /// Vertex indices, three per triangle.
    pub indices: Vec<u32>,
    /// Per-triangle data.
    pub tris: Vec<TriInfo>,
    /// Materials.
    pub materials: Vec<GpuMaterial>,
    /// Lights.
    pub lights: Vec<GpuLight>,
    /// All textures' texels, concatenated (at least one texel so the buffer is never empty).
    pub texels: Vec<[f32; 4]>,
}

/// A prepared scene's arrays as both renderers bind them (the first bindings of
/// `shaders/zbuffer/resolve.comp` and `shaders/raytrace/render.comp`), borrowed.
#[derive(Clone, Copy, Debug)]
pub struct SceneView<'a> {
    /// Per-image constants.
    pub params: &'a SceneParams,
    /// World positions, xyz packed.
    pub positions: &'a [f32],
    /// World unit normals, xyz packed.
    pub normals: &'a [f32],
    /// Texture coordinates, uv packed.
    pub uvs: &'a [f32],
    /// Three vertex indices per triangle.
    pub indices: &'a [u32],
    /// Per-triangle data.
    pub tris: &'a [TriInfo],
    /// Materials.
    pub materials: &'a [GpuMaterial],
    /// Lights.
    pub lights: &'a [GpuLight],
    /// Texels of every texture.
    pub texels: &'a [[f32; 4]],
}

impl SceneView<'_> {
    /// The vertex indices of triangle `tri`.
    #[must_use]
    pub fn triangle(&self, tri: u32) -> [u32; 3] {
        let t = 3 * tri as usize;
        [self.indices[t], self.indices[t + 1], self.indices[t + 2]]
    }

    /// The world position of vertex `i`.
    #[must_use]
    pub fn position(&self, i: u32) -> Vec3 {
        let i = 3 * i as usize;
        Vec3::new(
            self.positions[i],
            self.positions[i + 1],
            self.positions[i + 2],
        )
    }

    /// The world normal of vertex `i` (zero where the mesh has none).
    #[must_use]
    pub fn normal(&self, i: u32) -> Vec3 {
        let i = 3 * i as usize;
        Vec3::new(self.normals[i], self.normals[i + 1], self.normals[i + 2])
    }

    /// The texture coordinates of vertex `i`.
    #[must_use]
    pub fn uv(&self, i: u32) -> Vec2 {
        let i = 2 * i as usize;
        Vec2::new(self.uvs[i], self.uvs[i + 1])
    }
}

impl Prepared {
    /// The arrays both renderers read.
    #[must_use]
    pub fn view(&self) -> SceneView<'_> {
        SceneView {
            params: &self.params,
            positions: &self.positions,
            normals: &self.normals,
            uvs: &self.uvs,
            indices: &self.indices,
            tris: &self.tris,
            materials: &self.materials,
            lights: &self.lights,
            texels: &self.texels,
        }
    }
}

/// Column-major f32 copy of a matrix (rounded once).
#[must_use]
pub fn columns(m: &DMat4) -> Mat4Columns {
    m.to_cols_array_2d().map(|c| c.map(|v| v as f32))
}

fn vec4(v: Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

fn shading_code(mode: ShadingMode) -> u32 {
    match mode {
        ShadingMode::Flat => 0,
        ShadingMode::Gouraud => 1,
        ShadingMode::Phong => 2,
    }
}

/// Guard-band factor G for an image: the clip stage keeps |x|, |y| <= G w, so pixel
/// coordinates stay within [`GUARD_PIXELS`].
#[must_use]
pub fn guard_factor(width: u32, height: u32) -> f32 {
    let side = f64::from(width.max(height));
    ((2.0 * GUARD_PIXELS / side) - 1.0).max(1.0) as f32
}

fn light(l: &Light) -> GpuLight {
    let unit = |d: Vec3| d.normalize_or_zero();
    match *l {
        Light::Directional { direction, color } => GpuLight {
            direction: vec4(unit(direction), 0.0),
            color: vec4(color, 0.0),
            kind: light_kind::DIRECTIONAL,
            ..GpuLight::default()
        },
        Light::Point {
            position,
            color,
            attenuation,
        } => GpuLight {
            position: vec4(position, 1.0),
            color: vec4(color, 0.0),
            attenuation_cutoff: [attenuation[0], attenuation[1], attenuation[2], -1.0],
            kind: light_kind::POINT,
            ..GpuLight::default()
        },
        Light::Spot {
            position,
            direction,
            color,
            attenuation,
            cutoff,
            exponent,
        } => GpuLight {
            position: vec4(position, 1.0),
            direction: vec4(unit(direction), 0.0),
            color: vec4(color, 0.0),
            attenuation_cutoff: [attenuation[0], attenuation[1], attenuation[2], cutoff.cos()],
            exponent,
            kind: light_kind::SPOT,
            pad: [0; 2],
        },
    }
}

/// Eye position (w = 1) or, for a parallel projection, the unit direction towards the viewer
/// (w = 0) in world space. The parallel direction is the projector direction of the whole
/// view-projection (the world direction that keeps clip x and y fixed, pointing to smaller
/// depth), so oblique projections get their true, non-perpendicular projectors.
#[must_use]
pub fn eye(camera: &crate::scene::Camera) -> [f32; 4] {
    let e = if camera.parallel {
        let inverse = (camera.projection * camera.view).inverse();
        (-inverse * DVec4::Z)
            .truncate()
            .normalize_or_zero()
            .extend(0.0)
    } else {
        camera.view.inverse() * DVec4::W
    };
    e.as_vec4().to_array()
}

/// Flattens a validated scene.
///
/// # Errors
/// The scene does not validate, or it has more vertices or triangles than u32 indices hold.
pub fn prepare(scene: &Scene) -> Result<Prepared, SceneError> {
    scene.validate()?;
    let mut p = Prepared::default();
    for (object_index, obj) in scene.objects.iter().enumerate() {
        let base = u32::try_from(p.positions.len() / 3).map_err(|_| SceneError::Value {
            what: "scene".into(),
            reason: "more than 2^32 vertices".into(),
        })?;
        let normal_matrix = obj.transform.inverse().transpose();
        let mesh = &obj.mesh;
        let world: Vec<Vec3> = mesh
            .positions
            .iter()
            .map(|q| obj.transform.transform_point3(q.as_dvec3()).as_vec3())
            .collect();
        for (q, n) in world.iter().zip(&mesh.normals) {
            let wn = normal_matrix
                .transform_vector3(n.as_dvec3())
                .normalize_or_zero()
                .as_vec3();
            p.positions.extend_from_slice(&q.to_array());
            p.normals.extend_from_slice(&wn.to_array());
        }
        for uv in &mesh.uvs {
            p.uvs.extend_from_slice(&uv.to_array());
        }
        for (t, &material) in mesh.triangles.iter().zip(&mesh.materials) {
            let [a, b, c] = t.map(|i| world[i as usize].as_dvec3());
            let face_normal = (b - a).cross(c - a).normalize_or_zero().as_vec3();
            p.indices.extend(t.iter().map(|&i| base + i));
            p.tris.push(TriInfo {
                face_normal: vec4(face_normal, 0.0),
                material,
                object: object_index as u32,
                shading: shading_code(obj.shading),
                pad: 0,
            });
        }
    }
    for m in &scene.materials {
        let mut g = GpuMaterial {
            color: vec4(m.color, 1.0),
            ka: m.ka,
            kd: m.kd,
            ks: m.ks,
            shininess: m.shininess,
            ..GpuMaterial::default()
        };
        if let Some(t) = m.texture.and_then(|t| scene.textures.get(t as usize)) {
            g.has_texture = 1;
            g.tex_width = t.width;
            g.tex_height = t.height;
            g.tex_offset = p.texels.len() as u32;
            p.texels.extend_from_slice(&t.texels);
        }
        p.materials.push(g);
    }
    if p.materials.is_empty() {
        p.materials.push(GpuMaterial::default());
    }
    if p.texels.is_empty() {
        p.texels.push([0.0; 4]);
    }
    p.lights = scene.lights.iter().map(light).collect();
    let triangle_count = p.tris.len() as u32;
    p.params = SceneParams {
        view_proj: columns(&(scene.camera.projection * scene.camera.view)),
        view: columns(&scene.camera.view),
        eye: eye(&scene.camera),
        ambient: vec4(scene.ambient, 0.0),
        background: scene.background,
        width: scene.width,
        height: scene.height,
        vertex_count: (p.positions.len() / 3) as u32,
        triangle_count,
        light_count: p.lights.len() as u32,
        cull_backfaces: u32::from(scene.cull_backfaces),
        sub_capacity: triangle_count + (triangle_count / 4).max(1024),
        guard: guard_factor(scene.width, scene.height),
    };
    Ok(p)
}
