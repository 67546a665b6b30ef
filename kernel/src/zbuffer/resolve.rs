//! Resolve stage (DESIGN §3.5), CPU twin of `shaders/zbuffer/resolve.comp`: one pixel at a
//! time, the winning triangle of the visibility buffer is shaded (flat, Gouraud or Phong) and
//! the colour, view depth, normal, object id and primitive id are written.
//!
//! Perspective-correct barycentrics come straight from the scene triangle's clip-space
//! vertices by 2D homogeneous rasterization (Olano and Greer 1997): the weights of the point
//! that projects to pixel NDC `p = (px, py, 1)` are proportional to
//! `det(p, c1, c2), det(p, c2, c0), det(p, c0, c1)` with `ci = (xi, yi, wi)`, so clipped
//! triangles need no attribute bookkeeping.

use super::coverage::VIS_CLEAR;
use super::vertex::mat_mul;
use crate::framebuffer::Framebuffer;
use crate::gpu_scene::layout::{GpuLight, GpuMaterial, SceneParams, TriInfo};
use crate::shade::{illuminate, sample_bilinear, Lighting};
use glam::{Vec2, Vec3};

/// The vertex data the resolve stage reads.
#[derive(Clone, Copy, Debug)]
pub struct ResolveInputs<'a> {
    /// Frame constants.
    pub scene: &'a SceneParams,
    /// Clip-space vertices from the vertex stage.
    pub clip: &'a [[f32; 4]],
    /// World positions, xyz packed.
    pub positions: &'a [f32],
    /// World normals, xyz packed.
    pub normals: &'a [f32],
    /// uvs, packed.
    pub uvs: &'a [f32],
    /// Three vertex indices per triangle.
    pub indices: &'a [u32],
    /// Per-triangle data.
    pub tris: &'a [TriInfo],
    /// Materials.
    pub materials: &'a [GpuMaterial],
    /// Lights.
    pub lights: &'a [GpuLight],
    /// Texels.
    pub texels: &'a [[f32; 4]],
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

fn vec3_at(data: &[f32], i: u32) -> Vec3 {
    let i = 3 * i as usize;
    Vec3::new(data[i], data[i + 1], data[i + 2])
}

fn vec2_at(data: &[f32], i: u32) -> Vec2 {
    let i = 2 * i as usize;
    Vec2::new(data[i], data[i + 1])
}

fn interpolate3(v: [Vec3; 3], b: [f32; 3]) -> Vec3 {
    v[0] * b[0] + v[1] * b[1] + v[2] * b[2]
}

/// Unit vector towards the viewer at `p`: from `p` to the eye, or the constant direction of a
/// parallel projection.
#[must_use]
pub fn view_vector(eye: [f32; 4], p: Vec3) -> Vec3 {
    let e = Vec3::new(eye[0], eye[1], eye[2]);
    if eye[3] == 0.0 {
        e
    } else {
        (e - p).normalize_or_zero()
    }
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

/// Shades scene triangle `tri` at pixel `(x, y)`.
#[must_use]
pub fn shade_pixel(inp: &ResolveInputs<'_>, tri: u32, x: u32, y: u32) -> PixelSample {
    let f = inp.scene;
    let t = tri as usize;
    let idx = [
        inp.indices[3 * t],
        inp.indices[3 * t + 1],
        inp.indices[3 * t + 2],
    ];
    let c = idx.map(|i| inp.clip[i as usize]);
    let b = barycentrics(c, x, y, f.width, f.height);
    let pos = idx.map(|i| vec3_at(inp.positions, i));
    let nrm = idx.map(|i| vec3_at(inp.normals, i));
    let uv = idx.map(|i| vec2_at(inp.uvs, i));
    let info = &inp.tris[t];
    let material = &inp.materials[info.material as usize];
    let ambient = Vec3::new(f.ambient[0], f.ambient[1], f.ambient[2]);
    let p = interpolate3(pos, b);
    let face = Vec3::new(
        info.face_normal[0],
        info.face_normal[1],
        info.face_normal[2],
    );
    let sign = if face.dot(view_vector(f.eye, p)) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let smooth = || {
        let n = interpolate3(nrm, b).normalize_or_zero();
        if n == Vec3::ZERO {
            face * sign
        } else {
            n * sign
        }
    };
    let (lighting, normal) = match info.shading {
        0 => {
            let centroid = (pos[0] + pos[1] + pos[2]) * (1.0 / 3.0);
            let n = face * sign;
            (
                illuminate(
                    ambient,
                    inp.lights,
                    material,
                    centroid,
                    n,
                    view_vector(f.eye, centroid),
                ),
                n,
            )
        }
        1 => {
            let at_vertex = |i: usize| {
                let n = if nrm[i] == Vec3::ZERO { face } else { nrm[i] } * sign;
                illuminate(
                    ambient,
                    inp.lights,
                    material,
                    pos[i],
                    n,
                    view_vector(f.eye, pos[i]),
                )
            };
            (
                Lighting::blend([at_vertex(0), at_vertex(1), at_vertex(2)], b),
                smooth(),
            )
        }
        _ => {
            let n = smooth();
            (
                illuminate(ambient, inp.lights, material, p, n, view_vector(f.eye, p)),
                n,
            )
        }
    };
    let base = if material.has_texture != 0 {
        let st = uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2];
        sample_bilinear(
            inp.texels,
            material.tex_offset,
            material.tex_width,
            material.tex_height,
            st.x,
            st.y,
        )
    } else {
        Vec3::new(material.color[0], material.color[1], material.color[2])
    };
    let rgb = base * lighting.diffuse + lighting.specular;
    let view_p = mat_mul(&f.view, [p.x, p.y, p.z, 1.0]);
    PixelSample {
        color: [rgb.x, rgb.y, rgb.z, 1.0],
        depth: -view_p[2],
        normal: normal.to_array(),
    }
}

/// Resolves a whole visibility buffer into a framebuffer.
#[must_use]
pub fn resolve_stage(inp: &ResolveInputs<'_>, vis: &[u64]) -> Framebuffer {
    let f = inp.scene;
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
        fb.id[i] = inp.tris[tri as usize].object + 1;
        fb.prim[i] = tri + 1;
    }
    fb
}
