//! The compute ray tracer (issue 6, DESIGN §4) on lavapipe, validation clean: GPU equals the
//! CPU reference, primary visibility agrees with the z-buffer, no ray leaks through a closed
//! mesh, shadows, mirrors and refraction match their analytic or mirrored counterparts, and
//! renders are deterministic.
//!
//! Tolerances: GPU and CPU hit the same triangle on every pixel and query, except where the ray
//! passes within [`EDGE_WEIGHT`] (a barycentric weight) of an edge; colours agree within
//! [`RT_COLOR_TOLERANCE`] on pixels whose whole ray tree hits the same triangles (float rounding
//! of `pow`, `sqrt` and division), and at most [`RT_COLOR_OUTLIERS`] of a scene's pixels may
//! exceed it (secondary rays that graze an edge). Primary visibility equals the z-buffer's on at
//! least 99.5% of pixels, and every disagreement lies within [`EDGE_PIXELS`] of a projected
//! triangle edge (the z-buffer snaps vertices to 1/256 pixel).

use glam::{DMat4, DVec3, DVec4, Vec2, Vec3};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::mesh::{sphere, subdivided_cube, torus, unit_cube, Mesh};
use imsynth_kernel::projection::{self as proj, ViewBox};
use imsynth_kernel::raytrace::whitted::camera_ray;
use imsynth_kernel::raytrace::{
    self, closest_hit, occluded, Hit, Ray, TraceOptions, TraceScene, NO_HIT,
};
use imsynth_kernel::reference_frame::look_at;
use imsynth_kernel::scene::{Camera, Object, Scene};
use imsynth_kernel::scene::{Light, Material, ShadingMode, Texture};
use imsynth_tests::{
    assert_framebuffer_finite, assert_no_validation_messages, gpu_context, gpu_context_with,
    max_abs_diff, perspective_camera, triangle_soup,
};
use imsynth_vk::raytrace::RayTracer;
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::Validation;
use proptest::prelude::*;

/// Largest colour difference between GPU and CPU on a pixel whose rays hit the same triangles.
const RT_COLOR_TOLERANCE: f32 = 2e-5;
/// Largest fraction of pixels allowed over [`RT_COLOR_TOLERANCE`].
const RT_COLOR_OUTLIERS: f64 = 0.001;
/// A hit closer than this barycentric weight to an edge may pick the neighbouring triangle.
const EDGE_WEIGHT: f32 = 1e-4;
/// A z-buffer disagreement must lie this close (pixels) to a projected triangle edge.
const EDGE_PIXELS: f64 = 0.05;

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

fn object(name: &str, mesh: Mesh, transform: DMat4, shading: ShadingMode) -> Object {
    Object {
        name: name.into(),
        mesh,
        transform,
        shading,
    }
}

/// A square in the plane y = 0 (normal +y), `half` wide, material `material`.
fn floor(half: f32, material: u32) -> Mesh {
    let (a, b, c, d) = (
        v(-half, 0.0, half),
        v(half, 0.0, half),
        v(half, 0.0, -half),
        v(-half, 0.0, -half),
    );
    let mut m = triangle_soup(&[[a, b, c], [a, c, d]]);
    m.materials = vec![material; 2];
    m
}

fn ball(c: DVec3, r: f64) -> Mesh {
    sphere(c, r, 24, 32).expect("sphere")
}

fn with_material(mut m: Mesh, material: u32) -> Mesh {
    m.materials.iter_mut().for_each(|k| *k = material);
    m
}

/// A scene with the default materials and two lights (directional and point).
fn scene(
    camera: Camera,
    width: u32,
    height: u32,
    objects: Vec<Object>,
    materials: Vec<Material>,
) -> Scene {
    Scene {
        width,
        height,
        background: [0.1, 0.1, 0.15, 1.0],
        camera,
        ambient: Vec3::splat(0.2),
        lights: vec![
            Light::Directional {
                direction: v(-0.4, -1.0, -0.3),
                color: Vec3::splat(0.8),
            },
            Light::Point {
                position: v(2.0, 4.0, 3.0),
                color: v(0.6, 0.5, 0.4),
                attenuation: [1.0, 0.02, 0.005],
            },
        ],
        materials,
        textures: Vec::new(),
        objects,
        cull_backfaces: false,
    }
}

fn look(eye: DVec3, target: DVec3, width: u32, height: u32) -> Camera {
    perspective_camera(eye, target, 50.0, width, height, 0.1, 100.0)
}

