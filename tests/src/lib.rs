//! Shared helpers for the cross-crate tests: a GPU context with validation on that fails loudly
//! when no Vulkan device exists, and the zero-validation-messages assertion.

use imsynth_vk::{Context, ContextOptions, Validation};

/// Creates a context with `validation` (never `Off`: tests always validate). Honours
/// `IMSYNTH_DEVICE`. Panics with the reason when no device is usable: a GPU test must never
/// pass quietly without one.
#[must_use]
pub fn gpu_context_with(validation: Validation) -> Context {
    gpu_context_with_timeout(validation, ContextOptions::default().timeout)
}

/// As [`gpu_context_with`], with `timeout` as the longest fence wait: for kernels that
/// lavapipe compiles at their first dispatch, inside the wait (the image kernels).
#[must_use]
pub fn gpu_context_with_timeout(validation: Validation, timeout: std::time::Duration) -> Context {
    assert_ne!(
        validation,
        Validation::Off,
        "tests always run with validation"
    );
    let options = ContextOptions {
        validation,
        device: std::env::var("IMSYNTH_DEVICE")
            .ok()
            .filter(|s| !s.is_empty()),
        timeout,
    };
    match Context::new(&options) {
        Ok(ctx) => ctx,
        Err(e) => panic!(
            "GPU test needs a Vulkan device with validation layers (run tools/setup.sh): {e}"
        ),
    }
}

/// A context with the standard validation layer.
#[must_use]
pub fn gpu_context() -> Context {
    gpu_context_with(Validation::Standard)
}

/// Fails when the validation layer reported any warning or error on `ctx`.
pub fn assert_no_validation_messages(ctx: &Context) {
    let v = ctx.validation();
    assert!(ctx.validation_enabled(), "validation must be on in tests");
    assert_eq!(
        (v.errors(), v.warnings()),
        (0, 0),
        "validation reported messages; first: {}",
        v.first_message().unwrap_or_default()
    );
}

use glam::{DMat4, DVec3, Vec2, Vec3};
use imsynth_kernel::frame::look_at;
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::mesh::Mesh;
use imsynth_kernel::projection::perspective_fov;
use imsynth_kernel::scene::{Camera, Object, Scene};
use imsynth_kernel::scene::{Light, Material, ShadingMode};

/// A perspective look-at camera with a vertical field of view in degrees.
#[must_use]
pub fn perspective_camera(
    eye: DVec3,
    target: DVec3,
    fov_deg: f64,
    width: u32,
    height: u32,
    near: f64,
    far: f64,
) -> Camera {
    let view = look_at(eye, target, DVec3::Y)
        .expect("valid look-at")
        .matrix();
    let projection = perspective_fov(
        fov_deg.to_radians(),
        f64::from(width) / f64::from(height),
        near,
        far,
    )
    .expect("valid perspective");
    Camera {
        view,
        projection,
        parallel: false,
    }
}

/// A mesh of independent triangles (flat normals, zero uvs, material 0).
#[must_use]
pub fn triangle_soup(triangles: &[[Vec3; 3]]) -> Mesh {
    let mut mesh = Mesh::default();
    for t in triangles {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        let base = mesh.positions.len() as u32;
        for p in t {
            mesh.positions.push(*p);
            mesh.normals.push(n);
            mesh.uvs.push(Vec2::ZERO);
        }
        mesh.triangles.push([base, base + 1, base + 2]);
        mesh.materials.push(0);
    }
    mesh
}

/// A scene of `objects` seen by `camera` with one directional and one point light.
#[must_use]
pub fn scene_with(
    camera: Camera,
    width: u32,
    height: u32,
    objects: Vec<(Mesh, ShadingMode)>,
) -> Scene {
    Scene {
        width,
        height,
        background: [0.1, 0.1, 0.15, 1.0],
        camera,
        ambient: Vec3::splat(0.2),
        lights: vec![
            Light::Directional {
                direction: Vec3::new(-0.3, -1.0, -0.5),
                color: Vec3::splat(0.8),
            },
            Light::Point {
                position: Vec3::new(2.0, 3.0, 4.0),
                color: Vec3::new(0.6, 0.5, 0.4),
                attenuation: [1.0, 0.05, 0.01],
            },
        ],
        materials: vec![Material::default()],
        textures: Vec::new(),
        objects: objects
            .into_iter()
            .enumerate()
            .map(|(i, (mesh, shading))| Object {
                name: format!("object{i}"),
                mesh,
                transform: DMat4::IDENTITY,
                shading,
            })
            .collect(),
        cull_backfaces: false,
    }
}

