//! The compute z-buffer on lavapipe equals the CPU reference on the scenes of issue 3:
//! visibility bit for bit, every stage's counts equal, colour within `COLOR_TOLERANCE`,
//! validation clean.

use glam::{DMat4, DVec3, Vec2, Vec3};
use imsynth_kernel::mesh::{sphere, Mesh};
use imsynth_kernel::projection::{self as proj, OrthoView, ViewBox};
use imsynth_kernel::reference_frame::look_at;
use imsynth_kernel::scene::{Camera, Scene};
use imsynth_kernel::scene::{Material, ShadingMode, Texture};
use imsynth_kernel::zbuffer::coverage::cover;
use imsynth_kernel::zbuffer::layout::SetupTri;
use imsynth_kernel::zbuffer::render_stages;
use imsynth_kernel::zbuffer::setup::kind;
use imsynth_tests::{
    assert_framebuffers_match, assert_no_validation_messages, deep_stack_scene, gpu_context,
    gpu_context_with, perspective_camera, scene_with, triangle_soup,
};
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::Validation;

/// Renders on both paths and compares everything; returns the number of covered pixels.
fn gpu_equals_cpu(scene: &Scene) -> usize {
    gpu_equals_cpu_with(scene, Validation::Standard)
}

fn gpu_equals_cpu_with(scene: &Scene, validation: Validation) -> usize {
    let ctx = gpu_context_with(validation);
    let zb = ZBuffer::new(&ctx).expect("pipelines").keep_visibility(true);
    let gpu = zb.render(scene).expect("GPU render");
    let cpu = render_stages(scene).expect("CPU render");
    assert_eq!(
        gpu.clip.as_deref(),
        Some(cpu.clip.as_slice()),
        "vertex stage differs"
    );
    assert_eq!(
        gpu.sub_triangles as usize,
        cpu.subs.len(),
        "clip stage count differs"
    );
    let large = cpu.setup.iter().filter(|t| t.kind == kind::LARGE).count();
    assert_eq!(
        gpu.large_triangles as usize, large,
        "setup stage large-triangle count differs"
    );
    let vis = gpu.visibility.as_ref().expect("kept");
    let diff = vis.iter().zip(&cpu.vis).filter(|(a, b)| a != b).count();
    assert_eq!(diff, 0, "visibility differs on {diff} pixels");
    assert_framebuffers_match(&gpu.framebuffer, &cpu.framebuffer);
    assert_no_validation_messages(&ctx);
    cpu.framebuffer.prim.iter().filter(|&&p| p != 0).count()
}

fn camera() -> Camera {
    perspective_camera(
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::ZERO,
        60.0,
        64,
        48,
        0.1,
        100.0,
    )
}

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

#[test]
fn single_triangle_matches() {
    let tri = triangle_soup(&[[v(-1.0, -1.0, 0.0), v(1.0, -0.8, 0.0), v(0.0, 1.0, 0.0)]]);
    let covered = gpu_equals_cpu(&scene_with(
        camera(),
        64,
        48,
        vec![(tri, ShadingMode::Phong)],
    ));
    assert!(covered > 300, "{covered}");
}

#[test]
fn triangle_crossing_the_near_plane_matches() {
    // The eye is at z = 3, near plane at z = 2.9: one vertex lies between the near plane and
    // the eye.
    let tri = triangle_soup(&[[v(-1.0, -0.5, 0.0), v(1.0, -0.5, 0.0), v(0.0, -0.2, 2.95)]]);
    let scene = scene_with(camera(), 64, 48, vec![(tri, ShadingMode::Gouraud)]);
    let cpu = render_stages(&scene).expect("cpu");
    assert!(
        cpu.subs.len() >= 2,
        "the near plane must split the triangle into a fan"
    );
    assert!(gpu_equals_cpu(&scene) > 0);
}

#[test]
fn triangle_partly_behind_the_eye_matches() {
    let tri = triangle_soup(&[[v(-1.0, -0.5, 0.0), v(1.0, -0.5, 0.0), v(0.0, -0.5, 8.0)]]);
    let scene = scene_with(camera(), 64, 48, vec![(tri, ShadingMode::Phong)]);
    assert!(gpu_equals_cpu(&scene) > 0);
}

