//! Local illumination (course IX): materials, lights and the intensity model
//! `I = Ka*Ia + sum over lights of att * Ip * (Kd * max(0, N.L) + Ks * max(0, R.V)^n)`.

use glam::Vec3;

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

use crate::gpu_scene::layout::{light_kind, GpuLight, GpuMaterial};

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

/// The course's local illumination model (IX.4-IX.6):
/// `I = Ka Ia + sum over lights of att Ip (Kd max(0, N.L) + Ks max(0, R.V)^n)`, the sum of
/// [`ambient_term`] and every [`light_term`].
#[must_use]
pub fn illuminate(
    ambient: Vec3,
    lights: &[GpuLight],
    m: &GpuMaterial,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Lighting {
    lights.iter().fold(ambient_term(ambient, m), |acc, light| {
        let t = light_term(light, m, p, n, v);
        Lighting {
            diffuse: acc.diffuse + t.diffuse,
            specular: acc.specular + t.specular,
        }
    })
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
