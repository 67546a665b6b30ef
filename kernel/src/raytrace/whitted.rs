//! Whitted-style ray tracing of one pixel, CPU twin of `shaders/raytrace/render.comp` (same
//! names, same operations in the same order, one pixel per invocation).
//!
//! # Primary rays (course VIII.4.4.1)
//! Pixel `(x, y)` has NDC `((x + 0.5) 2/W - 1, (y + 0.5) 2/H - 1)` (Vulkan: y down). Its
//! points at depth 0 and 1, unprojected by the inverse view-projection, give the ray
//! `origin = near`, `dir = far - near`, `t` in `(0, 1]`: a pixel-centre ray for every camera
//! (converging for perspective, parallel for parallel projections, oblique for oblique ones),
//! clipped to the same near and far planes as the z-buffer's. Back faces are skipped when the
//! scene culls them (primary rays only).
//!
//! # Local illumination and shadows (course IX.4-IX.7)
//! A primary hit is shaded exactly as the z-buffer's resolve stage shades its pixel (flat at
//! the centroid with the face normal, Gouraud at the vertices then interpolated, Phong per
//! point; normals and view vectors oriented the same way, textures the same), with one change
//! (course IX.7.2): every light `k` whose contribution is non-zero casts one shadow ray from
//! the hit point `p` towards it (any hit; directional lights at infinity, point and spot lights
//! up to their position), and an occluded light contributes nothing, so a point occluded from
//! every light keeps only the ambient term. The sum is accumulated light by light in the
//! z-buffer's order, so with no occluder the colour is the z-buffer's. Gouraud sums the visible
//! lights at each vertex, then interpolates. Every object is opaque to shadow rays.
//! Secondary hits are shaded the same way with the view vector `-dir`.
//!
//! # Reflection and refraction (combination rule)
//! With `kr` = reflectivity, `kt` = transparency (`kr + kt <= 1`) and the exact unpolarised
//! Fresnel reflectance `F` of a dielectric of index `ior` in vacuum,
//! `I = (1 - kr - kt) I_local + (kr + kt F) I_reflected + kt (1 - F) I_refracted`.
//! The ray enters when it travels against the geometric (outward) normal (`eta = 1 / ior`) and
//! leaves otherwise (`eta = ior`). With `n` the shading normal facing the incoming ray and
//! `cos_i = -d.n`: reflection `r = d + 2 cos_i n`; Snell `sin_t = eta sin_i`,
//! `sin_t^2 = eta^2 (1 - cos_i^2)`, total internal reflection (`F = 1`) when it is `>= 1`, else
//! `cos_t = sqrt(1 - sin_t^2)`, `t = eta d + (eta cos_i - cos_t) n`,
//! `rs = (eta cos_i - cos_t) / (eta cos_i + cos_t)`, `rp = (cos_i - eta cos_t) / (cos_i + eta cos_t)`,
//! `F = (rs^2 + rp^2) / 2`. A ray that hits nothing returns the background colour.
//!
//! The recursion is an explicit depth-first stack (GLSL has none): entries carry a ray, its
//! weight (product of the factors above) and its depth. Popping an entry adds
//! `weight * (1 - kr - kt) * local` to the pixel and pushes the refracted ray, then the
//! reflected one (so reflection is followed first), each with a non-zero weight, while
//! `depth < max_depth`. At most one entry per depth is pending plus one, so
//! [`MAX_TRACE_DEPTH`]` + 1` entries suffice.
//!
//! Secondary rays start at the hit point moved off the surface by Wächter and Binder's
//! integer-ULP offset along the geometric normal, on the side the new ray leaves towards (Ray
//! Tracing Gems, ch. 6).

use super::intersect::{closest_hit, occluded, Accel};
use super::layout::{Hit, Ray, RtMaterial, TraceParams, NO_HIT};
use crate::gpu_scene::layout::{light_kind, GpuLight, SceneParams};
use crate::gpu_scene::prepare::SceneView;
use crate::shade::{shade_surface, Shaded, Viewer};
use crate::zbuffer::vertex::mat_mul;
use glam::Vec3;

/// Largest `max_depth` (bounces after the primary hit) the fixed stack supports.
pub const MAX_TRACE_DEPTH: u32 = 8;

/// Entries of the ray stack.
const RAY_STACK: usize = MAX_TRACE_DEPTH as usize + 1;

