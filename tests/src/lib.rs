//! Shared helpers for the cross-crate tests: a GPU context with validation on that fails loudly
//! when no Vulkan device exists, the zero-validation-messages assertion, and comparisons that
//! cannot be fooled by NaN ([`max_abs_diff`], [`assert_framebuffer_finite`]).

pub mod brute_force;
pub mod fill_rule;

use std::time::Duration;

use imsynth_vk::{Context, ContextOptions, Validation};

/// Fence-wait limit of test contexts when `IMSYNTH_TIMEOUT_S` is unset. The library's default
/// (60 s) is meant for renders; in tests the first dispatch of each pipeline also pays for
/// lavapipe's shader compilation (LLVM runs at the first dispatch, not at pipeline creation),
/// which on a cold Mesa shader cache took over 60 s for one submit of the deformation tests
/// (issue 19, item 10). The limit stays finite, so a hang still fails.
pub const TEST_TIMEOUT: Duration = Duration::from_secs(600);

/// Creates a context with `validation` (never `Off`: tests always validate). Honours
/// `IMSYNTH_DEVICE` and `IMSYNTH_TIMEOUT_S` (default [`TEST_TIMEOUT`]). Panics with the reason
/// when no device is usable: a GPU test must never pass quietly without one.
#[must_use]
pub fn gpu_context_with(validation: Validation) -> Context {
    assert_ne!(
        validation,
        Validation::Off,
        "tests always run with validation"
    );
    let from_env =
        ContextOptions::from_env().unwrap_or_else(|e| panic!("bad GPU test environment: {e}"));
    let timeout = if std::env::var_os("IMSYNTH_TIMEOUT_S").is_some() {
        from_env.timeout
    } else {
        TEST_TIMEOUT
    };
    let options = ContextOptions {
        validation,
        device: from_env.device,
        timeout,
        surface_extensions: Vec::new(),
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
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::mesh::Mesh;
use imsynth_kernel::projection::perspective_fov;
use imsynth_kernel::reference_frame::look_at;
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

/// Two values that a comparison cannot order: a NaN on either side, or a NaN difference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NanInComparison {
    /// Position of the pair in the compared sequences.
    pub index: usize,
    /// The first sequence's value.
    pub a: f32,
    /// The second sequence's value.
    pub b: f32,
}

impl std::fmt::Display for NanInComparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "NaN in a comparison at index {}: {} against {}",
            self.index, self.a, self.b
        )
    }
}

impl std::error::Error for NanInComparison {}

/// The largest `|a[i] - b[i]|` over two sequences of equal length (panics otherwise), where
/// equal values differ by 0 (so `+inf` against `+inf` is no difference), and an error at the
/// first pair holding a NaN or whose difference is NaN (`+inf` against `-inf` is `inf`).
///
/// This replaces `fold(0.0, f32::max)`: `f32::max` returns its other argument when one is NaN,
/// so a NaN pixel vanished from the maximum and the GPU == CPU test it guarded passed (issue
/// 19). An empty pair of sequences gives 0.
///
/// # Errors
/// [`NanInComparison`] naming the first pair that cannot be compared.
pub fn max_abs_diff(
    a: impl IntoIterator<Item = f32>,
    b: impl IntoIterator<Item = f32>,
) -> Result<f32, NanInComparison> {
    let mut a = a.into_iter();
    let mut b = b.into_iter();
    let mut worst = 0.0_f32;
    let mut index = 0;
    loop {
        match (a.next(), b.next()) {
            (None, None) => return Ok(worst),
            (Some(x), Some(y)) => {
                let d = if x == y { 0.0 } else { (x - y).abs() };
                if d.is_nan() {
                    return Err(NanInComparison { index, a: x, b: y });
                }
                if d > worst {
                    worst = d;
                }
            }
            _ => panic!("max_abs_diff: the sequences differ in length (index {index})"),
        }
        index += 1;
    }
}

/// The largest of `values`, NaN when any is NaN (`f32::max` and `fold(0.0, f32::max)` would
/// drop it), `-inf` for none.
#[must_use]
pub fn max_or_nan(values: impl IntoIterator<Item = f32>) -> f32 {
    values.into_iter().fold(f32::NEG_INFINITY, |m, v| {
        if v.is_nan() || m.is_nan() {
            f32::NAN
        } else {
            m.max(v)
        }
    })
}