/// Largest colour difference allowed between the GPU and the CPU reference (float rounding in
/// shading: `pow`, `sqrt`, `normalize` differ by a few ulps between LLVM and Rust).
pub const COLOR_TOLERANCE: f32 = 2e-5;

/// Asserts two framebuffers agree: ids and primitive ids exactly, colour, depth and normal
/// within [`COLOR_TOLERANCE`] (relative for depth).
pub fn assert_framebuffers_match(gpu: &Framebuffer, cpu: &Framebuffer) {
    assert_eq!((gpu.width, gpu.height), (cpu.width, cpu.height));
    let prim_diff = gpu
        .prim
        .iter()
        .zip(&cpu.prim)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(prim_diff, 0, "prim differs on {prim_diff} pixels");
    assert_eq!(gpu.id, cpu.id, "object ids differ");
    for i in 0..gpu.len() {
        for c in 0..4 {
            let (g, r) = (gpu.color[i][c], cpu.color[i][c]);
            assert!(
                (g - r).abs() <= COLOR_TOLERANCE,
                "pixel {i} channel {c}: gpu {g} cpu {r}"
            );
        }
        let (g, r) = (gpu.depth[i], cpu.depth[i]);
        assert!(
            g == r || (g - r).abs() <= COLOR_TOLERANCE * r.abs().max(1.0),
            "pixel {i} depth: gpu {g} cpu {r}"
        );
        for c in 0..3 {
            let (g, r) = (gpu.normal[i][c], cpu.normal[i][c]);
            assert!(
                (g - r).abs() <= COLOR_TOLERANCE,
                "pixel {i} normal {c}: gpu {g} cpu {r}"
            );
        }
    }
}

/// About 60 large triangles stacked up to 100 layers deep over a 160x120 image, with two
/// coplanar triangles sharing an edge and an exact copy of one of them (equal depths: the
/// lower triangle index wins): the scene that catches over-culling in the tile pass.
#[must_use]
pub fn deep_stack_scene() -> Scene {
    let v = Vec3::new;
    let camera = perspective_camera(
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::ZERO,
        60.0,
        64,
        48,
        0.1,
        100.0,
    );

    let mut state = 0x9e37_79b9_u32;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        (state as f32 / u32::MAX as f32) * 2.0 - 1.0
    };
    let mut tris = Vec::new();
    for _ in 0..60 {
        let z = next() * 1.5 - 1.0;
        let c = v(next() * 1.2, next() * 0.9, z);
        let (r, tilt) = (1.0 + next().abs() * 2.5, next() * 0.8);
        let a = next() * std::f32::consts::PI;
        let corner = |k: f32| {
            let t = a + k * std::f32::consts::TAU / 3.0;
            c + v(r * t.cos(), r * t.sin(), tilt * t.cos())
        };
        tris.push([corner(0.0), corner(1.0), corner(2.0)]);
    }
    // Two coplanar triangles sharing an edge, and a copy of one of them (equal depths: the
    // lower triangle index wins).
    let q = [
        v(-3.0, -3.0, -0.2),
        v(3.0, -3.0, -0.2),
        v(3.0, 3.0, -0.2),
        v(-3.0, 3.0, -0.2),
    ];
    tris.push([q[0], q[1], q[2]]);
    tris.push([q[0], q[2], q[3]]);
    tris.push([q[0], q[1], q[2]]);
    scene_with(
        camera,
        160,
        120,
        vec![(triangle_soup(&tris), ShadingMode::Flat)],
    )
}