/// Two spheres (Phong, Gouraud) and a flat cube floating above a floor, lit by a directional,
/// a point and a spot light.
fn spheres_on_floor() -> Scene {
    let mut s = scene(
        look(DVec3::new(1.5, 3.0, 6.0), DVec3::new(0.0, 0.6, 0.0), 96, 72),
        96,
        72,
        vec![
            object("floor", floor(6.0, 1), DMat4::IDENTITY, ShadingMode::Phong),
            object(
                "phong",
                ball(DVec3::new(-0.9, 1.0, 0.0), 0.7),
                DMat4::IDENTITY,
                ShadingMode::Phong,
            ),
            object(
                "gouraud",
                ball(DVec3::new(1.0, 0.8, 0.5), 0.5),
                DMat4::IDENTITY,
                ShadingMode::Gouraud,
            ),
            object(
                "cube",
                unit_cube(),
                DMat4::from_translation(DVec3::new(0.3, 0.7, -1.6)) * DMat4::from_rotation_y(0.6),
                ShadingMode::Flat,
            ),
        ],
        vec![
            Material::default(),
            Material {
                color: v(0.5, 0.7, 0.4),
                ..Material::default()
            },
        ],
    );
    s.lights.push(Light::Spot {
        position: v(-1.0, 3.5, 1.0),
        direction: v(0.2, -1.0, -0.2),
        color: v(0.5, 0.5, 0.7),
        attenuation: [1.0, 0.0, 0.0],
        cutoff: 0.5,
        exponent: 4.0,
    });
    s
}

/// A mirror sphere and a glass sphere over a textured floor.
fn mirror_and_glass() -> Scene {
    let mut s = spheres_on_floor();
    s.materials.push(Material {
        reflectivity: 0.8,
        ..Material::default()
    });
    s.materials.push(Material {
        transparency: 0.9,
        reflectivity: 0.05,
        ior: 1.5,
        ..Material::default()
    });
    s.objects[1].mesh = with_material(s.objects[1].mesh.clone(), 2);
    s.objects[2].mesh = with_material(s.objects[2].mesh.clone(), 3);
    s.textures.push(Texture {
        width: 4,
        height: 4,
        texels: (0..16)
            .map(|i| {
                if (i + i / 4) % 2 == 0 {
                    [0.9, 0.9, 0.9, 1.0]
                } else {
                    [0.2, 0.3, 0.6, 1.0]
                }
            })
            .collect(),
    });
    s.materials[1].texture = Some(0);
    s.objects[0].mesh.uvs = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(3.0, 0.0),
        Vec2::new(3.0, 3.0),
        Vec2::new(0.0, 0.0),
        Vec2::new(3.0, 3.0),
        Vec2::new(0.0, 3.0),
    ];
    s
}

/// A torus and a cube seen through parallel projections (orthographic, isometric, cabinet).
fn parallel_scenes() -> Vec<Scene> {
    let objects = || {
        vec![
            object(
                "torus",
                torus(DVec3::ZERO, 0.6, 1.4, 32, 16).expect("torus"),
                DMat4::from_rotation_x(0.7),
                ShadingMode::Phong,
            ),
            object(
                "cube",
                subdivided_cube(DVec3::new(1.6, -0.6, 0.5), 0.8, 3, 3, 3).expect("cube"),
                DMat4::IDENTITY,
                ShadingMode::Flat,
            ),
        ]
    };
    let view = look_at(DVec3::new(0.0, 0.0, 6.0), DVec3::ZERO, DVec3::Y)
        .expect("view")
        .matrix();
    let cube = ViewBox::cube(3.0);
    let cams = [
        Camera {
            view,
            projection: proj::orthographic(-2.5, 2.5, -1.9, 1.9, 0.1, 20.0).expect("p"),
            parallel: true,
        },
        Camera {
            view: DMat4::from_translation(DVec3::new(0.0, 0.0, -0.0)),
            projection: proj::isometric(cube).expect("p"),
            parallel: true,
        },
        Camera {
            view: DMat4::IDENTITY,
            projection: proj::cabinet(0.5, cube).expect("p"),
            parallel: true,
        },
    ];
    cams.into_iter()
        .map(|c| scene(c, 80, 60, objects(), vec![Material::default()]))
        .collect()
}

/// Every scene the comparisons run on.
fn test_scenes() -> Vec<(&'static str, Scene)> {
    let mut v = vec![
        ("spheres_on_floor", spheres_on_floor()),
        ("mirror_and_glass", mirror_and_glass()),
    ];
    v.extend(
        ["orthographic", "isometric", "cabinet"]
            .into_iter()
            .zip(parallel_scenes()),
    );
    let mut culled = spheres_on_floor();
    culled.cull_backfaces = true;
    v.push(("culled", culled));
    v
}

/// The smallest barycentric weight of the CPU's primary hit at pixel `i`.
fn primary_edge_weight(ts: &TraceScene, i: usize) -> f32 {
    let f = &ts.prepared.params;
    let (x, y) = (i as u32 % f.width, i as u32 / f.width);
    let h = closest_hit(
        &ts.accel(),
        &camera_ray(&ts.params, x, y),
        f.cull_backfaces != 0,
    );
    if h.tri == NO_HIT {
        return 1.0;
    }
    (1.0 - h.u - h.v).min(h.u).min(h.v)
}