/// Everything `render.comp` binds.
#[derive(Clone, Copy, Debug)]
pub struct TraceInputs<'a> {
    /// The prepared scene (the z-buffer's).
    pub scene: SceneView<'a>,
    /// Ray-tracing constants.
    pub params: &'a TraceParams,
    /// BVH and triangles.
    pub accel: Accel<'a>,
    /// Ray-tracing materials (same index as the scene's materials).
    pub rt_materials: &'a [RtMaterial],
}

/// One traced pixel: the framebuffer channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracedPixel {
    /// Linear RGBA.
    pub color: [f32; 4],
    /// View depth of the primary hit, `+inf` on a miss.
    pub depth: f32,
    /// World normal of the primary hit, oriented towards the viewer; zero on a miss.
    pub normal: [f32; 3],
    /// Object index + 1 of the primary hit, 0 on a miss.
    pub id: u32,
    /// Triangle index + 1 of the primary hit, 0 on a miss.
    pub prim: u32,
}

fn xyz(v: [f32; 4]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// The primary ray of pixel `(x, y)`: near and far points of its centre unprojected.
#[must_use]
pub fn camera_ray(frame: &SceneParams, params: &TraceParams, x: u32, y: u32) -> Ray {
    let px = (x as f32 + 0.5) * (2.0 / frame.width as f32) - 1.0;
    let py = (y as f32 + 0.5) * (2.0 / frame.height as f32) - 1.0;
    let near = mat_mul(&params.inv_view_proj, [px, py, 0.0, 1.0]);
    let far = mat_mul(&params.inv_view_proj, [px, py, 1.0, 1.0]);
    let o = Vec3::new(near[0], near[1], near[2]) / near[3];
    let f = Vec3::new(far[0], far[1], far[2]) / far[3];
    Ray {
        origin: o.to_array(),
        t_min: 0.0,
        dir: (f - o).to_array(),
        t_max: 1.0,
    }
}

/// `p` moved off its surface along `n` (unit, pointing to the side the new ray leaves
/// towards): by `256 n` ULPs per component, or by `n / 65536` for components within 1/32 of
/// zero (Wächter and Binder 2019).
#[must_use]
pub fn offset_ray(p: Vec3, n: Vec3) -> Vec3 {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    let one = |p: f32, n: f32| {
        let of_i = (INT_SCALE * n) as i32;
        let p_i =
            f32::from_bits(
                (p.to_bits() as i32).wrapping_add(if p < 0.0 { -of_i } else { of_i }) as u32,
            );
        if p.abs() < ORIGIN {
            p + FLOAT_SCALE * n
        } else {
            p_i
        }
    };
    Vec3::new(one(p.x, n.x), one(p.y, n.y), one(p.z, n.z))
}

/// A ray from `p` (on a surface with unit geometric normal `face`) along `dir`, its origin
/// offset to the side `dir` leaves towards, for `t` in `(0, t_max]`.
#[must_use]
pub fn spawn_ray(p: Vec3, face: Vec3, dir: Vec3, t_max: f32) -> Ray {
    let side = if face.dot(dir) >= 0.0 { face } else { -face };
    Ray {
        origin: offset_ray(p, side).to_array(),
        t_min: 0.0,
        dir: dir.to_array(),
        t_max,
    }
}

/// The shadow ray from `p` towards `light` (course VIII.4.4.1, IX.7.2): to infinity against a
/// directional light's travel direction, or to a point or spot light's position (`t <= 1`).
#[must_use]
pub fn shadow_ray(p: Vec3, face: Vec3, light: &GpuLight) -> Ray {
    if light.kind == light_kind::DIRECTIONAL {
        return spawn_ray(p, face, -xyz(light.direction), f32::INFINITY);
    }
    let to_light = xyz(light.position) - p;
    let side = if face.dot(to_light) >= 0.0 {
        face
    } else {
        -face
    };
    let o = offset_ray(p, side);
    Ray {
        origin: o.to_array(),
        t_min: 0.0,
        dir: (xyz(light.position) - o).to_array(),
        t_max: 1.0,
    }
}

fn visible(inp: &TraceInputs<'_>, p: Vec3, face: Vec3, light: &GpuLight) -> bool {
    inp.params.shadows == 0 || !occluded(&inp.accel, &shadow_ray(p, face, light))
}

/// Shades `hit` of a ray with unit direction `d` ([`shade_surface`]): primary hits are seen
/// from the eye, as the z-buffer sees them, secondary hits from the ray; a light counts where
/// its shadow ray is clear.
fn shade_hit(inp: &TraceInputs<'_>, hit: &Hit, d: Vec3, primary: bool) -> Shaded {
    let viewer = if primary { Viewer::Eye } else { Viewer::Ray(d) };
    let b = [1.0 - hit.u - hit.v, hit.u, hit.v];
    shade_surface(&inp.scene, hit.tri, b, viewer, |light, p, face| {
        visible(inp, p, face, light)
    })
}

/// Exact unpolarised Fresnel reflectance and the refracted direction of unit `d` at unit normal
/// `n` facing it, for the index ratio `eta = n1 / n2`; `(1, None)` on total internal reflection.
#[must_use]
pub fn fresnel_refract(d: Vec3, n: Vec3, eta: f32) -> (f32, Option<Vec3>) {
    let cos_i = -d.dot(n);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return (1.0, None);
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let fr = 0.5 * (rs * rs + rp * rp);
    (fr, Some(d * eta + n * (eta * cos_i - cos_t)))
}

/// A pending ray of the depth-first stack.
#[derive(Clone, Copy, Debug, Default)]
struct Pending {
    ray: Ray,
    weight: Vec3,
    depth: u32,
}

/// Traces pixel `(x, y)`.
#[must_use]
pub fn trace_pixel(inp: &TraceInputs<'_>, x: u32, y: u32) -> TracedPixel {
    let f = inp.scene.params;
    let ray0 = camera_ray(f, inp.params, x, y);
    let hit0 = closest_hit(&inp.accel, &ray0, f.cull_backfaces != 0);
    let mut out = TracedPixel {
        color: f.background,
        depth: f32::INFINITY,
        normal: [0.0; 3],
        id: 0,
        prim: 0,
    };
    if hit0.tri == NO_HIT {
        return out;
    }
    let background = xyz(f.background);
    let mut stack = [Pending::default(); RAY_STACK];
    stack[0] = Pending {
        ray: ray0,
        weight: Vec3::ONE,
        depth: 0,
    };
    let mut sp = 1;
    let mut color = Vec3::ZERO;
    let mut primary = true;
    while sp > 0 {
        sp -= 1;
        let e = stack[sp];
        let d = Vec3::from_array(e.ray.dir).normalize_or_zero();
        let hit = if primary {
            hit0
        } else {
            closest_hit(&inp.accel, &e.ray, false)
        };
        if hit.tri == NO_HIT {
            color += e.weight * background;
            continue;
        }
        let s = shade_hit(inp, &hit, d, primary);
        if primary {
            let view_p = mat_mul(&f.view, [s.p.x, s.p.y, s.p.z, 1.0]);
            out.depth = -view_p[2];
            out.normal = s.normal.to_array();
            out.id = inp.scene.tris[hit.tri as usize].object + 1;
            out.prim = hit.tri + 1;
            primary = false;
        }
        let m = inp.rt_materials[inp.scene.tris[hit.tri as usize].material as usize];
        let (kr, kt) = (m.reflectivity, m.transparency);
        color += e.weight * (s.color * ((1.0 - kr) - kt));
        if e.depth >= inp.params.max_depth || (kr <= 0.0 && kt <= 0.0) {
            continue;
        }
        let n = if d.dot(s.normal) < 0.0 {
            s.normal
        } else if d.dot(s.face) < 0.0 {
            s.face
        } else {
            -s.face
        };
        let cos_i = -d.dot(n);
        let reflected = d + n * (2.0 * cos_i);
        let mut fr = 0.0;
        if kt > 0.0 {
            let eta = if d.dot(s.face) < 0.0 {
                1.0 / m.ior
            } else {
                m.ior
            };
            let (fresnel, refracted) = fresnel_refract(d, n, eta);
            fr = fresnel;
            if let Some(t) = refracted {
                let w = e.weight * (kt * (1.0 - fr));
                if w != Vec3::ZERO {
                    stack[sp] = Pending {
                        ray: spawn_ray(s.p, s.face, t, f32::INFINITY),
                        weight: w,
                        depth: e.depth + 1,
                    };
                    sp += 1;
                }
            }
        }
        let w = e.weight * (kr + kt * fr);
        if w != Vec3::ZERO {
            stack[sp] = Pending {
                ray: spawn_ray(s.p, s.face, reflected, f32::INFINITY),
                weight: w,
                depth: e.depth + 1,
            };
            sp += 1;
        }
    }
    out.color = [color.x, color.y, color.z, 1.0];
    out
}
