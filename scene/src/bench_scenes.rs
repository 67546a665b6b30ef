//! Built-in benchmark scenes of `imsynth profile`, the same on every machine: `small` (about
//! one million triangles of about two pixels each at 1920x1080, a finely tessellated sphere)
//! and `large` (a few hundred overlapping triangles each covering a large part of the
//! screen); and the deformation `imsynth profile deform` applies ([`bench_deformation`]).

use glam::{DMat4, DVec3, Vec2, Vec3};
use imsynth_kernel::deform::barr::{Taper, Twist};
use imsynth_kernel::deform::control::ControlFunction;
use imsynth_kernel::deform::gpu::GpuStack;
use imsynth_kernel::deform::{Axis, DeformError, Deformation, ResolvedStack};
use imsynth_kernel::mesh::{sphere, Mesh};
use imsynth_kernel::projection::perspective_fov;
use imsynth_kernel::reference_frame::look_at;
use imsynth_kernel::scene::{Camera, Object, Scene};
use imsynth_kernel::scene::{Light, Material, ShadingMode};

/// Names accepted by [`bench_scene`].
pub const NAMES: [&str; 2] = ["small", "large"];

fn camera(width: u32, height: u32) -> Camera {
    let view = look_at(DVec3::new(0.0, 0.0, 2.8), DVec3::ZERO, DVec3::Y)
        .map(|t| t.matrix())
        .unwrap_or(DMat4::IDENTITY);
    let projection = perspective_fov(
        45f64.to_radians(),
        f64::from(width) / f64::from(height),
        0.1,
        100.0,
    )
    .unwrap_or(DMat4::IDENTITY);
    Camera {
        view,
        projection,
        parallel: false,
    }
}

fn scene(mesh: Mesh) -> Scene {
    let (width, height) = (1920, 1080);
    Scene {
        width,
        height,
        background: [0.05, 0.05, 0.08, 1.0],
        camera: camera(width, height),
        ambient: Vec3::splat(0.15),
        lights: vec![Light::Directional {
            direction: Vec3::new(-0.4, -0.7, -0.6),
            color: Vec3::splat(0.9),
        }],
        materials: vec![Material::default()],
        textures: Vec::new(),
        objects: vec![Object {
            name: "bench".into(),
            mesh,
            transform: DMat4::IDENTITY,
            shading: ShadingMode::Phong,
        }],
        cull_backfaces: false,
    }
}

/// Deterministic xorshift32 in [0, 1).
fn uniform(state: &mut u32) -> f32 {
    *state ^= *state << 13;
    *state ^= *state >> 17;
    *state ^= *state << 5;
    (*state >> 8) as f32 / (1u32 << 24) as f32
}

/// `count` large triangles scattered in depth in front of the camera.
#[must_use]
pub fn large_triangles(count: usize) -> Mesh {
    let mut state = 0x9e37_79b9_u32;
    let mut mesh = Mesh::default();
    for t in 0..count {
        let z = -2.0 * uniform(&mut state);
        let c = Vec3::new(
            uniform(&mut state) * 2.0 - 1.0,
            uniform(&mut state) * 1.2 - 0.6,
            z,
        );
        let r = 0.8 + 0.8 * uniform(&mut state);
        let a0 = uniform(&mut state) * std::f32::consts::TAU;
        for k in 0..3 {
            let a = a0 + k as f32 * std::f32::consts::TAU / 3.0;
            mesh.positions
                .push(c + Vec3::new(r * a.cos(), r * a.sin(), 0.1 * (k as f32 - 1.0)));
            mesh.normals.push(Vec3::Z);
            mesh.uvs.push(Vec2::ZERO);
        }
        let b = 3 * t as u32;
        mesh.triangles.push([b, b + 1, b + 2]);
        mesh.materials.push(0);
    }
    mesh
}

/// The named benchmark scene, or `None` for an unknown name.
#[must_use]
pub fn bench_scene(name: &str) -> Option<Scene> {
    match name {
        // 708 x 708 sphere: 2 * 706 * 708 + ... about 1.0 M triangles.
        "small" => sphere(DVec3::ZERO, 1.0, 708, 708).ok().map(scene),
        "large" => Some(scene(large_triangles(300))),
        _ => None,
    }
}

/// The deformation of `imsynth profile deform`: a twist about y by `theta = y` radians
/// (course V.3.2.2), then a taper along y with both ratios `1 - 0.2 y` (course V.3.2.1),
/// composed (every step actualized), encoded for the GPU.
///
/// # Errors
/// None in practice (the numbers are fixed); the encoder's error otherwise.
pub fn bench_deformation() -> Result<GpuStack, DeformError> {
    let ratio = ControlFunction::linear(1.0, -0.2);
    let stack = ResolvedStack::composition(vec![
        Deformation::Twist(Twist {
            axis: Axis::Y,
            f: ControlFunction::linear(0.0, 1.0),
        }),
        Deformation::Taper(Taper {
            axis: Axis::Y,
            f: ratio.clone(),
            g: ratio,
        }),
    ])?;
    GpuStack::new(&stack)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_scenes_have_the_announced_sizes() {
        let triangles = |name| {
            bench_scene(name)
                .unwrap()
                .objects
                .iter()
                .map(|o| o.mesh.triangles.len())
                .sum::<usize>()
        };
        let small = triangles("small");
        assert!((900_000..1_100_000).contains(&small), "{small}");
        assert_eq!(triangles("large"), 300);
        assert!(bench_scene("medium").is_none());
        for name in NAMES {
            assert!(bench_scene(name).unwrap().validate().is_ok(), "{name}");
        }
    }

    #[test]
    fn large_triangles_cover_most_of_the_screen() {
        let scene = bench_scene("large").unwrap();
        let fb = imsynth_kernel::zbuffer::render(&scene).unwrap();
        let covered = fb.id.iter().filter(|&&id| id != 0).count();
        assert!(covered * 2 > fb.len(), "{covered} of {} pixels", fb.len());
    }

    #[test]
    fn bench_deformation_encodes_two_records() {
        assert_eq!(bench_deformation().unwrap().records.len(), 2);
    }
}