/// GPU and CPU renders agree (see the module's tolerances); returns the GPU framebuffer.
fn assert_gpu_equals_cpu(
    name: &str,
    tracer: &RayTracer<'_>,
    scene: &Scene,
    options: &TraceOptions,
) -> Framebuffer {
    let ts = raytrace::prepare(scene, options).expect("prepare");
    let gpu = tracer.render_prepared(&ts).expect("GPU render").framebuffer;
    let cpu = ts.render();
    assert_framebuffer_finite(&format!("{name} GPU"), &gpu);
    assert_framebuffer_finite(&format!("{name} CPU"), &cpu);
    let n = cpu.len();
    let mut outliers = 0;
    let (mut max_diff, mut prim_diff) = (0.0_f32, 0);
    for i in 0..n {
        if gpu.prim[i] != cpu.prim[i] {
            let w = primary_edge_weight(&ts, i);
            assert!(
                w < EDGE_WEIGHT,
                "{name}: pixel {i} prim gpu {} cpu {} away from an edge (weight {w})",
                gpu.prim[i],
                cpu.prim[i]
            );
            prim_diff += 1;
            continue;
        }
        assert_eq!(gpu.id[i], cpu.id[i], "{name}: pixel {i} id");
        let diff = max_abs_diff(gpu.color[i], cpu.color[i])
            .unwrap_or_else(|e| panic!("{name}: pixel {i} colour: {e}"));
        let ddepth = (gpu.depth[i] - cpu.depth[i]).abs();
        assert!(
            gpu.depth[i] == cpu.depth[i] || ddepth <= 1e-5 * cpu.depth[i].abs().max(1.0),
            "{name}: pixel {i} depth"
        );
        max_diff = max_diff.max(diff);
        if diff > RT_COLOR_TOLERANCE {
            outliers += 1;
        }
    }
    let fraction = outliers as f64 / n as f64;
    eprintln!("{name}: {prim_diff} primary hits and {outliers} colours of {n} pixels differ; largest colour difference {max_diff:e}");
    assert!(
        fraction <= RT_COLOR_OUTLIERS,
        "{name}: {outliers} of {n} pixels differ in colour by more than {RT_COLOR_TOLERANCE}"
    );
    gpu
}

#[test]
fn gpu_equals_cpu_on_every_test_scene() {
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    for (name, s) in test_scenes() {
        let fb = assert_gpu_equals_cpu(name, &tracer, &s, &TraceOptions::default());
        let hits = fb.prim.iter().filter(|&&p| p != 0).count();
        assert!(hits > fb.len() / 10, "{name}: only {hits} pixels hit");
    }
    assert_no_validation_messages(&ctx);
}

/// Pixel-space positions of triangle `tri`'s vertices.
fn projected(ts: &TraceScene, scene: &Scene, tri: u32) -> [[f64; 2]; 3] {
    let p = &ts.prepared;
    let vp = scene.camera.projection * scene.camera.view;
    let (w, h) = (f64::from(scene.width), f64::from(scene.height));
    [0, 1, 2].map(|k| {
        let i = 3 * p.indices[3 * tri as usize + k] as usize;
        let c = vp
            * DVec4::new(
                f64::from(p.positions[i]),
                f64::from(p.positions[i + 1]),
                f64::from(p.positions[i + 2]),
                1.0,
            );
        [(c.x / c.w + 1.0) * 0.5 * w, (c.y / c.w + 1.0) * 0.5 * h]
    })
}

fn distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}

