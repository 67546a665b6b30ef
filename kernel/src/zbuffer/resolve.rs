//! Resolve stage (DESIGN §3.5), CPU twin of `shaders/zbuffer/resolve.comp`: one pixel at a
//! time, the winning triangle of the visibility buffer is shaded ([`shade_surface`]: flat,
//! Gouraud or Phong) and the colour, view depth, normal, object id and primitive id are written.
//!
//! Perspective-correct barycentrics come straight from the scene triangle's clip-space
//! vertices by 2D homogeneous rasterization (Olano and Greer 1997): the weights of the point
//! that projects to pixel NDC `p = (px, py, 1)` are proportional to
//! `det(p, c1, c2), det(p, c2, c0), det(p, c0, c1)` with `ci = (xi, yi, wi)`, so clipped
//! triangles need no attribute bookkeeping.

use super::coverage::VIS_CLEAR;
use super::vertex::mat_mul;
use crate::framebuffer::Framebuffer;
use crate::gpu_scene::prepare::SceneView;
use crate::shade::{shade_surface, Viewer};

/// What the resolve stage reads: the scene and the vertex stage's clip-space vertices.
#[derive(Clone, Copy, Debug)]
pub struct ResolveInputs<'a> {
    /// The prepared scene.
    pub scene: SceneView<'a>,
    /// Clip-space vertices from the vertex stage.
    pub clip: &'a [[f32; 4]],
}

/// `det(a, b, c) = a . (b x c)` on the (x, y, w) components, in a fixed order.
#[must_use]
pub fn det3(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> f32 {
    let cx = b[1] * c[2] - b[2] * c[1];
    let cy = b[2] * c[0] - b[0] * c[2];
    let cz = b[0] * c[1] - b[1] * c[0];
    a[0] * cx + a[1] * cy + a[2] * cz
}

/// Perspective-correct barycentric weights of the scene triangle `c` at pixel `(x, y)` of a
/// `width` x `height` image; `(1/3, 1/3, 1/3)` when the triangle is degenerate there.
#[must_use]
pub fn barycentrics(c: [[f32; 4]; 3], x: u32, y: u32, width: u32, height: u32) -> [f32; 3] {
    let px = (x as f32 + 0.5) * (2.0 / width as f32) - 1.0;
    let py = (y as f32 + 0.5) * (2.0 / height as f32) - 1.0;
    let p = [px, py, 1.0];
    let h = c.map(|v| [v[0], v[1], v[3]]);
    let l0 = det3(p, h[1], h[2]);
    let l1 = det3(p, h[2], h[0]);
    let l2 = det3(p, h[0], h[1]);
    let sum = l0 + l1 + l2;
    if sum == 0.0 || !sum.is_finite() {
        return [1.0 / 3.0; 3];
    }
    [l0 / sum, l1 / sum, l2 / sum]
}

/// Shaded result of one pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelSample {
    /// Linear RGBA.
    pub color: [f32; 4],
    /// View depth.
    pub depth: f32,
    /// World normal, oriented towards the viewer.
    pub normal: [f32; 3],
}

/// Shades scene triangle `tri` at pixel `(x, y)` ([`shade_surface`] seen from the eye, every
/// light reaching).
#[must_use]
pub fn shade_pixel(inp: &ResolveInputs<'_>, tri: u32, x: u32, y: u32) -> PixelSample {
    let f = inp.scene.params;
    let c = inp.scene.triangle(tri).map(|i| inp.clip[i as usize]);
    let b = barycentrics(c, x, y, f.width, f.height);
    let s = shade_surface(&inp.scene, tri, b, Viewer::Eye, |_, _, _| true);
    let view_p = mat_mul(&f.view, [s.p.x, s.p.y, s.p.z, 1.0]);
    PixelSample {
        color: [s.color.x, s.color.y, s.color.z, 1.0],
        depth: -view_p[2],
        normal: s.normal.to_array(),
    }
}

/// Resolves a whole visibility buffer into a framebuffer.
#[must_use]
pub fn resolve_stage(inp: &ResolveInputs<'_>, vis: &[u64]) -> Framebuffer {
    let f = inp.scene.params;
    let mut fb = Framebuffer::new(f.width, f.height, f.background);
    for (i, &v) in vis.iter().enumerate() {
        if v == VIS_CLEAR {
            continue;
        }
        let tri = (v & 0xffff_ffff) as u32;
        let (x, y) = (i as u32 % f.width, i as u32 / f.width);
        let s = shade_pixel(inp, tri, x, y);
        fb.color[i] = s.color;
        fb.depth[i] = s.depth;
        fb.normal[i] = s.normal;
        fb.id[i] = inp.scene.tris[tri as usize].object + 1;
        fb.prim[i] = tri + 1;
    }
    fb
}
