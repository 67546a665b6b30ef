//! Local illumination and shading (course IX): the intensity model
//! `I = Ka*Ia + sum over lights of att * Ip * (Kd * max(0, N.L) + Ks * max(0, R.V)^n)` and
//! [`shade_surface`], the one function both renderers (the z-buffer's resolve stage and the
//! Whitted ray tracer) call to shade a surface point, flat, Gouraud or Phong. f32 CPU twin of
//! `shaders/common/shade.glsl` (same names, same operations in the same order).

use glam::Vec3;

use crate::gpu_scene::layout::{light_kind, GpuLight, GpuMaterial};
use crate::gpu_scene::prepare::SceneView;

/// Lighting at a point, split so textures can modulate it: the shaded colour is
/// `base * diffuse + specular` (mirrors `shaders/common/shade.glsl`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lighting {
    /// `Ka Ia + sum att Ip Kd max(0, N.L)`, multiplied by the base colour.
    pub diffuse: Vec3,
    /// `sum att Ip Ks max(0, R.V)^n`, added.
    pub specular: Vec3,
}

impl Lighting {
    /// `a * wa + b * wb + c * wc`, for Gouraud interpolation.
    #[must_use]
    pub fn blend(l: [Lighting; 3], w: [f32; 3]) -> Self {
        Self {
            diffuse: l[0].diffuse * w[0] + l[1].diffuse * w[1] + l[2].diffuse * w[2],
            specular: l[0].specular * w[0] + l[1].specular * w[1] + l[2].specular * w[2],
        }
    }
}

