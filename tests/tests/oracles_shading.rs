//! Whole renders against answers known without the renderer (issue 19, item 3), on both
//! renderers (z-buffer and ray tracer), CPU and GPU:
//! - a plane under a point, a directional and a spot light, seen by a parallel camera, shows
//!   at every pixel the course's model evaluated in f64 at the plane point the pixel sees:
//!   `base (Ka Ia + sum att Ip Kd cos theta) + sum att Ip Ks cos(alpha)^n`, alpha the angle
//!   between V and the mirror image of L (Phong; Blinn's `N.H` fails it);
//! - a textured plane lit by ambient light only shows the texture's bilinear function at the
//!   texture coordinate each pixel sees;
//! - doubling every light's intensity doubles each pixel's non-ambient part (the render with
//!   no lights is the ambient part), shadows, mirrors and glass included;
//! - rotating objects, lights and camera together leaves the image unchanged up to the
//!   rounding of the rotated coordinates.

use glam::{DMat4, DVec3, DVec4, Vec2, Vec3};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::mesh::{sphere, unit_cube, Mesh};
use imsynth_kernel::projection as proj;
use imsynth_kernel::raytrace::{self, TraceOptions};
use imsynth_kernel::reference_frame::look_at;
use imsynth_kernel::scene::{Camera, Object, Scene};
use imsynth_kernel::scene::{Light, Material, ShadingMode, Texture};
use imsynth_kernel::zbuffer;
use imsynth_tests::{
    assert_framebuffer_finite, assert_no_validation_messages, gpu_context, max_abs_diff,
    perspective_camera, triangle_soup,
};
use imsynth_vk::raytrace::RayTracer;
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::Context;

/// Every renderer's image of `scene`: (name, framebuffer) for the z-buffer and the ray tracer
/// (default options), CPU and GPU.
fn renders(ctx: &Context, scene: &Scene) -> Vec<(&'static str, Framebuffer)> {
    let options = TraceOptions::default();
    let out = vec![
        (
            "z-buffer CPU",
            zbuffer::render(scene).expect("CPU z-buffer"),
        ),
        (
            "z-buffer GPU",
            ZBuffer::new(ctx)
                .expect("pipelines")
                .render(scene)
                .expect("GPU z-buffer")
                .framebuffer,
        ),
        (
            "ray tracer CPU",
            raytrace::render(scene, &options).expect("CPU ray tracer"),
        ),
        (
            "ray tracer GPU",
            RayTracer::new(ctx)
                .expect("pipelines")
                .render(scene, &options)
                .expect("GPU ray tracer")
                .framebuffer,
        ),
    ];
    for (name, fb) in &out {
        assert_framebuffer_finite(name, fb);
    }
    out
}

/// A square in the plane y = 0 (normal +y), `half` wide, uv from (0, 0) at (-half, -half) to
/// (1, 1) at (half, half) in (x, z).
fn plane(half: f32) -> Mesh {
    let (a, b, c, d) = (
        Vec3::new(-half, 0.0, -half),
        Vec3::new(half, 0.0, -half),
        Vec3::new(half, 0.0, half),
        Vec3::new(-half, 0.0, half),
    );
    let mut m = triangle_soup(&[[a, b, c], [a, c, d]]);
    let uv = |p: Vec3| Vec2::new((p.x + half) / (2.0 * half), (p.z + half) / (2.0 * half));
    m.uvs = [a, b, c, a, c, d].map(uv).to_vec();
    m
}

fn object(name: &str, mesh: Mesh, transform: DMat4, shading: ShadingMode) -> Object {
    Object {
        name: name.into(),
        mesh,
        transform,
        shading,
    }
}

/// A parallel camera looking at `target` from direction `towards_viewer`, showing a square
/// window of half-side `half`.
fn parallel_camera(target: DVec3, towards_viewer: DVec3, half: f64) -> Camera {
    let eye = target + towards_viewer.normalize() * 10.0;
    let up = if towards_viewer.normalize().y.abs() > 0.99 {
        DVec3::NEG_Z
    } else {
        DVec3::Y
    };
    Camera {
        view: look_at(eye, target, up).expect("view").matrix(),
        projection: proj::orthographic(-half, half, -half, half, 0.1, 30.0).expect("p"),
        parallel: true,
    }
}