/// Distance in pixels from the centre of pixel `i` to the nearest edge of triangle `prim - 1`.
fn edge_distance(ts: &TraceScene, scene: &Scene, prim: u32, i: usize) -> f64 {
    if prim == 0 {
        return f64::INFINITY;
    }
    let c = [
        (i % scene.width as usize) as f64 + 0.5,
        (i / scene.width as usize) as f64 + 0.5,
    ];
    let q = projected(ts, scene, prim - 1);
    (0..3)
        .map(|k| distance_to_segment(c, q[k], q[(k + 1) % 3]))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn primary_visibility_agrees_with_the_zbuffer() {
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let zbuffer = ZBuffer::new(&ctx).expect("z-buffer");
    // Without shadows and bounces the ray tracer's colour is the z-buffer's local illumination.
    let local = TraceOptions {
        max_depth: 0,
        shadows: false,
        ..TraceOptions::default()
    };
    for (name, s) in test_scenes() {
        let ts = raytrace::prepare(&s, &local).expect("prepare");
        let rt = tracer.render_prepared(&ts).expect("ray trace").framebuffer;
        let zb = zbuffer.render(&s).expect("z-buffer").framebuffer;
        assert_framebuffer_finite(&format!("{name} ray tracer"), &rt);
        assert_framebuffer_finite(&format!("{name} z-buffer"), &zb);
        let n = rt.len();
        let mut disagree = 0;
        for i in 0..n {
            if rt.prim[i] == zb.prim[i] {
                let m = |p: u32| ts.materials[ts.prepared.tris[p as usize - 1].material as usize];
                if rt.prim[i] != 0
                    && m(rt.prim[i]).reflectivity == 0.0
                    && m(rt.prim[i]).transparency == 0.0
                {
                    let diff = max_abs_diff(rt.color[i][..3].to_vec(), zb.color[i][..3].to_vec())
                        .unwrap_or_else(|e| panic!("{name}: pixel {i} colour: {e}"));
                    assert!(
                        diff <= 2e-3,
                        "{name}: pixel {i} colour differs from the z-buffer by {diff}"
                    );
                    let dd = (rt.depth[i] - zb.depth[i]).abs();
                    assert!(
                        dd <= 1e-4 * zb.depth[i].abs().max(1.0),
                        "{name}: pixel {i} depth {} vs {}",
                        rt.depth[i],
                        zb.depth[i]
                    );
                }
                continue;
            }
            disagree += 1;
            let d =
                edge_distance(&ts, &s, rt.prim[i], i).min(edge_distance(&ts, &s, zb.prim[i], i));
            assert!(
                d <= EDGE_PIXELS,
                "{name}: pixel {i}: ray tracer prim {} z-buffer prim {}, {d} px from any edge",
                rt.prim[i],
                zb.prim[i]
            );
        }
        let agree = 1.0 - disagree as f64 / n as f64;
        eprintln!("{name}: primary visibility agrees with the z-buffer on {:.3}% of pixels ({disagree} differ)", 100.0 * agree);
        assert!(
            agree >= 0.995,
            "{name}: primary visibility agrees on {:.4}% of pixels",
            100.0 * agree
        );
    }
    assert_no_validation_messages(&ctx);
}

/// Rays from interior points of a closed mesh through its vertices and edge points.
fn rays_through_vertices_and_edges(mesh: &Mesh, transform: DMat4, origins: &[Vec3]) -> Vec<Ray> {
    let world: Vec<Vec3> = mesh
        .positions
        .iter()
        .map(|p| transform.transform_point3(p.as_dvec3()).as_vec3())
        .collect();
    let mut rays = Vec::new();
    for &o in origins {
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| world[i as usize]);
            for target in [a, (a + b) * 0.5, a.lerp(b, 0.3), a.lerp(c, 0.7)] {
                rays.push(Ray {
                    origin: o.to_array(),
                    t_min: 0.0,
                    dir: (target - o).to_array(),
                    t_max: f32::INFINITY,
                });
            }
        }
    }
    rays
}

fn closed_meshes() -> Vec<(Mesh, DMat4)> {
    vec![
        (
            sphere(DVec3::ZERO, 1.0, 12, 16).expect("sphere"),
            DMat4::IDENTITY,
        ),
        (
            subdivided_cube(DVec3::ZERO, 1.7, 4, 3, 5).expect("cube"),
            DMat4::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.8),
        ),
        (
            sphere(DVec3::new(0.1, -0.2, 0.3), 0.9, 7, 9).expect("sphere"),
            DMat4::from_scale(DVec3::new(1.3, 0.7, 1.0)),
        ),
    ]
}

fn single_object_scene(mesh: Mesh, transform: DMat4) -> Scene {
    scene(
        look(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, 8, 8),
        8,
        8,
        vec![object("closed", mesh, transform, ShadingMode::Phong)],
        vec![Material::default()],
    )
}

proptest! {
    // A case takes under 5 ms.
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// From any interior point of a rotated, translated closed sphere, rays through every
    /// vertex and through points on every edge hit the mesh (CPU reference), the sphere moved
    /// up to 3e4 from the origin in any direction (where f32 rounds its vertices to 1/256 of
    /// a unit, and an edge's midpoint falls off the edge).
    #[test]
    fn no_ray_leaks_through_a_closed_mesh_cpu(
        ax in -1.0_f64..1.0, ay in -1.0_f64..1.0, az in 0.1_f64..1.0, angle in 0.0_f64..std::f64::consts::TAU,
        tx in -3.0_f64..3.0, ty in -3.0_f64..3.0, tz in -3.0_f64..3.0, far in 0_i32..=4,
        ox in -0.4_f32..0.4, oy in -0.4_f32..0.4, oz in -0.4_f32..0.4,
    ) {
        let t = DVec3::new(tx, ty, tz) * 10.0_f64.powi(far);
        let transform = DMat4::from_translation(t) * DMat4::from_axis_angle(DVec3::new(ax, ay, az).normalize(), angle);
        let mesh = sphere(DVec3::ZERO, 1.0, 8, 11).expect("sphere");
        let ts = raytrace::prepare(&single_object_scene(mesh.clone(), transform), &TraceOptions::default()).expect("prepare");
        let o = transform.transform_point3(DVec3::new(f64::from(ox), f64::from(oy), f64::from(oz))).as_vec3();
        for r in rays_through_vertices_and_edges(&mesh, transform, &[o]) {
            prop_assert!(closest_hit(&ts.accel(), &r, false).tri != NO_HIT, "ray {:?} leaked", r);
            prop_assert!(occluded(&ts.accel(), &r));
        }
    }
}

