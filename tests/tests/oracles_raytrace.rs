//! The ray tracer's Fresnel reflectance on whole renders, CPU and GPU, against the Fresnel
//! equations (issue 19, item 4): a glass plane (transparency 1, index 1.5) between a white
//! ambient-lit plane on the reflected side and nothing (a black background) on the refracted
//! side shows, at every pixel, exactly the reflectance `F(theta)` for the angle at which that
//! pixel's ray meets it: entering the glass from above, and leaving it from below, where
//! rays past the critical angle are totally reflected (`F = 1`).
//!
//! The expected value uses the Fresnel equations in terms of the relative index
//! `n = n2 / n1` (Hecht, Optics, 4.34 and 4.40):
//! `rs = (cos i - n cos t) / (cos i + n cos t)`, `rp = (n cos i - cos t) / (n cos i + cos t)`,
//! `F = (rs^2 + rp^2) / 2`, `n sin t = sin i`, with the angle computed in f64 from the camera
//! alone.

use glam::{DMat4, DVec3, DVec4, Vec2, Vec3};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::mesh::Mesh;
use imsynth_kernel::raytrace::{self, TraceOptions};
use imsynth_kernel::scene::{Material, ShadingMode};
use imsynth_kernel::scene::{Object, Scene};
use imsynth_tests::{
    assert_framebuffer_finite, assert_no_validation_messages, gpu_context, max_abs_diff,
    perspective_camera, triangle_soup,
};
use imsynth_vk::raytrace::RayTracer;

const N_GLASS: f64 = 1.5;

/// Reflectance of light meeting a surface at angle `i` from a medium into one `n` times
/// denser; 1 past the critical angle.
fn fresnel(i: f64, n: f64) -> f64 {
    let sin_t = i.sin() / n;
    if sin_t >= 1.0 {
        return 1.0;
    }
    let (ci, ct) = (i.cos(), (1.0 - sin_t * sin_t).sqrt());
    let rs = (ci - n * ct) / (ci + n * ct);
    let rp = (n * ci - ct) / (n * ci + ct);
    (rs * rs + rp * rp) / 2.0
}

/// A square in the plane y = `y` with normal +y, `half` wide, material `material`.
fn square(y: f32, half: f32, material: u32) -> Mesh {
    let p = |x: f32, z: f32| Vec3::new(x, y, z);
    let (a, b, c, d) = (
        p(-half, half),
        p(half, half),
        p(half, -half),
        p(-half, -half),
    );
    let mut m = triangle_soup(&[[a, b, c], [a, c, d]]);
    m.materials = vec![material; 2];
    m.uvs = vec![Vec2::ZERO; 6];
    m
}

/// The glass plane y = 0 (object 1), a white ambient plane at y = `white_y` (object 2),
/// nothing else, seen from `eye` towards `target`.
fn scene(eye: DVec3, target: DVec3, white_y: f32) -> Scene {
    let object = |name: &str, mesh| Object {
        name: name.into(),
        mesh,
        transform: DMat4::IDENTITY,
        shading: ShadingMode::Flat,
    };
    Scene {
        width: 64,
        height: 48,
        background: [0.0, 0.0, 0.0, 1.0],
        camera: perspective_camera(eye, target, 60.0, 64, 48, 0.1, 500.0),
        ambient: Vec3::ONE,
        lights: Vec::new(),
        materials: vec![
            Material {
                ka: 0.0,
                kd: 0.0,
                ks: 0.0,
                transparency: 1.0,
                reflectivity: 0.0,
                ior: N_GLASS as f32,
                ..Material::default()
            },
            Material {
                color: Vec3::ONE,
                ka: 1.0,
                kd: 0.0,
                ks: 0.0,
                ..Material::default()
            },
        ],
        textures: Vec::new(),
        objects: vec![
            object("glass", square(0.0, 50.0, 0)),
            object("white", square(white_y, 400.0, 1)),
        ],
        cull_backfaces: false,
    }
}