#[test]
fn interpenetrating_triangles_match() {
    let tris = triangle_soup(&[
        [v(-1.0, -1.0, -0.5), v(1.0, -1.0, 0.5), v(0.0, 1.0, 0.0)],
        [v(-1.0, -1.0, 0.5), v(1.0, -1.0, -0.5), v(0.0, 1.0, 0.0)],
    ]);
    let scene = scene_with(camera(), 64, 48, vec![(tris, ShadingMode::Phong)]);
    let cpu = render_stages(&scene).expect("cpu");
    let [a, b] = [1, 2].map(|p| cpu.framebuffer.prim.iter().filter(|&&q| q == p).count());
    assert!(
        a > 50 && b > 50,
        "both triangles must win somewhere: {a} {b}"
    );
    gpu_equals_cpu(&scene);
}

#[test]
fn triangles_larger_than_the_screen_match() {
    let tris = triangle_soup(&[[
        v(-500.0, -400.0, -1.0),
        v(500.0, -400.0, -1.0),
        v(0.0, 600.0, -1.0),
    ]]);
    let covered = gpu_equals_cpu(&scene_with(
        camera(),
        64,
        48,
        vec![(tris, ShadingMode::Flat)],
    ));
    assert_eq!(covered, 64 * 48, "the triangle covers the whole screen");
}

/// Large triangles stacked in depth in a shuffled order, tilted so that some interpenetrate,
/// some cover whole 32x32 tiles and some only cross them, some sharing an edge, two coplanar
/// at one depth: the tile pass's culling (drop triangles that miss the tile or lie behind
/// every pixel of it) must keep the exact minimum.
#[test]
fn deep_stacks_of_large_triangles_match() {
    let covered = gpu_equals_cpu(&deep_stack_scene());
    assert_eq!(covered, 160 * 120, "the stack covers the screen");
}

/// A deterministic scatter of `n` triangles far smaller than a pixel.
fn sub_pixel_triangles(n: usize) -> Mesh {
    let mut state = 0x2545_f491_u32;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        (state as f32 / u32::MAX as f32) * 2.0 - 1.0
    };
    let tris: Vec<[Vec3; 3]> = (0..n)
        .map(|_| {
            let c = v(next() * 1.5, next() * 1.1, next() * 0.5);
            // About half a pixel across at this camera (a pixel is ~0.072 units wide).
            let d = 0.03;
            [
                c,
                c + v(d * next(), d * next(), 0.0),
                c + v(d * next(), d * next(), d * next()),
            ]
        })
        .collect();
    triangle_soup(&tris)
}

#[test]
fn thousands_of_sub_pixel_triangles_match() {
    let covered = gpu_equals_cpu(&scene_with(
        camera(),
        64,
        48,
        vec![(sub_pixel_triangles(5000), ShadingMode::Phong)],
    ));
    assert!(
        covered > 20,
        "some tiny triangles cover pixel centres: {covered}"
    );
}

fn ball(shading: ShadingMode) -> (Mesh, ShadingMode) {
    (sphere(DVec3::ZERO, 1.0, 12, 16).expect("sphere"), shading)
}

#[test]
fn every_shading_mode_matches() {
    for mode in [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong] {
        let covered = gpu_equals_cpu(&scene_with(camera(), 64, 48, vec![ball(mode)]));
        assert!(covered > 500, "{mode:?}: {covered}");
    }
}