#[test]
fn no_ray_leaks_through_a_closed_mesh_gpu() {
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    for (mesh, transform) in closed_meshes() {
        let ts = raytrace::prepare(
            &single_object_scene(mesh.clone(), transform),
            &TraceOptions::default(),
        )
        .expect("prepare");
        let centre = transform.transform_point3(DVec3::ZERO).as_vec3();
        let origins = [
            centre,
            centre + v(0.11, -0.05, 0.2),
            centre + v(-0.3, 0.25, -0.1),
        ];
        let rays = rays_through_vertices_and_edges(&mesh, transform, &origins);
        let gpu = tracer
            .closest_hits(&ts.accel(), &rays, false)
            .expect("closest")
            .results;
        let any = tracer
            .occluded(&ts.accel(), &rays)
            .expect("occluded")
            .results;
        for (k, r) in rays.iter().enumerate() {
            let cpu = closest_hit(&ts.accel(), r, false);
            assert_ne!(cpu.tri, NO_HIT, "CPU ray {k} leaked");
            assert_ne!(gpu[k].tri, NO_HIT, "GPU ray {k} leaked");
            assert_eq!(any[k], 1, "GPU shadow ray {k} leaked");
            assert_hits_match(&gpu[k], &cpu, k);
        }
    }
    assert_no_validation_messages(&ctx);
}

/// GPU and CPU hit the same triangle at the same `t` (bit for bit), unless both are within
/// [`EDGE_WEIGHT`] of an edge.
fn assert_hits_match(gpu: &Hit, cpu: &Hit, k: usize) {
    if gpu.tri == cpu.tri {
        assert_eq!(
            gpu.t.to_bits(),
            cpu.t.to_bits(),
            "ray {k}: t gpu {} cpu {}",
            gpu.t,
            cpu.t
        );
        assert_eq!(
            (gpu.u.to_bits(), gpu.v.to_bits()),
            (cpu.u.to_bits(), cpu.v.to_bits()),
            "ray {k}: weights"
        );
    } else {
        let edge = |h: &Hit| (1.0 - h.u - h.v).min(h.u).min(h.v) < EDGE_WEIGHT;
        assert!(
            edge(gpu) && edge(cpu),
            "ray {k}: gpu tri {} cpu tri {} away from an edge",
            gpu.tri,
            cpu.tri
        );
    }
}

#[test]
fn ray_tracer_is_clean_under_gpu_assisted_validation() {
    // Every buffer access of render.comp (primary, shadow, reflected and refracted rays),
    // closest.comp and occluded.comp bounds-checked, on a 16x12 mirror-and-glass scene and a
    // few rays. Mesa 22.3 once rejected the instrumented render kernel (a buffer read in the
    // light loop's condition; docs/renderers.md): pipeline creation failed with ERROR_UNKNOWN.
    let ctx = gpu_context_with(Validation::GpuAssisted);
    let tracer = RayTracer::new(&ctx).expect("pipelines under GPU-assisted validation");
    let mut s = mirror_and_glass();
    // 96x72 scaled down: the camera's aspect ratio stays.
    (s.width, s.height) = (16, 12);
    let fb = assert_gpu_equals_cpu(
        "mirror and glass, 16x12",
        &tracer,
        &s,
        &TraceOptions::default(),
    );
    assert!(fb.prim.iter().any(|&p| p != 0), "nothing hit");
    let ts = raytrace::prepare(&s, &TraceOptions::default()).expect("prepare");
    let rays: Vec<Ray> = (0..64)
        .map(|k| camera_ray(&ts.params, k % 16, k / 16))
        .collect();
    let gpu = tracer
        .closest_hits(&ts.accel(), &rays, false)
        .expect("closest")
        .results;
    for (k, r) in rays.iter().enumerate() {
        assert_hits_match(&gpu[k], &closest_hit(&ts.accel(), r, false), k);
    }
    let gpu = tracer
        .occluded(&ts.accel(), &rays)
        .expect("occluded")
        .results;
    let cpu: Vec<u32> = rays
        .iter()
        .map(|r| u32::from(occluded(&ts.accel(), r)))
        .collect();
    assert_eq!(gpu, cpu, "any-hit results differ");
    assert_no_validation_messages(&ctx);
}