/// Asserts every channel of `fb` holds a value a renderer may write: colour and normal finite
/// everywhere, depth finite where a primitive is visible and `+inf` where none is (DESIGN §7).
/// Depth may be negative: a parallel camera's view box (ViewBox::cube) reaches behind the
/// view-space origin.
pub fn assert_framebuffer_finite(what: &str, fb: &Framebuffer) {
    assert_eq!(
        fb.len(),
        fb.width as usize * fb.height as usize,
        "{what}: size"
    );
    for i in 0..fb.len() {
        assert!(
            fb.color[i].iter().all(|c| c.is_finite()),
            "{what}: pixel {i} colour {:?} is not finite",
            fb.color[i]
        );
        assert!(
            fb.normal[i].iter().all(|c| c.is_finite()),
            "{what}: pixel {i} normal {:?} is not finite",
            fb.normal[i]
        );
        let z = fb.depth[i];
        if fb.prim[i] == 0 {
            assert_eq!(
                z,
                f32::INFINITY,
                "{what}: pixel {i} shows nothing at depth {z}"
            );
        } else {
            assert!(
                z.is_finite(),
                "{what}: pixel {i} shows primitive {} at depth {z}",
                fb.prim[i]
            );
        }
    }
}

/// Largest colour difference allowed between the GPU and the CPU reference (float rounding in
/// shading: `pow`, `sqrt`, `normalize` differ by a few ulps between LLVM and Rust).
pub const COLOR_TOLERANCE: f32 = 2e-5;

/// Asserts two framebuffers agree: ids and primitive ids exactly, colour, depth and normal
/// within [`COLOR_TOLERANCE`] (relative for depth).
pub fn assert_framebuffers_match(gpu: &Framebuffer, cpu: &Framebuffer) {
    assert_eq!((gpu.width, gpu.height), (cpu.width, cpu.height));
    assert_framebuffer_finite("GPU", gpu);
    assert_framebuffer_finite("CPU", cpu);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_abs_diff_never_hides_a_nan() {
        assert_eq!(max_abs_diff([1.0, 2.0, 3.0], [1.5, 2.0, 0.0]), Ok(3.0));
        assert_eq!(max_abs_diff([], []), Ok(0.0));
        // The pattern it replaces loses the NaN: f32::max(NaN, x) = x.
        assert_eq!([0.5_f32, f32::NAN].into_iter().fold(0.0, f32::max), 0.5);
        for (a, b, index) in [
            ([0.0, f32::NAN], [0.0, 1.0], 1),
            ([f32::NAN, 0.0], [f32::NAN, 0.0], 0),
            ([0.0, f32::INFINITY], [0.0, f32::NEG_INFINITY], 2),
        ] {
            match max_abs_diff(a, b) {
                Err(e) => assert_eq!(e.index, index, "{e}"),
                Ok(d) if index == 2 => assert_eq!(d, f32::INFINITY),
                Ok(d) => panic!("{a:?} against {b:?} gave {d}"),
            }
        }
        assert_eq!(
            max_abs_diff([f32::INFINITY, 1.0], [f32::INFINITY, 1.0]),
            Ok(0.0),
            "equal infinities (background depth) do not differ"
        );
    }

    #[test]
    fn max_or_nan_keeps_the_nan() {
        assert_eq!(max_or_nan([1.0, 3.0, 2.0]), 3.0);
        assert_eq!(max_or_nan([]), f32::NEG_INFINITY);
        assert!(max_or_nan([1.0, f32::NAN, 2.0]).is_nan());
        assert!(max_or_nan([f32::NAN]).is_nan());
    }

    #[test]
    #[should_panic(expected = "differ in length")]
    fn max_abs_diff_refuses_sequences_of_different_lengths() {
        let _ = max_abs_diff([1.0], [1.0, 2.0]);
    }

    #[test]
    #[should_panic(expected = "colour [NaN")]
    fn a_nan_colour_fails_the_finite_check() {
        let mut fb = Framebuffer::new(2, 1, [0.0; 4]);
        fb.color[1][0] = f32::NAN;
        assert_framebuffer_finite("test", &fb);
    }
}