#[test]
fn every_projection_matches() {
    let view = look_at(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y)
        .expect("view")
        .matrix();
    let boxed = ViewBox::centered(2.0, 1.5, 0.1, 20.0);
    let parallel: Vec<(&str, DMat4)> = vec![
        (
            "orthographic",
            proj::orthographic(-2.0, 2.0, -1.5, 1.5, 0.1, 20.0).expect("p"),
        ),
        (
            "front",
            proj::orthographic_view(OrthoView::Front, boxed).expect("p"),
        ),
        (
            "top",
            proj::orthographic_view(OrthoView::Top, ViewBox::cube(3.0)).expect("p"),
        ),
        (
            "side",
            proj::orthographic_view(OrthoView::Side, ViewBox::cube(3.0)).expect("p"),
        ),
        ("isometric", proj::isometric(ViewBox::cube(3.0)).expect("p")),
        (
            "dimetric",
            proj::dimetric(0.5, ViewBox::cube(3.0)).expect("p"),
        ),
        (
            "trimetric",
            proj::trimetric(0.4, 0.3, ViewBox::cube(3.0)).expect("p"),
        ),
        (
            "cavalier",
            proj::cavalier(0.5, ViewBox::cube(3.0)).expect("p"),
        ),
        (
            "cabinet",
            proj::cabinet(0.5, ViewBox::cube(3.0)).expect("p"),
        ),
    ];
    let top_view = DMat4::IDENTITY;
    for (name, projection) in parallel {
        let view = if matches!(
            name,
            "top" | "side" | "isometric" | "dimetric" | "trimetric" | "cavalier" | "cabinet"
        ) {
            top_view
        } else {
            view
        };
        let cam = Camera {
            view,
            projection,
            parallel: true,
        };
        let covered = gpu_equals_cpu(&scene_with(cam, 64, 48, vec![ball(ShadingMode::Phong)]));
        assert!(covered > 200, "{name}: {covered}");
    }
    let perspective = [
        proj::perspective_fov(1.0, 64.0 / 48.0, 0.1, 50.0).expect("p"),
        proj::perspective_screen_distance(2.0, 1.2, 0.9, 0.1, 50.0).expect("p"),
        proj::frustum(-0.05, 0.08, -0.04, 0.05, 0.1, 50.0).expect("p"),
    ];
    for projection in perspective {
        let cam = Camera {
            view,
            projection,
            parallel: false,
        };
        assert!(gpu_equals_cpu(&scene_with(cam, 64, 48, vec![ball(ShadingMode::Phong)])) > 100);
    }
}

#[test]
fn textured_quad_matches() {
    let mut quad = triangle_soup(&[
        [v(-1.0, -1.0, 0.0), v(1.0, -1.0, 0.0), v(1.0, 1.0, 0.0)],
        [v(-1.0, -1.0, 0.0), v(1.0, 1.0, 0.0), v(-1.0, 1.0, 0.0)],
    ]);
    quad.uvs = vec![
        Vec2::new(0.0, 2.0),
        Vec2::new(2.0, 2.0),
        Vec2::new(2.0, 0.0),
        Vec2::new(0.0, 2.0),
        Vec2::new(2.0, 0.0),
        Vec2::new(0.0, 0.0),
    ];
    let mut scene = scene_with(camera(), 64, 48, vec![(quad, ShadingMode::Phong)]);
    let texels = (0..16)
        .map(|i| {
            if (i + i / 4) % 2 == 0 {
                [1.0, 0.2, 0.1, 1.0]
            } else {
                [0.1, 0.3, 1.0, 1.0]
            }
        })
        .collect();
    scene.textures.push(Texture {
        width: 4,
        height: 4,
        texels,
    });
    scene.materials[0] = Material {
        texture: Some(0),
        ..Material::default()
    };
    let cpu = render_stages(&scene).expect("cpu");
    let reds = cpu
        .framebuffer
        .color
        .iter()
        .filter(|c| c[0] > c[2] && c[3] == 1.0)
        .count();
    let blues = cpu.framebuffer.color.iter().filter(|c| c[2] > c[0]).count();
    assert!(
        reds > 100 && blues > 100,
        "the checker shows both colours: {reds} {blues}"
    );
    gpu_equals_cpu(&scene);
}

/// How many set-up triangles cover each pixel centre (the coverage test of both raster paths).
fn coverage_counts(setup: &[SetupTri], width: usize, height: usize) -> Vec<u32> {
    let mut count = vec![0_u32; width * height];
    for t in setup.iter().filter(|t| t.kind != kind::DROPPED) {
        for py in t.bbox[1]..=t.bbox[3] {
            for px in t.bbox[0]..=t.bbox[2] {
                if cover(t, px, py).is_some() {
                    count[py as usize * width + px as usize] += 1;
                }
            }
        }
    }
    count
}