#[test]
fn ray_queries_equal_cpu_on_a_triangle_soup() {
    let mut state = 0x9e37_79b9_u32;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state as f32 / u32::MAX as f32 * 2.0 - 1.0
    };
    let tris: Vec<[Vec3; 3]> = (0..4000)
        .map(|_| {
            let c = v(next(), next(), next()) * 4.0;
            [
                c,
                c + v(next(), next(), next()) * 0.4,
                c + v(next(), next(), next()) * 0.4,
            ]
        })
        .collect();
    let s = single_object_scene(triangle_soup(&tris), DMat4::IDENTITY);
    let ts = raytrace::prepare(&s, &TraceOptions::default()).expect("prepare");
    let rays: Vec<Ray> = (0..20000)
        .map(|k| {
            let o = v(next(), next(), next()) * 6.0;
            let t_max = if k % 3 == 0 { 4.0 } else { f32::INFINITY };
            Ray {
                origin: o.to_array(),
                t_min: 0.0,
                dir: (v(next(), next(), next()) - o * 0.2).to_array(),
                t_max,
            }
        })
        .collect();
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    for cull in [false, true] {
        let gpu = tracer
            .closest_hits(&ts.accel(), &rays, cull)
            .expect("closest")
            .results;
        for (k, r) in rays.iter().enumerate() {
            assert_hits_match(&gpu[k], &closest_hit(&ts.accel(), r, cull), k);
        }
        let hits = gpu.iter().filter(|h| h.tri != NO_HIT).count();
        assert!(
            hits > 2000 && hits < 19000,
            "{hits} hits: the test should both hit and miss"
        );
    }
    let gpu = tracer
        .occluded(&ts.accel(), &rays)
        .expect("occluded")
        .results;
    let cpu: Vec<u32> = rays
        .iter()
        .map(|r| u32::from(occluded(&ts.accel(), r)))
        .collect();
    assert_eq!(gpu, cpu, "any-hit results differ");
    assert_no_validation_messages(&ctx);
}

/// Hit point of the primary ray of pixel `i` (CPU).
fn primary_point(ts: &TraceScene, i: usize) -> Option<(Vec3, u32)> {
    let f = &ts.prepared.params;
    let r = camera_ray(&ts.params, i as u32 % f.width, i as u32 / f.width);
    let h = closest_hit(&ts.accel(), &r, false);
    (h.tri != NO_HIT).then(|| {
        (
            Vec3::from_array(r.origin) + Vec3::from_array(r.dir) * h.t,
            h.tri,
        )
    })
}

#[test]
fn sphere_shadow_boundary_matches_the_analytic_one() {
    // A sphere of radius r at c over the floor y = 0, one directional light travelling along L:
    // a floor point q is in shadow exactly when the half-line q - s L (s > 0) meets the sphere,
    // i.e. when |(c - q) x L| < r and (c - q).L < 0. The tessellated sphere lies between its
    // inscribed radius (> 0.99 r here) and r.
    let (c, r) = (Vec3::new(0.0, 1.2, 0.0), 0.8_f32);
    let l = v(-0.5, -1.0, -0.3).normalize();
    let mut s = scene(
        look(
            DVec3::new(2.5, 5.0, 5.5),
            DVec3::new(-0.3, 0.0, -0.2),
            128,
            96,
        ),
        128,
        96,
        vec![
            object("floor", floor(8.0, 0), DMat4::IDENTITY, ShadingMode::Phong),
            object(
                "ball",
                sphere(c.as_dvec3(), f64::from(r), 48, 64).expect("sphere"),
                DMat4::IDENTITY,
                ShadingMode::Phong,
            ),
        ],
        vec![Material {
            ks: 0.0,
            ..Material::default()
        }],
    );
    s.lights = vec![Light::Directional {
        direction: l,
        color: Vec3::ONE,
    }];
    let ts = raytrace::prepare(&s, &TraceOptions::default()).expect("prepare");
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let gpu = tracer.render_prepared(&ts).expect("render").framebuffer;
    let ambient_only = 0.8 * 0.2 * 0.2;
    let (mut shadowed, mut lit) = (0, 0);
    for i in 0..gpu.len() {
        let Some((q, tri)) = primary_point(&ts, i) else {
            continue;
        };
        if ts.prepared.tris[tri as usize].object != 0 || gpu.prim[i] != tri + 1 {
            continue;
        }
        let cq = c - q;
        let d = cq.cross(l).length();
        let in_shadow = (gpu.color[i][0] - ambient_only).abs() < 1e-6;
        if d < 0.99 * r - 0.01 && cq.dot(l) < 0.0 {
            assert!(
                in_shadow,
                "pixel {i} at {q} is {d} from the shadow axis but lit"
            );
            shadowed += 1;
        } else if d > r + 0.01 || cq.dot(l) > 0.0 {
            assert!(
                !in_shadow,
                "pixel {i} at {q} is {d} from the shadow axis but shadowed"
            );
            lit += 1;
        }
    }
    assert!(shadowed > 80 && lit > 1000, "shadowed {shadowed} lit {lit}");
    assert_no_validation_messages(&ctx);
}

