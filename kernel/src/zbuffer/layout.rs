//! Structures of the z-buffer's own stages shared with its shaders (`shaders/zbuffer/zbuffer.glsl`),
//! declared twice and tied together by `tests/tests/shader_layout.rs` (STYLE). The scene
//! structures both renderers read are in [`crate::gpu_scene::layout`].

use bytemuck::{Pod, Zeroable};

/// A (sub-)triangle after the clip stage (GLSL `SubTri`, 64 bytes): clip-space vertices and
/// the index of the scene triangle it came from.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SubTri {
    /// Clip-space vertices.
    pub v: [[f32; 4]; 3],
    /// Scene triangle index.
    pub tri: u32,
    /// Padding.
    pub pad: [u32; 3],
}

/// Raster-ready triangle from the setup stage (GLSL `SetupTri`, 64 bytes). Coordinates are
/// 24.8 fixed-point pixels; orientation is normalised so that `area > 0`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SetupTri {
    /// Fixed-point x of the three vertices.
    pub x: [i32; 3],
    /// Fixed-point y of the three vertices.
    pub y: [i32; 3],
    /// Pixel bounding box, inclusive: min x, min y, max x, max y. `min > max` when empty.
    pub bbox: [i32; 4],
    /// Depth z/w at vertex 0.
    pub z0: f32,
    /// `z1 - z0`.
    pub dz1: f32,
    /// `z2 - z0`.
    pub dz2: f32,
    /// `1 / area` (area = twice the signed area in fixed-point units squared).
    pub inv_area: f32,
    /// Scene triangle index.
    pub tri: u32,
    /// 0 dropped, 1 small (rasterized by one invocation), 2 large (tiled).
    pub kind: u32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_follow_std430() {
        assert_eq!(std::mem::size_of::<SubTri>(), 64);
        assert_eq!(std::mem::size_of::<SetupTri>(), 64);
    }
}
