//! Structures shared with the z-buffer shaders, declared twice and tied together (STYLE):
//! each `#[repr(C)]` struct here matches the GLSL struct of the same name in
//! `shaders/common/gpu_scene.glsl` under std430 rules; `tests/tests/shader_layout.rs` writes every
//! field on the GPU and reads it back through these types, so drift fails a test.

use bytemuck::{Pod, Zeroable};

/// Column-major 4x4 matrix (`mat4`).
pub type Mat4Columns = [[f32; 4]; 4];

/// Per-frame constants (GLSL `SceneParams`, 224 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SceneParams {
    /// World to clip.
    pub view_proj: Mat4Columns,
    /// World to view.
    pub view: Mat4Columns,
    /// Eye position (w = 1) or, for parallel projections, unit direction towards the viewer
    /// (w = 0), in world space.
    pub eye: [f32; 4],
    /// Ambient intensity Ia (rgb, a unused).
    pub ambient: [f32; 4],
    /// Background colour.
    pub background: [f32; 4],
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Number of vertices.
    pub vertex_count: u32,
    /// Number of triangles.
    pub triangle_count: u32,
    /// Number of lights.
    pub light_count: u32,
    /// 1 to drop back faces.
    pub cull_backfaces: u32,
    /// Capacity of the sub-triangle buffer.
    pub sub_capacity: u32,
    /// Guard-band factor G: the clip stage clips against |x|, |y| <= G w.
    pub guard: f32,
}

/// Per-triangle data (GLSL `TriInfo`, 32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TriInfo {
    /// World-space unit face normal (xyz), w unused.
    pub face_normal: [f32; 4],
    /// Material index.
    pub material: u32,
    /// Object index.
    pub object: u32,
    /// Shading mode: 0 flat, 1 Gouraud, 2 Phong.
    pub shading: u32,
    /// Padding.
    pub pad: u32,
}

/// Material (GLSL `GpuMaterial`, 48 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    /// Base colour (rgb), a unused.
    pub color: [f32; 4],
    /// Ka.
    pub ka: f32,
    /// Kd.
    pub kd: f32,
    /// Ks.
    pub ks: f32,
    /// Specular exponent n.
    pub shininess: f32,
    /// Texture present: 1, else 0.
    pub has_texture: u32,
    /// First texel of the texture in the texel buffer.
    pub tex_offset: u32,
    /// Texture width.
    pub tex_width: u32,
    /// Texture height.
    pub tex_height: u32,
}

/// Light kinds in `GpuLight::kind`.
pub mod light_kind {
    /// Directional light.
    pub const DIRECTIONAL: u32 = 0;
    /// Point light.
    pub const POINT: u32 = 1;
    /// Spot light.
    pub const SPOT: u32 = 2;
}

/// Light (GLSL `GpuLight`, 80 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// Position (point, spot), w unused.
    pub position: [f32; 4],
    /// Unit direction of travel (directional) or cone axis (spot), w unused.
    pub direction: [f32; 4],
    /// Intensity Ip (rgb), a unused.
    pub color: [f32; 4],
    /// Attenuation c, l, q and cos(cutoff).
    pub attenuation_cutoff: [f32; 4],
    /// Spot exponent.
    pub exponent: f32,
    /// One of [`light_kind`].
    pub kind: u32,
    /// Padding.
    pub pad: [u32; 2],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_follow_std430() {
        assert_eq!(std::mem::size_of::<SceneParams>(), 2 * 64 + 3 * 16 + 8 * 4);
        assert_eq!(std::mem::size_of::<TriInfo>(), 32);
        assert_eq!(std::mem::size_of::<GpuMaterial>(), 48);
        assert_eq!(std::mem::size_of::<GpuLight>(), 80);
    }
}