/// The point of the plane y = 0 that the centre of pixel `i` sees, computed in f64 from the
/// camera alone.
fn plane_point(scene: &Scene, i: usize) -> DVec3 {
    let (w, h) = (scene.width as usize, scene.height as usize);
    let ndc = DVec3::new(
        ((i % w) as f64 + 0.5) * 2.0 / w as f64 - 1.0,
        ((i / w) as f64 + 0.5) * 2.0 / h as f64 - 1.0,
        0.0,
    );
    let inv = (scene.camera.projection * scene.camera.view).inverse();
    let at = |z: f64| {
        let p = inv * DVec4::new(ndc.x, ndc.y, z, 1.0);
        p.truncate() / p.w
    };
    let (near, far) = (at(0.0), at(1.0));
    near + (far - near) * (-near.y / (far.y - near.y))
}

/// A light of the closed-form test, in f64.
#[derive(Clone, Copy)]
enum Lamp {
    Directional {
        travel: DVec3,
        ip: DVec3,
    },
    Point {
        position: DVec3,
        ip: DVec3,
        att: [f64; 3],
    },
    Spot {
        position: DVec3,
        axis: DVec3,
        ip: DVec3,
        att: [f64; 3],
        cutoff: f64,
        exponent: f64,
    },
}

impl Lamp {
    fn light(self) -> Light {
        let f = |v: DVec3| v.as_vec3();
        let a = |a: [f64; 3]| a.map(|v| v as f32);
        match self {
            Lamp::Directional { travel, ip } => Light::Directional {
                direction: f(travel),
                color: f(ip),
            },
            Lamp::Point { position, ip, att } => Light::Point {
                position: f(position),
                color: f(ip),
                attenuation: a(att),
            },
            Lamp::Spot {
                position,
                axis,
                ip,
                att,
                cutoff,
                exponent,
            } => Light::Spot {
                position: f(position),
                direction: f(axis),
                color: f(ip),
                attenuation: a(att),
                cutoff: cutoff as f32,
                exponent: exponent as f32,
            },
        }
    }

    /// `(att Ip, L)` at `p`, or `None` where the light does not reach `p`; `Err` within
    /// `1e-4` of a spot's cone edge (where f32 may fall either side).
    fn at(self, p: DVec3) -> Result<Option<(DVec3, DVec3)>, ()> {
        let distance_att = |pos: DVec3, att: [f64; 3]| {
            let d = (pos - p).length();
            (1.0 / (att[0] + att[1] * d + att[2] * d * d)).min(1.0)
        };
        Ok(match self {
            Lamp::Directional { travel, ip } => Some((ip, -travel.normalize())),
            Lamp::Point { position, ip, att } => {
                Some((ip * distance_att(position, att), (position - p).normalize()))
            }
            Lamp::Spot {
                position,
                axis,
                ip,
                att,
                cutoff,
                exponent,
            } => {
                let l = (position - p).normalize();
                let cos_a = (-l).dot(axis.normalize());
                if (cos_a - cutoff.cos()).abs() < 1e-4 {
                    return Err(());
                }
                (cos_a >= cutoff.cos())
                    .then(|| (ip * distance_att(position, att) * cos_a.powf(exponent), l))
            }
        })
    }
}

