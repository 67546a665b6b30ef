//! Primary rays of the ray tracer (issue 11 item 1, DESIGN §4): built in f64 from the camera
//! (`kernel::raytrace::whitted::primary_rays`), they pass through the pixel centres and do not
//! depend on the near and far planes, on the CPU and on the GPU; on a fractal terrain seen with
//! a wide depth range the ray tracer's primary hits agree with the z-buffer's visibility.
//!
//! Oracles: the pixel a ray projects to is computed in f64 from the camera matrices, not from
//! the ray tracer; the near/far relation is metamorphic (moving planes that cut nothing must
//! change nothing); disagreements with the z-buffer must lie on projected triangle edges.

use glam::{DMat4, DVec2, DVec3, DVec4, Vec3};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::mesh::{sphere, subdivided_cube, torus, Mesh};
use imsynth_kernel::projection::{self as proj, ViewBox};
use imsynth_kernel::raytrace::whitted::camera_ray;
use imsynth_kernel::raytrace::{self, TraceOptions, TraceScene};
use imsynth_kernel::reference_frame::look_at;
use imsynth_kernel::scene::{Camera, Scene, ShadingMode};
use imsynth_kernel::terrain::{fractal_heightfield, tin_mesh, Subdivision};
use imsynth_tests::{assert_no_validation_messages, gpu_context, perspective_camera, scene_with};
use imsynth_vk::raytrace::RayTracer;
use imsynth_vk::zbuffer::ZBuffer;

/// The depth ranges compared: every object lies between depth 1 and 30 in each camera.
const RANGES: [(f64, f64); 3] = [(1.0, 30.0), (0.1, 100.0), (0.01, 1000.0)];

/// Largest relative depth difference between renders that differ only in near and far.
const DEPTH_RELATIVE: f32 = 1e-5;

fn objects() -> Vec<(Mesh, ShadingMode)> {
    let mut cube = subdivided_cube(DVec3::new(1.3, -0.4, -0.8), 1.0, 2, 2, 2).expect("cube");
    cube = cube.transformed(DMat4::from_rotation_y(0.5));
    vec![
        (
            sphere(DVec3::new(-0.8, 0.2, 0.3), 0.9, 20, 28).expect("sphere"),
            ShadingMode::Phong,
        ),
        (
            torus(DVec3::new(0.4, 0.9, -1.5), 0.3, 1.1, 24, 12)
                .expect("torus")
                .transformed(DMat4::from_rotation_x(0.8)),
            ShadingMode::Gouraud,
        ),
        (cube, ShadingMode::Flat),
    ]
}

/// A perspective, an orthographic and a cabinet camera with the depth range `near..far`.
fn cameras(near: f64, far: f64, width: u32, height: u32) -> Vec<(&'static str, Camera)> {
    let view = look_at(DVec3::new(1.5, 1.0, 4.5), DVec3::ZERO, DVec3::Y)
        .expect("view")
        .matrix();
    let half = (2.4, 2.4 * f64::from(height) / f64::from(width));
    vec![
        (
            "perspective",
            perspective_camera(
                DVec3::new(1.5, 1.0, 4.5),
                DVec3::ZERO,
                45.0,
                width,
                height,
                near,
                far,
            ),
        ),
        (
            "orthographic",
            Camera {
                view,
                projection: proj::orthographic(-half.0, half.0, -half.1, half.1, near, far)
                    .expect("orthographic"),
                parallel: true,
            },
        ),
        (
            "cabinet",
            Camera {
                view,
                // The window follows the shear: the scene's centre, at depth 4.8, is
                // displaced by ratio 0.5 times 4.8 along (cos 0.5, sin 0.5).
                projection: proj::cabinet(
                    0.5,
                    ViewBox {
                        left: 2.4 * 0.5_f64.cos() - half.0,
                        right: 2.4 * 0.5_f64.cos() + half.0,
                        bottom: 2.4 * 0.5_f64.sin() - half.1,
                        top: 2.4 * 0.5_f64.sin() + half.1,
                        near,
                        far,
                    },
                )
                .expect("cabinet"),
                parallel: true,
            },
        ),
    ]
}

fn scene(camera: Camera, width: u32, height: u32) -> Scene {
    scene_with(camera, width, height, objects())
}

