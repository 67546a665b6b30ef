//! Structures shared with the ray-tracing shaders, declared twice and tied together (STYLE):
//! each `#[repr(C)]` struct here matches the GLSL struct of the same name in
//! `shaders/raytrace/raytrace.glsl` under std430 rules. The sizes are tested below;
//! `tests/tests/raytrace_gpu_cpu.rs` checks every field end to end (GPU results equal the CPU's).

use bytemuck::{Pod, Zeroable};

/// A triangle in BVH leaf order (GLSL `RtTriangle`, 48 bytes): world-space vertices and the
/// scene triangle index.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RtTriangle {
    /// Vertex 0.
    pub v0: [f32; 3],
    /// Scene triangle index.
    pub tri: u32,
    /// Vertex 1.
    pub v1: [f32; 3],
    /// Padding.
    pub pad0: u32,
    /// Vertex 2.
    pub v2: [f32; 3],
    /// Padding.
    pub pad1: u32,
}

impl RtTriangle {
    /// The triangles `world` in BVH leaf `order` (`Bvh::order`), each tagged with its index
    /// in `world`: the triangle buffer the traversal reads.
    #[must_use]
    pub fn in_leaf_order(world: &[[glam::Vec3; 3]], order: &[u32]) -> Vec<Self> {
        order
            .iter()
            .map(|&i| {
                let [v0, v1, v2] = world[i as usize].map(|v| v.to_array());
                Self {
                    v0,
                    tri: i,
                    v1,
                    pad0: 0,
                    v2,
                    pad1: 0,
                }
            })
            .collect()
    }
}

/// The ray-tracing part of a material (GLSL `RtMaterial`, 16 bytes), parallel to
/// `gpu_scene::layout::GpuMaterial` (same index).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RtMaterial {
    /// Mirror reflectivity kr in [0, 1].
    pub reflectivity: f32,
    /// Transparency kt in [0, 1], with kr + kt <= 1.
    pub transparency: f32,
    /// Index of refraction (> 0) of the material, the outside being vacuum (1).
    pub ior: f32,
    /// Padding.
    pub pad: u32,
}

/// Per-frame ray-tracing constants (GLSL `TraceParams`, 176 bytes), beside the z-buffer's
/// `SceneParams`. The primary ray of pixel `(x, y)` is affine in the pixel index
/// (`whitted::primary_rays` computes the coefficients in f64 from the camera):
/// `origin = ray_origin + x origin_dx + y origin_dy`, `dir = ray_dir + x dir_dx + y dir_dy`,
/// and its value of the clip plane `k` (near: clip `z >= 0`; far: clip `w - z >= 0`) at
/// `origin + t dir` is `a + t b`, with `a = a0 + x ax + y ay` stored as `(a0, ax, ay, 0)` in
/// `near_a`/`far_a` and `b` likewise in `near_b`/`far_b`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TraceParams {
    /// Origin of the primary ray of pixel (0, 0) (xyz), w unused.
    pub ray_origin: [f32; 4],
    /// Change of the origin per pixel to the right.
    pub origin_dx: [f32; 4],
    /// Change of the origin per pixel down.
    pub origin_dy: [f32; 4],
    /// Direction of the primary ray of pixel (0, 0) (xyz), w unused.
    pub ray_dir: [f32; 4],
    /// Change of the direction per pixel to the right.
    pub dir_dx: [f32; 4],
    /// Change of the direction per pixel down.
    pub dir_dy: [f32; 4],
    /// Near-plane value of the ray origin: `(a0, ax, ay, 0)`.
    pub near_a: [f32; 4],
    /// Near-plane rate along the ray direction: `(b0, bx, by, 0)`.
    pub near_b: [f32; 4],
    /// Far-plane value of the ray origin: `(a0, ax, ay, 0)`.
    pub far_a: [f32; 4],
    /// Far-plane rate along the ray direction: `(b0, bx, by, 0)`.
    pub far_b: [f32; 4],
    /// Largest number of reflection/refraction bounces after the primary hit.
    pub max_depth: u32,
    /// 1 to cast shadow rays, 0 to light every point by every light.
    pub shadows: u32,
    /// Number of BVH nodes.
    pub node_count: u32,
    /// Number of triangles.
    pub triangle_count: u32,
}

/// A ray `origin + t dir` for `t` in `(t_min, t_max]` (GLSL `Ray`, 32 bytes). `dir` need not
/// be unit length; `t` is measured in units of `dir`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Ray {
    /// Origin.
    pub origin: [f32; 3],
    /// Exclusive lower bound of `t`.
    pub t_min: f32,
    /// Direction.
    pub dir: [f32; 3],
    /// Inclusive upper bound of `t` (may be `+inf`).
    pub t_max: f32,
}

/// A closest-hit result (GLSL `Hit`, 16 bytes): `t`, the barycentric weights `u`, `v` of
/// vertices 1 and 2 (vertex 0 has `1 - u - v`), and the scene triangle, [`NO_HIT`] on a miss.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Hit {
    /// Ray parameter of the hit (`t_max` of the ray on a miss).
    pub t: f32,
    /// Weight of vertex 1.
    pub u: f32,
    /// Weight of vertex 2.
    pub v: f32,
    /// Scene triangle index or [`NO_HIT`].
    pub tri: u32,
}

/// `Hit::tri` of a miss.
pub const NO_HIT: u32 = u32::MAX;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_follow_std430() {
        assert_eq!(std::mem::size_of::<RtTriangle>(), 48);
        assert_eq!(std::mem::size_of::<RtMaterial>(), 16);
        assert_eq!(std::mem::size_of::<TraceParams>(), 176);
        assert_eq!(std::mem::size_of::<Ray>(), 32);
        assert_eq!(std::mem::size_of::<Hit>(), 16);
    }
}