#[test]
fn mirror_plane_reflects_the_scene_as_the_mirrored_render_shows_it() {
    // A: a perfect mirror (reflectivity 1) at y = 0 under a sphere and a cube. B: no mirror, the
    // objects plus their reflections through y = 0. Ambient light only, so colours do not depend
    // on the view direction: the mirror's pixels in A must show what B shows there.
    let objects = |mirrored: bool| {
        let m = if mirrored {
            DMat4::from_scale(DVec3::new(1.0, -1.0, 1.0))
        } else {
            DMat4::IDENTITY
        };
        vec![
            object(
                "ball",
                with_material(ball(DVec3::new(-0.5, 0.9, 0.0), 0.6), 1),
                m,
                ShadingMode::Phong,
            ),
            object(
                "cube",
                with_material(unit_cube(), 2),
                m * DMat4::from_translation(DVec3::new(0.9, 0.8, -0.8))
                    * DMat4::from_rotation_y(0.5),
                ShadingMode::Flat,
            ),
        ]
    };
    let materials = vec![
        Material {
            reflectivity: 1.0,
            ..Material::default()
        },
        Material {
            color: v(0.9, 0.2, 0.1),
            ka: 1.0,
            ..Material::default()
        },
        Material {
            color: v(0.1, 0.8, 0.3),
            ka: 1.0,
            ..Material::default()
        },
    ];
    let cam = || look(DVec3::new(0.5, 1.6, 5.0), DVec3::new(0.0, 0.2, 0.0), 96, 72);
    let mut a = scene(cam(), 96, 72, objects(false), materials.clone());
    a.objects.push(object(
        "mirror",
        floor(30.0, 0),
        DMat4::IDENTITY,
        ShadingMode::Flat,
    ));
    let mut b = scene(cam(), 96, 72, objects(false), materials);
    b.objects.extend(objects(true));
    for s in [&mut a, &mut b] {
        s.lights.clear();
        s.ambient = Vec3::ONE;
    }
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let fa = tracer
        .render(&a, &TraceOptions::default())
        .expect("A")
        .framebuffer;
    let fb = tracer
        .render(&b, &TraceOptions::default())
        .expect("B")
        .framebuffer;
    let (w, h) = (96_usize, 72_usize);
    let (mut compared, mut reflected) = (0, 0);
    for i in 0..w * h {
        if fa.id[i] != 3 {
            continue;
        }
        let (x, y) = (i % w, i / w);
        // Skip pixels next to an outline in B (a ray there may fall on either side).
        let uniform = (y.saturating_sub(1)..(y + 2).min(h)).all(|yy| {
            (x.saturating_sub(1)..(x + 2).min(w)).all(|xx| fb.id[yy * w + xx] == fb.id[i])
        });
        if !uniform {
            continue;
        }
        compared += 1;
        if fb.id[i] != 0 {
            reflected += 1;
        }
        for c in 0..3 {
            assert!(
                (fa.color[i][c] - fb.color[i][c]).abs() < 1e-5,
                "pixel ({x}, {y}): mirror {:?} mirrored scene {:?}",
                fa.color[i],
                fb.color[i]
            );
        }
    }
    assert!(
        compared > 1500 && reflected > 300,
        "compared {compared}, reflections {reflected}"
    );
    assert_no_validation_messages(&ctx);
}

/// The first column of row `y` whose colour is more blue than red.
fn boundary_column(fb: &Framebuffer, y: usize) -> Option<usize> {
    let w = fb.width as usize;
    (0..w).find(|&x| fb.color[y * w + x][2] > fb.color[y * w + x][0])
}