/// Asserts that two renders of one scene with different depth ranges agree: same primary
/// triangle on every pixel, depths within [`DEPTH_RELATIVE`].
fn assert_same_visibility(what: &str, a: &Framebuffer, b: &Framebuffer) {
    let mut hits = 0;
    for i in 0..a.len() {
        assert_eq!(a.prim[i], b.prim[i], "{what}: pixel {i} prim");
        if a.prim[i] == 0 {
            continue;
        }
        hits += 1;
        let d = (a.depth[i] - b.depth[i]).abs();
        assert!(
            d <= DEPTH_RELATIVE * a.depth[i].abs(),
            "{what}: pixel {i} depth {} vs {}",
            a.depth[i],
            b.depth[i]
        );
    }
    assert!(hits > a.len() / 5, "{what}: only {hits} pixels hit");
}

#[test]
fn primary_rays_do_not_depend_on_near_and_far_cpu_and_gpu() {
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let (width, height) = (64, 48);
    for k in 0..cameras(1.0, 2.0, width, height).len() {
        let renders: Vec<(String, Framebuffer, Framebuffer)> = RANGES
            .iter()
            .map(|&(near, far)| {
                let (name, camera) = cameras(near, far, width, height).swap_remove(k);
                let ts = raytrace::prepare(&scene(camera, width, height), &TraceOptions::default())
                    .expect("prepare");
                let gpu = tracer.render_prepared(&ts).expect("GPU render").framebuffer;
                (format!("{name} near {near} far {far}"), ts.render(), gpu)
            })
            .collect();
        let (first, cpu0, gpu0) = &renders[0];
        for (name, cpu, gpu) in &renders[1..] {
            assert_same_visibility(&format!("CPU {name} vs {first}"), cpu, cpu0);
            assert_same_visibility(&format!("GPU {name} vs {first}"), gpu, gpu0);
        }
    }
    assert_no_validation_messages(&ctx);
}

/// Pixel coordinates of world point `p` through the f64 camera.
fn pixel_of(camera: &Camera, width: u32, height: u32, p: DVec3) -> DVec2 {
    let c = camera.projection * camera.view * p.extend(1.0);
    DVec2::new(
        (c.x / c.w + 1.0) * 0.5 * f64::from(width),
        (c.y / c.w + 1.0) * 0.5 * f64::from(height),
    )
}

#[test]
fn primary_rays_pass_through_pixel_centres_at_any_depth_range() {
    // Two points of each pixel's f32 ray, at the near and the far end of the depth range the
    // scene occupies, project (in f64) onto the pixel centre. Before the rays were built from
    // the camera, near 0.01 / far 1000 put them up to 0.023 px off.
    let (width, height) = (200, 150);
    for &(near, far) in &RANGES {
        for (name, camera) in cameras(near, far, width, height) {
            let ts = raytrace::prepare(
                &scene(camera.clone(), width, height),
                &TraceOptions::default(),
            )
            .expect("prepare");
            let view_row = camera.view.row(2);
            let depth = |p: DVec3| -(view_row.truncate().dot(p) + view_row.w);
            let mut worst = 0.0_f64;
            for y in (0..height).step_by(7) {
                for x in (0..width).step_by(5) {
                    let r = camera_ray(&ts.params, x, y);
                    let o = Vec3::from_array(r.origin).as_dvec3();
                    let d = Vec3::from_array(r.dir).as_dvec3();
                    // Points at depth 2 and 20 on the ray (depth is affine in t).
                    let (d0, d1) = (depth(o), depth(o + d) - depth(o));
                    for target in [2.0, 20.0] {
                        let p = o + d * ((target - d0) / d1);
                        let q = pixel_of(&camera, width, height, p);
                        let centre = DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
                        worst = worst.max((q - centre).length());
                    }
                    // The ray's range admits exactly the depths between near and far.
                    let t_near = (near - d0) / d1;
                    let t_far = (far - d0) / d1;
                    let off = |a: f32, b: f64| (f64::from(a) - b).abs() / (t_far - t_near);
                    assert!(
                        off(r.t_min, t_near) < 1e-5 && off(r.t_max, t_far) < 1e-5,
                        "{name} {near}/{far} pixel ({x}, {y}): t in ({}, {}], expected ({t_near}, {t_far}]",
                        r.t_min,
                        r.t_max
                    );
                }
            }
            assert!(
                worst < 1e-3,
                "{name} near {near} far {far}: a ray lands {worst} px from its pixel centre"
            );
        }
    }
}