#[test]
fn a_lit_plane_shows_the_course_model_evaluated_in_closed_form() {
    let lamps = [
        Lamp::Point {
            position: DVec3::new(0.0, 2.0, 0.0),
            ip: DVec3::new(0.7, 0.7, 0.6),
            att: [1.0, 0.1, 0.02],
        },
        Lamp::Directional {
            travel: DVec3::new(0.3, -1.0, 0.2),
            ip: DVec3::new(0.3, 0.2, 0.1),
        },
        Lamp::Spot {
            position: DVec3::new(1.5, 3.0, -1.0),
            axis: DVec3::new(0.2, -1.0, 0.3),
            ip: DVec3::new(0.2, 0.3, 0.5),
            att: [1.0, 0.0, 0.01],
            cutoff: 25_f64.to_radians(),
            exponent: 3.0,
        },
    ];
    let (color, ka, kd, ks, shininess) = (DVec3::new(0.8, 0.6, 0.4), 0.2, 0.6, 0.5, 16.0);
    let ia = DVec3::new(0.1, 0.2, 0.3);
    // The viewer's direction is the mirror image of the point light's direction at (2, 0, 0),
    // so the highlight sits in the middle of the image.
    let v = DVec3::new(1.0, 1.0, 0.0).normalize();
    let mut scene = Scene {
        width: 64,
        height: 64,
        background: [0.0, 0.0, 0.0, 1.0],
        camera: parallel_camera(DVec3::new(2.0, 0.0, 0.0), v, 3.0),
        ambient: ia.as_vec3(),
        lights: lamps.iter().map(|l| l.light()).collect(),
        materials: vec![Material {
            color: color.as_vec3(),
            ka: ka as f32,
            kd: kd as f32,
            ks: ks as f32,
            shininess: shininess as f32,
            ..Material::default()
        }],
        textures: Vec::new(),
        objects: vec![object(
            "plane",
            plane(8.0),
            DMat4::IDENTITY,
            ShadingMode::Phong,
        )],
        cull_backfaces: false,
    };
    let n = DVec3::Y;
    // The colour and its specular part.
    let expected = |p: DVec3| -> Option<(DVec3, DVec3)> {
        let (mut diffuse, mut specular) = (ia * ka, DVec3::ZERO);
        for lamp in lamps {
            let Some((ip, l)) = lamp.at(p).ok()? else {
                continue;
            };
            let cos_theta = n.dot(l);
            if cos_theta <= 0.0 {
                continue;
            }
            // The mirror image of L about the normal +y.
            let r = DVec3::new(-l.x, l.y, -l.z);
            diffuse += ip * kd * cos_theta;
            specular += ip * ks * r.dot(v).max(0.0).powf(shininess);
        }
        Some((color * diffuse + specular, specular))
    };
    let ctx = gpu_context();
    let mut wrong = Vec::new();
    for mode in [ShadingMode::Phong, ShadingMode::Gouraud] {
        // Gouraud interpolates vertex colours: only Phong shading is the closed form at every
        // pixel; Gouraud must differ from it where the highlight is (a check that the test
        // sees the highlight at all).
        scene.objects[0].shading = mode;
        for (name, fb) in renders(&ctx, &scene) {
            let (mut worst, mut checked, mut highlight) = (0.0_f32, 0, 0);
            for i in 0..fb.len() {
                assert_eq!(fb.id[i], 1, "{name}: pixel {i} shows the plane");
                let p = plane_point(&scene, i);
                let Some((want, specular)) = expected(p) else {
                    continue;
                };
                let d = max_abs_diff(fb.color[i][..3].to_vec(), want.as_vec3().to_array())
                    .unwrap_or_else(|e| panic!("{name}: pixel {i}: {e}"));
                worst = worst.max(d);
                checked += 1;
                if specular.x > 0.1 {
                    highlight += 1;
                }
            }
            eprintln!("{name} {mode:?}: {checked} pixels, largest difference {worst:e}");
            assert!(checked > 4000 && highlight > 20, "{checked} {highlight}");
            if mode == ShadingMode::Phong && worst > 1e-5 {
                wrong.push(format!("{name}: differs from the closed form by {worst}"));
            }
            if mode == ShadingMode::Gouraud && worst <= 1e-2 {
                wrong.push(format!("{name}: Gouraud equals Phong ({worst})"));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_textured_plane_shows_the_bilinear_texture_function() {
    // Texel (i, j) of an 8 x 8 texture holds g(i, j) = (i, j, i j) / 64: bilinear, so the
    // lookup at x = u w - 0.5, y = v h - 0.5 between texel centres must return g(x, y). Ambient
    // light only (Ka = Ia = 1), so the colour is the texel.
    let g = |x: f64, y: f64| DVec3::new(x, y, x * y) / 64.0;
    let texels = (0..64)
        .map(|k| {
            let v = g(f64::from(k % 8), f64::from(k / 8)).as_vec3();
            [v.x, v.y, v.z, 1.0]
        })
        .collect();
    let half = 4.0_f32;
    let scene = Scene {
        width: 64,
        height: 48,
        background: [0.0, 0.0, 0.0, 1.0],
        camera: parallel_camera(DVec3::ZERO, DVec3::new(0.3, 1.0, 0.5), 3.0),
        ambient: Vec3::ONE,
        lights: Vec::new(),
        materials: vec![Material {
            ka: 1.0,
            kd: 0.0,
            ks: 0.0,
            texture: Some(0),
            ..Material::default()
        }],
        textures: vec![Texture {
            width: 8,
            height: 8,
            texels,
        }],
        objects: vec![object(
            "plane",
            plane(half),
            DMat4::IDENTITY,
            ShadingMode::Phong,
        )],
        cull_backfaces: false,
    };
    let ctx = gpu_context();
    for (name, fb) in renders(&ctx, &scene) {
        let (mut worst, mut checked) = (0.0_f32, 0);
        for i in 0..fb.len() {
            let p = plane_point(&scene, i);
            let (u, v) = (
                (p.x + f64::from(half)) / f64::from(2.0 * half),
                (p.z + f64::from(half)) / f64::from(2.0 * half),
            );
            let (x, y) = (u * 8.0 - 0.5, v * 8.0 - 0.5);
            // Between texel centres only (the wrap at the border blends the last and first).
            if !(0.01..=6.99).contains(&x) || !(0.01..=6.99).contains(&y) {
                continue;
            }
            assert_eq!(fb.id[i], 1, "{name}: pixel {i} shows the plane");
            let d = max_abs_diff(fb.color[i][..3].to_vec(), g(x, y).as_vec3().to_array())
                .unwrap_or_else(|e| panic!("{name}: pixel {i}: {e}"));
            worst = worst.max(d);
            checked += 1;
        }
        eprintln!("{name}: {checked} pixels, largest difference {worst:e}");
        assert!(checked > 1500, "{name}: {checked}");
        assert!(worst <= 1e-5, "{name}: differs from g(x, y) by {worst}");
    }
    assert_no_validation_messages(&ctx);
}

/// Two spheres (Phong, Gouraud), a flat cube, a mirror sphere and a glass sphere over a floor,
/// lit by a directional, a point and a spot light (shadows everywhere).
fn lit_scene() -> Scene {
    let ball = |c: DVec3, r: f64, material: u32| {
        let mut m = sphere(c, r, 16, 24).expect("sphere");
        m.materials.iter_mut().for_each(|k| *k = material);
        m
    };
    let mut floor = plane(6.0);
    floor.materials = vec![1; 2];
    Scene {
        width: 80,
        height: 60,
        background: [0.1, 0.1, 0.15, 1.0],
        camera: perspective_camera(
            DVec3::new(1.5, 3.0, 6.0),
            DVec3::new(0.0, 0.6, 0.0),
            50.0,
            80,
            60,
            0.1,
            100.0,
        ),
        ambient: Vec3::splat(0.2),
        lights: vec![
            Light::Directional {
                direction: Vec3::new(-0.4, -1.0, -0.3),
                color: Vec3::splat(0.5),
            },
            Light::Point {
                position: Vec3::new(2.0, 4.0, 3.0),
                color: Vec3::new(0.4, 0.35, 0.3),
                attenuation: [1.0, 0.02, 0.005],
            },
            Light::Spot {
                position: Vec3::new(-1.0, 3.5, 1.0),
                direction: Vec3::new(0.2, -1.0, -0.2),
                color: Vec3::new(0.3, 0.3, 0.4),
                attenuation: [1.0, 0.0, 0.0],
                cutoff: 0.5,
                exponent: 4.0,
            },
        ],
        materials: vec![
            Material::default(),
            Material {
                color: Vec3::new(0.5, 0.7, 0.4),
                ..Material::default()
            },
            Material {
                reflectivity: 0.7,
                ..Material::default()
            },
            Material {
                transparency: 0.8,
                reflectivity: 0.1,
                ior: 1.5,
                ..Material::default()
            },
        ],
        textures: Vec::new(),
        objects: vec![
            object("floor", floor, DMat4::IDENTITY, ShadingMode::Phong),
            object(
                "phong",
                ball(DVec3::new(-0.9, 1.0, 0.0), 0.7, 0),
                DMat4::IDENTITY,
                ShadingMode::Phong,
            ),
            object(
                "gouraud",
                ball(DVec3::new(1.0, 0.8, 0.5), 0.5, 0),
                DMat4::IDENTITY,
                ShadingMode::Gouraud,
            ),
            object(
                "cube",
                unit_cube(),
                DMat4::from_translation(DVec3::new(0.3, 0.7, -1.6)) * DMat4::from_rotation_y(0.6),
                ShadingMode::Flat,
            ),
            object(
                "mirror",
                ball(DVec3::new(-1.8, 0.6, -1.2), 0.6, 2),
                DMat4::IDENTITY,
                ShadingMode::Phong,
            ),
            object(
                "glass",
                ball(DVec3::new(1.6, 0.5, 1.6), 0.45, 3),
                DMat4::IDENTITY,
                ShadingMode::Phong,
            ),
        ],
        cull_backfaces: false,
    }
}

fn scaled_lights(lights: &[Light], k: f32) -> Vec<Light> {
    lights
        .iter()
        .map(|l| match l.clone() {
            Light::Directional { direction, color } => Light::Directional {
                direction,
                color: color * k,
            },
            Light::Point {
                position,
                color,
                attenuation,
            } => Light::Point {
                position,
                color: color * k,
                attenuation,
            },
            Light::Spot {
                color,
                position,
                direction,
                attenuation,
                cutoff,
                exponent,
            } => Light::Spot {
                position,
                direction,
                color: color * k,
                attenuation,
                cutoff,
                exponent,
            },
        })
        .collect()
}

#[test]
fn doubling_every_light_doubles_the_non_ambient_part() {
    let one = lit_scene();
    let mut two = one.clone();
    two.lights = scaled_lights(&one.lights, 2.0);
    let mut none = one.clone();
    none.lights.clear();
    let ctx = gpu_context();
    let [a, b, c] = [&one, &two, &none].map(|s| renders(&ctx, s));
    for ((name, a), ((_, b), (_, c))) in a.iter().zip(b.iter().zip(&c)) {
        assert_eq!(
            (&a.prim, &a.prim),
            (&b.prim, &c.prim),
            "{name}: same geometry"
        );
        let (mut worst, mut lit) = (0.0_f32, 0);
        for i in 0..a.len() {
            let direct: Vec<f32> = (0..3).map(|k| a.color[i][k] - c.color[i][k]).collect();
            let doubled: Vec<f32> = (0..3).map(|k| b.color[i][k] - c.color[i][k]).collect();
            let twice: Vec<f32> = direct.iter().map(|d| 2.0 * d).collect();
            let d =
                max_abs_diff(doubled, twice).unwrap_or_else(|e| panic!("{name}: pixel {i}: {e}"));
            worst = worst.max(d);
            if direct.iter().any(|&d| d > 0.05) {
                lit += 1;
            }
        }
        eprintln!("{name}: {lit} lit pixels, largest deviation {worst:e}");
        assert!(
            lit > a.len() / 3,
            "{name}: the lights matter on {lit} pixels"
        );
        assert!(
            worst <= 1e-5,
            "{name}: doubling the lights is off by {worst}"
        );
    }
    assert_no_validation_messages(&ctx);
}

fn rotated(scene: &Scene, q: DMat4) -> Scene {
    let mut s = scene.clone();
    let qf = |v: Vec3| q.transform_vector3(v.as_dvec3()).as_vec3();
    let qp = |v: Vec3| q.transform_point3(v.as_dvec3()).as_vec3();
    for o in &mut s.objects {
        o.transform = q * o.transform;
    }
    for l in &mut s.lights {
        match l {
            Light::Directional { direction, .. } => *direction = qf(*direction),
            Light::Point { position, .. } => *position = qp(*position),
            Light::Spot {
                position,
                direction,
                ..
            } => {
                *position = qp(*position);
                *direction = qf(*direction);
            }
        }
    }
    s.camera.view = scene.camera.view * q.inverse();
    s
}

#[test]
fn rotating_objects_lights_and_camera_together_leaves_the_image_unchanged() {
    let scene = lit_scene();
    let q = DMat4::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    let ctx = gpu_context();
    let a = renders(&ctx, &scene);
    let b = renders(&ctx, &rotated(&scene, q));
    for ((name, a), (_, b)) in a.iter().zip(&b) {
        let n = a.len();
        let (w, h) = (a.width as usize, a.height as usize);
        // Rotated vertices round differently, so pixels next to an edge may see the
        // neighbouring triangle; compare away from changes of triangle.
        let interior = |fb: &Framebuffer, i: usize| {
            let (x, y) = (i % w, i / w);
            (y.saturating_sub(1)..(y + 2).min(h)).all(|yy| {
                (x.saturating_sub(1)..(x + 2).min(w)).all(|xx| fb.id[yy * w + xx] == fb.id[i])
            })
        };
        let id_diff = (0..n).filter(|&i| a.id[i] != b.id[i]).count();
        let (mut compared, mut off) = (0, 0);
        let mut worst = 0.0_f32;
        for i in (0..n).filter(|&i| interior(a, i) && interior(b, i) && a.id[i] == b.id[i]) {
            let d = max_abs_diff(a.color[i], b.color[i])
                .unwrap_or_else(|e| panic!("{name}: pixel {i}: {e}"));
            compared += 1;
            worst = worst.max(d);
            if d > 1e-3 {
                off += 1;
            }
        }
        eprintln!(
            "{name}: ids differ on {id_diff} of {n} pixels; {off} of {compared} compared \
             colours differ by more than 1e-3, largest {worst:e}"
        );
        assert!(id_diff * 200 <= n, "{name}: ids differ on {id_diff} pixels");
        assert!(
            compared * 10 >= n * 7,
            "{name}: only {compared} pixels compared"
        );
        // Shadow and cone edges and the mirror's and glass's secondary rays may flip on a
        // few pixels.
        assert!(off * 200 <= compared, "{name}: {off} colours differ");
    }
    assert_no_validation_messages(&ctx);
}