#[test]
fn closed_mesh_with_culling_covers_each_pixel_once() {
    let mut scene = scene_with(
        camera(),
        64,
        48,
        vec![(
            sphere(DVec3::ZERO, 1.2, 16, 24).expect("sphere"),
            ShadingMode::Phong,
        )],
    );
    scene.cull_backfaces = true;
    let cpu = render_stages(&scene).expect("cpu");
    let count = coverage_counts(&cpu.setup, 64, 48);
    // Pixels strictly inside the silhouette (a disc of radius ~0.9 of the projected sphere)
    // must be covered exactly once by the front faces; none may be covered twice.
    assert!(
        count.iter().all(|&c| c <= 1),
        "double coverage on a shared edge"
    );
    let covered = count.iter().filter(|&&c| c == 1).count();
    assert!(covered > 900, "{covered}");
    for (i, &c) in count.iter().enumerate() {
        let (x, y) = ((i % 64) as f32 + 0.5 - 32.0, (i / 64) as f32 + 0.5 - 24.0);
        if (x * x + y * y).sqrt() < 15.0 {
            assert_eq!(c, 1, "hole at pixel {i}");
        }
    }
    gpu_equals_cpu(&scene);
}

#[test]
fn screen_filling_grid_covers_each_pixel_exactly_once() {
    // A planar grid larger than the view, split into triangles with both diagonals: every pixel
    // centre lies in exactly one triangle (top-left rule on shared edges and vertices).
    let mut tris = Vec::new();
    let n = 7;
    for i in 0..n {
        for j in 0..n {
            let x0 = -3.0 + 6.0 * i as f32 / n as f32;
            let y0 = -3.0 + 6.0 * j as f32 / n as f32;
            let (x1, y1) = (x0 + 6.0 / n as f32, y0 + 6.0 / n as f32);
            let c = v((x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.0);
            let [a, b, d, e] = [
                v(x0, y0, 0.0),
                v(x1, y0, 0.0),
                v(x1, y1, 0.0),
                v(x0, y1, 0.0),
            ];
            tris.extend([[a, b, c], [b, d, c], [d, e, c], [e, a, c]]);
        }
    }
    let scene = scene_with(
        camera(),
        64,
        48,
        vec![(triangle_soup(&tris), ShadingMode::Flat)],
    );
    let cpu = render_stages(&scene).expect("cpu");
    let count = coverage_counts(&cpu.setup, 64, 48);
    assert!(
        count.iter().all(|&c| c == 1),
        "coverage counts: {:?}",
        count.iter().filter(|&&c| c != 1).count()
    );
    assert_eq!(gpu_equals_cpu(&scene), 64 * 48);
}

#[test]
fn renders_are_deterministic() {
    let ctx = gpu_context();
    let zb = ZBuffer::new(&ctx).expect("pipelines").keep_visibility(true);
    let scene = scene_with(
        camera(),
        64,
        48,
        vec![
            (sub_pixel_triangles(3000), ShadingMode::Phong),
            ball(ShadingMode::Gouraud),
        ],
    );
    let a = zb.render(&scene).expect("first");
    let b = zb.render(&scene).expect("second");
    assert_eq!(a.visibility, b.visibility);
    let bits = |fb: &imsynth_kernel::framebuffer::Framebuffer| {
        fb.color
            .iter()
            .flatten()
            .map(|c| c.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a.framebuffer), bits(&b.framebuffer));
    assert_no_validation_messages(&ctx);
}

#[test]
fn small_scenes_are_clean_under_gpu_assisted_and_sync_validation() {
    let near = triangle_soup(&[[v(-1.0, -0.5, 0.0), v(1.0, -0.5, 0.0), v(0.0, -0.2, 2.95)]]);
    let big = triangle_soup(&[[
        v(-500.0, -400.0, -1.0),
        v(500.0, -400.0, -1.0),
        v(0.0, 600.0, -1.0),
    ]]);
    for validation in [Validation::GpuAssisted, Validation::Sync] {
        let scene = scene_with(
            camera(),
            32,
            24,
            vec![
                (near.clone(), ShadingMode::Phong),
                (big.clone(), ShadingMode::Flat),
                ball(ShadingMode::Gouraud),
            ],
        );
        assert_eq!(gpu_equals_cpu_with(&scene, validation), 32 * 24);
    }
}