/// The reference terrain scene (`tests/reference/terrain.toml`'s terrain, without the vase):
/// a greedy TIN of a fractal height field, Gouraud shaded, seen from above at `near..far`.
fn terrain_scene(near: f64, far: f64, width: u32, height: u32) -> Scene {
    let field = fractal_heightfield(
        5,
        DVec2::new(8.0, 8.0),
        1.0,
        0.7,
        7,
        Subdivision::DiamondSquare,
    )
    .expect("field");
    let terrain = tin_mesh(&field, 0.02, 100_000)
        .expect("tin")
        .transformed(DMat4::from_translation(DVec3::new(-4.0, -1.0, -4.0)));
    let camera = perspective_camera(
        DVec3::new(0.0, 4.0, 7.0),
        DVec3::ZERO,
        50.0,
        width,
        height,
        near,
        far,
    );
    scene_with(camera, width, height, vec![(terrain, ShadingMode::Gouraud)])
}

/// Distance in pixels from the centre of pixel `i` to the nearest projected edge of triangle
/// `prim - 1` (infinite for the background).
fn edge_distance(ts: &TraceScene, scene: &Scene, prim: u32, i: usize) -> f64 {
    if prim == 0 {
        return f64::INFINITY;
    }
    let p = &ts.prepared;
    let corner = |k: usize| {
        let v = 3 * p.indices[3 * (prim as usize - 1) + k] as usize;
        let w = DVec4::new(
            f64::from(p.positions[v]),
            f64::from(p.positions[v + 1]),
            f64::from(p.positions[v + 2]),
            1.0,
        );
        pixel_of(&scene.camera, scene.width, scene.height, w.truncate())
    };
    let q = [corner(0), corner(1), corner(2)];
    let c = DVec2::new(
        (i % scene.width as usize) as f64 + 0.5,
        (i / scene.width as usize) as f64 + 0.5,
    );
    (0..3)
        .map(|k| {
            let (a, b) = (q[k], q[(k + 1) % 3]);
            let t = ((c - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            (c - a - (b - a) * t).length()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn terrain_primary_hits_agree_with_the_zbuffer_at_a_wide_depth_range() {
    // The z-buffer snaps vertices to 1/256 px, so pixels within 0.01 px of an edge may go to
    // either triangle; every other pixel must agree. Before the rays were built from the camera,
    // near 0.01 / far 1000 made 0.086% of this scene's pixels disagree, some 0.02 px from edges.
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let zbuffer = ZBuffer::new(&ctx).expect("z-buffer");
    let local = TraceOptions {
        max_depth: 0,
        shadows: false,
        ..TraceOptions::default()
    };
    let (width, height) = (320, 240);
    for (near, far) in [(0.1, 50.0), (0.01, 1000.0)] {
        let s = terrain_scene(near, far, width, height);
        let ts = raytrace::prepare(&s, &local).expect("prepare");
        let rt = tracer.render_prepared(&ts).expect("ray trace").framebuffer;
        let zb = zbuffer.render(&s).expect("z-buffer").framebuffer;
        let mut disagree = 0;
        let mut farthest = 0.0_f64;
        for i in 0..rt.len() {
            if rt.prim[i] != zb.prim[i] {
                disagree += 1;
                let d = edge_distance(&ts, &s, rt.prim[i], i)
                    .min(edge_distance(&ts, &s, zb.prim[i], i));
                farthest = farthest.max(d);
            }
        }
        let share = 100.0 * f64::from(disagree) / rt.len() as f64;
        eprintln!(
            "terrain near {near} far {far}: {disagree} of {} pixels ({share:.3}%) differ from the z-buffer, the farthest {farthest:.4} px from an edge",
            rt.len()
        );
        assert!(
            farthest <= 0.01,
            "near {near} far {far}: a disagreement lies {farthest} px from every edge"
        );
    }
    assert_no_validation_messages(&ctx);
}