#[test]
fn glass_slab_shifts_a_ray_as_snell_says() {
    // Parallel rays at incidence theta cross a slab of thickness h and index n: they leave
    // parallel to themselves, displaced sideways by h sin(theta - theta_t) / cos(theta_t) with
    // sin(theta_t) = sin(theta) / n. The displacement moves the image of a red/blue boundary on
    // a backdrop behind the slab by the same amount along the image's x axis.
    let (theta, h, n) = (40.0_f64.to_radians(), 1.0_f64, 1.5_f32);
    let d = DVec3::new(theta.sin(), 0.0, -theta.cos());
    let eye = DVec3::new(0.0, 0.0, -1.0) - d * 8.0;
    let view = look_at(eye, eye + d, DVec3::Y).expect("view").matrix();
    let (w, half) = (200_u32, 2.0);
    let camera = Camera {
        view,
        projection: proj::orthographic(-half, half, -1.0, 1.0, 0.1, 30.0).expect("p"),
        parallel: true,
    };
    let backdrop = |x0: f32, x1: f32, m: u32| {
        let mut q = triangle_soup(&[
            [v(x0, -9.0, -3.0), v(x1, -9.0, -3.0), v(x1, 9.0, -3.0)],
            [v(x0, -9.0, -3.0), v(x1, 9.0, -3.0), v(x0, 9.0, -3.0)],
        ]);
        q.materials = vec![m; 2];
        q
    };
    let materials = vec![
        Material {
            color: v(1.0, 0.0, 0.0),
            ka: 1.0,
            kd: 0.0,
            ks: 0.0,
            ..Material::default()
        },
        Material {
            color: v(0.0, 0.0, 1.0),
            ka: 1.0,
            kd: 0.0,
            ks: 0.0,
            ..Material::default()
        },
        Material {
            transparency: 1.0,
            ior: n,
            ..Material::default()
        },
    ];
    let mut without = scene(
        camera.clone(),
        w,
        100,
        vec![
            object(
                "red",
                backdrop(-20.0, 0.0, 0),
                DMat4::IDENTITY,
                ShadingMode::Flat,
            ),
            object(
                "blue",
                backdrop(0.0, 20.0, 1),
                DMat4::IDENTITY,
                ShadingMode::Flat,
            ),
        ],
        materials,
    );
    without.lights.clear();
    without.ambient = Vec3::ONE;
    without.background = [0.0, 0.0, 0.0, 1.0];
    let mut with = without.clone();
    let slab = DMat4::from_translation(DVec3::new(0.0, 0.0, -1.0))
        * DMat4::from_scale(DVec3::new(8.0, 8.0, h));
    with.objects.push(object(
        "slab",
        with_material(unit_cube(), 2),
        slab,
        ShadingMode::Flat,
    ));
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let options = TraceOptions {
        max_depth: 6,
        ..TraceOptions::default()
    };
    let a = tracer
        .render(&without, &options)
        .expect("without")
        .framebuffer;
    let b = tracer.render(&with, &options).expect("with").framebuffer;
    let cpu = raytrace::render(&with, &options).expect("cpu");
    let theta_t = (theta.sin() / f64::from(n)).asin();
    let shift = h * (theta - theta_t).sin() / theta_t.cos();
    let pixel = 2.0 * half / f64::from(w);
    for fb in [&b, &cpu] {
        let (xa, xb) = (
            boundary_column(&a, 50).expect("boundary"),
            boundary_column(fb, 50).expect("boundary"),
        );
        let measured = (xb as f64 - xa as f64) * pixel;
        // Inside the slab the ray bends towards the normal and advances less along +x, so the
        // ray that reaches the boundary starts further along the image's x axis
        // (cos theta, 0, sin theta): the boundary moves right by the perpendicular shift.
        assert!(
            (measured - shift).abs() <= 1.5 * pixel,
            "shift {measured} (boundary {xa} -> {xb}), Snell says {shift}"
        );
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn renders_are_deterministic() {
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let s = mirror_and_glass();
    let bits = |fb: &Framebuffer| {
        let mut v: Vec<u32> = fb
            .color
            .iter()
            .flatten()
            .chain(&fb.depth)
            .chain(fb.normal.iter().flatten())
            .map(|c| c.to_bits())
            .collect();
        v.extend(&fb.id);
        v.extend(&fb.prim);
        v
    };
    let a = tracer
        .render(&s, &TraceOptions::default())
        .expect("first")
        .framebuffer;
    let b = tracer
        .render(&s, &TraceOptions::default())
        .expect("second")
        .framebuffer;
    assert_eq!(bits(&a), bits(&b));
    let c = raytrace::render(&s, &TraceOptions::default()).expect("cpu");
    let d = raytrace::render(&s, &TraceOptions::default()).expect("cpu");
    assert_eq!(bits(&c), bits(&d));
    assert_no_validation_messages(&ctx);
}

#[test]
fn invalid_input_is_an_error_not_a_panic() {
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let s = spheres_on_floor();
    assert!(tracer
        .render(
            &s,
            &TraceOptions {
                max_depth: raytrace::MAX_TRACE_DEPTH + 1,
                ..TraceOptions::default()
            }
        )
        .is_err());
    for bad in [
        Material {
            transparency: 1.5,
            ..Material::default()
        },
        Material {
            reflectivity: 0.6,
            transparency: 0.6,
            ..Material::default()
        },
        Material {
            ior: 0.0,
            ..Material::default()
        },
        Material {
            ior: f32::NAN,
            ..Material::default()
        },
    ] {
        let mut t = s.clone();
        t.materials[0] = bad;
        assert!(raytrace::render(&t, &TraceOptions::default()).is_err());
        assert!(tracer.render(&t, &TraceOptions::default()).is_err());
    }
    let mut singular = s.clone();
    singular.camera.projection = DMat4::ZERO;
    assert!(raytrace::render(&singular, &TraceOptions::default()).is_err());
    let mut empty = s;
    empty.objects.clear();
    let fb = tracer
        .render(&empty, &TraceOptions::default())
        .expect("empty scene")
        .framebuffer;
    assert!(fb.prim.iter().all(|&p| p == 0) && fb.color.iter().all(|c| *c == empty.background));
    assert_no_validation_messages(&ctx);
}
