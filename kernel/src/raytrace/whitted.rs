//! Whitted-style ray tracing of one pixel, CPU twin of `shaders/raytrace/render.comp` (same
//! names, same operations in the same order, one pixel per invocation).
//!
//! # Primary rays (course VIII.4.4.1)
//! Every pixel's ray goes through its centre, NDC `((x + 0.5) 2/W - 1, (y + 0.5) 2/H - 1)`
//! (Vulkan: y down), and is built in f64 from the camera alone ([`primary_rays`]), so that it
//! does not depend on the near and far planes. With `M = (projection view)^-1`, the clip-space
//! point `(0, 0, 1, 0)` maps to `B = M (0, 0, 1, 0)`: the centre of projection (`B_w != 0`, a
//! perspective camera) or the common direction of the projectors (`B_w = 0`, parallel and
//! oblique projections). The pixel's points on the near plane are `A = M (px, py, 0, 1)`,
//! affine in `(px, py)`. A perspective ray starts at the eye `B / B_w` along
//! `sign(A_w B_w) (A_xyz B_w - B_xyz A_w)`, which is linear in `(px, py)`; a parallel ray
//! runs along `B_xyz` from its point `A / A_w` on the near plane (the window), which is affine
//! in `(px, py)` since `A_w` is constant (the traversal takes `t >= 0`). Both are
//! scaled by one factor (unit direction at NDC `(0, 0)`) and rewritten per pixel index, so the
//! shader evaluates `origin = o0 + x ox + y oy` and `dir = d0 + x dx + y dy` in f32. The ray
//! keeps the z-buffer's depth range by clipping `t` to the near and far planes: with the
//! world-space plane `P` (row 2 of `projection view` for clip `z >= 0`, row 3 minus row 2 for
//! `w - z >= 0`, scaled to a unit normal), `P(origin + t dir) = a + t b` is `>= 0` inside,
//! `t >= -a/b` where `b > 0` and `t <= -a/b` where `b < 0`; `a` and `b` are affine in the pixel
//! index too. Back faces are skipped when the scene culls them (primary rays only).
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
use crate::gpu_scene::layout::{light_kind, GpuLight};
use crate::gpu_scene::prepare::SceneView;
use crate::scene::Camera;
use crate::shade::{shade_surface, Shaded, Viewer};
use crate::zbuffer::vertex::mat_mul;
use glam::{DVec3, DVec4, Vec3};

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

/// The per-image coefficients of the primary rays (see the module docs), computed in f64 from
/// `camera` for a `width` x `height` image; `None` when the view-projection is singular or a
/// coefficient is not finite.
#[must_use]
pub fn primary_rays(camera: &Camera, width: u32, height: u32) -> Option<[[f32; 4]; 10]> {
    let view_proj = camera.projection * camera.view;
    let det = view_proj.determinant();
    let m = view_proj.inverse();
    if det == 0.0 || !det.is_finite() || !m.is_finite() {
        return None;
    }
    let b = m * DVec4::Z;
    let near_point = |px: f64, py: f64| m * DVec4::new(px, py, 0.0, 1.0);
    // Origin and (unscaled) direction at NDC (px, py), each affine in (px, py).
    let ray_at = |px: f64, py: f64| -> (DVec3, DVec3) {
        let a = near_point(px, py);
        if camera.parallel {
            (a.truncate() / a.w, b.truncate())
        } else {
            let sign = (a.w * b.w).signum();
            (
                b.truncate() / b.w,
                (a.truncate() * b.w - b.truncate() * a.w) * sign,
            )
        }
    };
    let (o_c, d_c) = ray_at(0.0, 0.0);
    let (o_x, d_x) = ray_at(1.0, 0.0);
    let (o_y, d_y) = ray_at(0.0, 1.0);
    let scale = 1.0 / d_c.length();
    // NDC steps per unit px and py.
    let (o_px, o_py) = (o_x - o_c, o_y - o_c);
    let (d_px, d_py) = ((d_x - d_c) * scale, (d_y - d_c) * scale);
    let d_c = d_c * scale;
    // px = (1/W - 1) + x (2/W): coefficients per pixel index.
    let (w, h) = (f64::from(width), f64::from(height));
    let at_pixel_0 =
        |c: DVec3, px: DVec3, py: DVec3| c + px * (1.0 / w - 1.0) + py * (1.0 / h - 1.0);
    let o0 = at_pixel_0(o_c, o_px, o_py);
    let (ox, oy) = (o_px * (2.0 / w), o_py * (2.0 / h));
    let d0 = at_pixel_0(d_c, d_px, d_py);
    let (dx, dy) = (d_px * (2.0 / w), d_py * (2.0 / h));
    let unit_plane = |p: DVec4| p / p.truncate().length();
    let near = unit_plane(view_proj.row(2));
    let far = unit_plane(view_proj.row(3) - view_proj.row(2));
    let plane_a = |p: DVec4| {
        [
            p.truncate().dot(o0) + p.w,
            p.truncate().dot(ox),
            p.truncate().dot(oy),
            0.0,
        ]
    };
    let plane_b = |p: DVec4| {
        [
            p.truncate().dot(d0),
            p.truncate().dot(dx),
            p.truncate().dot(dy),
            0.0,
        ]
    };
    let v3 = |v: DVec3| [v.x, v.y, v.z, 0.0];
    let out = [
        v3(o0),
        v3(ox),
        v3(oy),
        v3(d0),
        v3(dx),
        v3(dy),
        plane_a(near),
        plane_b(near),
        plane_a(far),
        plane_b(far),
    ]
    .map(|c: [f64; 4]| c.map(|v| v as f32));
    out.iter().flatten().all(|v| v.is_finite()).then_some(out)
}

/// `c0 + x cx + y cy` per component, left to right.
fn affine3(c0: [f32; 4], cx: [f32; 4], cy: [f32; 4], x: f32, y: f32) -> Vec3 {
    (xyz(c0) + xyz(cx) * x) + xyz(cy) * y
}

/// Narrows `(t_min, t_max]` to the side of a clip plane where `a + t b >= 0`, with
/// `a = pa[0] + x pa[1] + y pa[2]` and `b` likewise from `pb`; empty when `b = 0` and `a < 0`.
fn clip_to_plane(pa: [f32; 4], pb: [f32; 4], x: f32, y: f32, t: &mut (f32, f32)) {
    let a = (pa[0] + x * pa[1]) + y * pa[2];
    let b = (pb[0] + x * pb[1]) + y * pb[2];
    if b > 0.0 {
        t.0 = t.0.max(-a / b);
    } else if b < 0.0 {
        t.1 = t.1.min(-a / b);
    } else if a < 0.0 {
        *t = (f32::MAX, -f32::MAX);
    }
}

/// The primary ray of pixel `(x, y)`: through the pixel centre, `t` clipped to the near and
/// far planes (see the module docs).
#[must_use]
pub fn camera_ray(params: &TraceParams, x: u32, y: u32) -> Ray {
    let (fx, fy) = (x as f32, y as f32);
    let o = affine3(
        params.ray_origin,
        params.origin_dx,
        params.origin_dy,
        fx,
        fy,
    );
    let d = affine3(params.ray_dir, params.dir_dx, params.dir_dy, fx, fy);
    let mut t = (-f32::MAX, f32::INFINITY);
    clip_to_plane(params.near_a, params.near_b, fx, fy, &mut t);
    clip_to_plane(params.far_a, params.far_b, fx, fy, &mut t);
    Ray {
        origin: o.to_array(),
        t_min: t.0,
        dir: d.to_array(),
        t_max: t.1,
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
    let ray0 = camera_ray(inp.params, x, y);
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