/// The angle between the ray of pixel `i` and the normal of the plane y = 0, in f64 from the
/// camera alone.
fn incidence(scene: &Scene, eye: DVec3, i: usize) -> f64 {
    let (w, h) = (scene.width as usize, scene.height as usize);
    let ndc = DVec4::new(
        ((i % w) as f64 + 0.5) * 2.0 / w as f64 - 1.0,
        ((i / w) as f64 + 0.5) * 2.0 / h as f64 - 1.0,
        0.5,
        1.0,
    );
    let p = (scene.camera.projection * scene.camera.view).inverse() * ndc;
    let d = (p.truncate() / p.w - eye).normalize();
    d.y.abs().acos()
}

/// Checks every pixel showing the glass against `want(angle)`; returns (pixels checked,
/// pixels past the critical angle).
fn check(name: &str, fb: &Framebuffer, scene: &Scene, eye: DVec3, n: f64) -> (usize, usize) {
    assert_framebuffer_finite(name, fb);
    let critical = (1.0 / n).asin();
    let (mut checked, mut total) = (0, 0);
    let mut worst = 0.0_f32;
    for i in 0..fb.len() {
        if fb.id[i] != 1 {
            continue;
        }
        let angle = incidence(scene, eye, i);
        // Within 0.01 degrees of the critical angle f32 may fall either side.
        if n < 1.0 && (angle - critical).abs() < 1e-4 {
            continue;
        }
        let want = fresnel(angle, n) as f32;
        // f32 rounding of the ray direction: about 1e-6 radians, which near the critical
        // angle (where F is steep) moves F by more than the 1e-5 of rounding elsewhere.
        let slope = (fresnel(angle + 2e-6, n) - fresnel(angle - 2e-6, n)).abs() as f32;
        let d = max_abs_diff(fb.color[i][..3].to_vec(), [want; 3])
            .unwrap_or_else(|e| panic!("{name}: pixel {i}: {e}"));
        assert!(
            d <= 1e-5 + slope,
            "{name}: pixel {i} at {:.3} degrees shows {:?}, Fresnel says {want}",
            angle.to_degrees(),
            fb.color[i]
        );
        worst = worst.max(d);
        checked += 1;
        total += usize::from(want == 1.0);
    }
    eprintln!(
        "{name}: {checked} glass pixels ({total} totally reflected), largest difference {worst:e}"
    );
    (checked, total)
}

#[test]
fn a_glass_plane_reflects_the_fresnel_fraction_into_and_out_of_the_glass() {
    let ctx = gpu_context();
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let options = TraceOptions::default();
    // From above: rays enter the glass (n = 1.5); the white plane above gets the reflection.
    // From below: rays leave it (n = 1 / 1.5); the white plane below gets the reflection.
    for (what, eye, target, white_y, n) in [
        (
            "entering",
            DVec3::new(0.0, 1.5, 4.0),
            DVec3::new(0.0, 0.0, -3.0),
            4.0,
            N_GLASS,
        ),
        (
            "leaving",
            DVec3::new(0.0, -2.0, 1.2),
            DVec3::ZERO,
            -4.0,
            1.0 / N_GLASS,
        ),
    ] {
        let s = scene(eye, target, white_y);
        let gpu = tracer.render(&s, &options).expect("GPU").framebuffer;
        let cpu = raytrace::render(&s, &options).expect("CPU");
        for (name, fb) in [("GPU", &gpu), ("CPU", &cpu)] {
            let (checked, total) = check(&format!("{what} {name}"), fb, &s, eye, n);
            assert!(checked > 1500, "{what} {name}: {checked} glass pixels");
            if n < 1.0 {
                assert!(
                    total > 300 && total < checked - 300,
                    "{what} {name}: {total} of {checked} pixels past the critical angle"
                );
            }
        }
    }
    assert_no_validation_messages(&ctx);
}