fn xyz(v: [f32; 4]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// The ambient term `Ka Ia` of the course's model (IX.4).
#[must_use]
pub fn ambient_term(ambient: Vec3, m: &GpuMaterial) -> Lighting {
    Lighting {
        diffuse: ambient * m.ka,
        specular: Vec3::ZERO,
    }
}

/// One light's term `att Ip (Kd max(0, N.L) + Ks max(0, R.V)^n)` (course IX.5-IX.6) at point
/// `p` with unit normal `n` and unit view vector `v` (towards the viewer), `R = 2 (N.L) N - L`;
/// point and spot lights attenuate by `min(1, 1 / (c + l d + q d^2))`, spot lights by
/// `cos(a)^exponent` inside the cone and 0 outside it. Mirrors `light_term` in
/// `shaders/common/shade.glsl`.
#[must_use]
pub fn light_term(light: &GpuLight, m: &GpuMaterial, p: Vec3, n: Vec3, v: Vec3) -> Lighting {
    let none = Lighting::default();
    let (l, mut att) = if light.kind == light_kind::DIRECTIONAL {
        (-xyz(light.direction), 1.0)
    } else {
        let d = xyz(light.position) - p;
        let dist = d.length();
        if dist <= 0.0 {
            return none;
        }
        let [c, lin, q, _] = light.attenuation_cutoff;
        (
            d / dist,
            (1.0 / (c + lin * dist + q * dist * dist)).min(1.0),
        )
    };
    if light.kind == light_kind::SPOT {
        let cos_a = (-l).dot(xyz(light.direction));
        if cos_a < light.attenuation_cutoff[3] {
            return none;
        }
        att *= cos_a.max(0.0).powf(light.exponent);
    }
    let n_dot_l = n.dot(l);
    if n_dot_l <= 0.0 || !att.is_finite() {
        return none;
    }
    let ip = xyz(light.color) * att;
    let r = n * (2.0 * n_dot_l) - l;
    let r_dot_v = r.dot(v).max(0.0);
    Lighting {
        diffuse: ip * (m.kd * n_dot_l),
        specular: ip * (m.ks * r_dot_v.powf(m.shininess)),
    }
}

/// Bilinear texture lookup with repeat at `(u, v)`; texel `(i, j)` has its centre at
/// `((i + 0.5) / w, (j + 0.5) / h)`, row 0 at v = 0.
#[must_use]
pub fn sample_bilinear(
    texels: &[[f32; 4]],
    offset: u32,
    width: u32,
    height: u32,
    u: f32,
    v: f32,
) -> Vec3 {
    let (w, h) = (width as i32, height as i32);
    let x = u * width as f32 - 0.5;
    let y = v * height as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let wrap = |i: f32, n: i32| (i as i64).rem_euclid(i64::from(n)) as u32;
    let at = |i: u32, j: u32| {
        let t = texels
            .get((offset + j * width + i) as usize)
            .copied()
            .unwrap_or([0.0; 4]);
        Vec3::new(t[0], t[1], t[2])
    };
    let (i0, i1) = (wrap(x0, w), wrap(x0 + 1.0, w));
    let (j0, j1) = (wrap(y0, h), wrap(y0 + 1.0, h));
    let top = at(i0, j0) * (1.0 - fx) + at(i1, j0) * fx;
    let bottom = at(i0, j1) * (1.0 - fx) + at(i1, j1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// Unit vector towards the viewer at `p`: from `p` to the eye, or the constant direction of a
/// parallel projection (`eye.w == 0`).
#[must_use]
pub fn view_vector(eye: [f32; 4], p: Vec3) -> Vec3 {
    let e = xyz(eye);
    if eye[3] == 0.0 {
        e
    } else {
        (e - p).normalize_or_zero()
    }
}

/// Where a surface point is seen from: the camera (the z-buffer, and the ray tracer's primary
/// hits, so both shade a pixel alike) or the origin of a secondary ray with unit direction
/// `d` (the view vector is then `-d`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Viewer {
    /// The scene's eye (or parallel viewing direction).
    Eye,
    /// A ray travelling along this unit direction.
    Ray(Vec3),
}

impl Viewer {
    /// The unit view vector at `q`.
    #[must_use]
    pub fn at(self, eye: [f32; 4], q: Vec3) -> Vec3 {
        match self {
            Self::Eye => view_vector(eye, q),
            Self::Ray(d) => -d,
        }
    }
}

/// A shaded surface point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaded {
    /// The point, interpolated from the triangle's vertices.
    pub p: Vec3,
    /// Shading normal, turned towards the viewer.
    pub normal: Vec3,
    /// Unit geometric normal of the triangle (as stored, not turned).
    pub face: Vec3,
    /// Colour `base * diffuse + specular`, where `base` is the material colour or its texel.
    pub color: Vec3,
}

fn interpolate3(v: [Vec3; 3], b: [f32; 3]) -> Vec3 {
    v[0] * b[0] + v[1] * b[1] + v[2] * b[2]
}

fn add(a: &mut Lighting, c: Lighting) {
    a.diffuse += c.diffuse;
    a.specular += c.specular;
}

/// Shades triangle `tri` of `scene` at barycentrics `b` (course IX.7): flat (the face normal,
/// lit at the centroid), Gouraud (each vertex lit, the lighting interpolated) or Phong (the
/// normal interpolated and lit at the point), as the triangle's `shading` says. The normals
/// are turned to the viewer's side; a vertex without a normal uses the face normal. A light
/// contributes only where `reaches(light, p, face)` (the ray tracer's shadow ray from the hit
/// point `p`; always true for the z-buffer), and is asked only when its term is not zero.
pub fn shade_surface(
    scene: &SceneView<'_>,
    tri: u32,
    b: [f32; 3],
    viewer: Viewer,
    mut reaches: impl FnMut(&GpuLight, Vec3, Vec3) -> bool,
) -> Shaded {
    let f = scene.params;
    let idx = scene.triangle(tri);
    let pos = idx.map(|i| scene.position(i));
    let nrm = idx.map(|i| scene.normal(i));
    let info = &scene.tris[tri as usize];
    let material = &scene.materials[info.material as usize];
    let ambient = xyz(f.ambient);
    let view = |q: Vec3| viewer.at(f.eye, q);
    let p = interpolate3(pos, b);
    let face = xyz(info.face_normal);
    let sign = if face.dot(view(p)) < 0.0 { -1.0 } else { 1.0 };
    let smooth = || {
        let n = interpolate3(nrm, b).normalize_or_zero();
        if n == Vec3::ZERO {
            face * sign
        } else {
            n * sign
        }
    };
    // The lighting at `q` with normal `n`: the ambient term and every light that reaches `p`.
    let mut lit_at = |q: Vec3, n: Vec3| {
        let mut acc = ambient_term(ambient, material);
        for light in scene.lights {
            let c = light_term(light, material, q, n, view(q));
            if c != Lighting::default() && reaches(light, p, face) {
                add(&mut acc, c);
            }
        }
        acc
    };
    let (lighting, normal) = match info.shading {
        0 => {
            let centroid = (pos[0] + pos[1] + pos[2]) * (1.0 / 3.0);
            let n = face * sign;
            (lit_at(centroid, n), n)
        }
        1 => {
            let vn = |i: usize| if nrm[i] == Vec3::ZERO { face } else { nrm[i] } * sign;
            let mut acc = [0, 1, 2].map(|_| ambient_term(ambient, material));
            for light in scene.lights {
                let c = [0, 1, 2].map(|i| light_term(light, material, pos[i], vn(i), view(pos[i])));
                if c.iter().any(|l| *l != Lighting::default()) && reaches(light, p, face) {
                    for i in 0..3 {
                        add(&mut acc[i], c[i]);
                    }
                }
            }
            (Lighting::blend(acc, b), smooth())
        }
        _ => {
            let n = smooth();
            (lit_at(p, n), n)
        }
    };
    let base = if material.has_texture != 0 {
        let uv = idx.map(|i| scene.uv(i));
        let st = uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2];
        sample_bilinear(
            scene.texels,
            material.tex_offset,
            material.tex_width,
            material.tex_height,
            st.x,
            st.y,
        )
    } else {
        xyz(material.color)
    };
    Shaded {
        p,
        normal,
        face,
        color: base * lighting.diffuse + lighting.specular,
    }
}
