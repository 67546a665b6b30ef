//! Scenes, cameras and random meshes for the line-drawing tests.

use glam::{DMat4, DQuat, DVec3, Vec3};

use super::classify::classify;
use super::virtual_light::LineConfig;
use super::{world_position, Frame, LineDrawing};
use crate::mesh::{sphere, subdivided_cube, torus, Mesh};
use crate::projection::{orthographic, perspective_fov};
use crate::reference_frame::look_at;
use crate::scene::{Camera, Object, Scene};
use crate::scene::{Light, Material, ShadingMode};

/// A deterministic generator of values in `[0, 1)` (a linear congruential generator).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1_u64 << 53) as f64
    }

    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    pub fn unit(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

/// A perspective camera at `eye` looking at `target` (60 degree field of view).
pub fn perspective(eye: DVec3, target: DVec3, width: u32, height: u32) -> Camera {
    let up = if (eye - target).cross(DVec3::Y).length() < 1e-6 {
        DVec3::Z
    } else {
        DVec3::Y
    };
    Camera {
        view: look_at(eye, target, up).expect("camera").matrix(),
        projection: perspective_fov(
            60_f64.to_radians(),
            f64::from(width) / f64::from(height),
            0.1,
            100.0,
        )
        .expect("perspective"),
        parallel: false,
    }
}

/// An orthographic camera at `eye` looking at `target`, showing `half` units each way.
pub fn parallel(eye: DVec3, target: DVec3, half: f64) -> Camera {
    Camera {
        view: look_at(eye, target, DVec3::Y).expect("camera").matrix(),
        projection: orthographic(-half, half, -half, half, 0.1, 100.0).expect("ortho"),
        parallel: true,
    }
}

/// A scene of meshes placed by their transforms.
pub fn scene(objects: Vec<(Mesh, DMat4)>, camera: Camera, width: u32, height: u32) -> Scene {
    Scene {
        width,
        height,
        background: [1.0, 1.0, 1.0, 1.0],
        camera,
        ambient: Vec3::splat(0.2),
        lights: vec![Light::Directional {
            direction: Vec3::new(-0.4, -1.0, -0.6),
            color: Vec3::splat(0.8),
        }],
        materials: vec![Material::default()],
        textures: Vec::new(),
        objects: objects
            .into_iter()
            .enumerate()
            .map(|(i, (mut mesh, transform))| {
                mesh.materials = vec![0; mesh.triangles.len()];
                Object {
                    name: format!("object{i}"),
                    mesh,
                    transform,
                    shading: ShadingMode::Gouraud,
                }
            })
            .collect(),
        cull_backfaces: false,
    }
}

/// `mesh` with every position moved radially by a smooth random bump (a function of the
/// position, so welded copies stay together).
pub fn bumpy(mesh: &Mesh, rng: &mut Lcg, amount: f64) -> Mesh {
    let k = rng.unit() * rng.range(1.0, 3.0);
    let phase = rng.range(0.0, 6.0);
    let mut out = mesh.clone();
    for p in &mut out.positions {
        let q = p.as_dvec3();
        let f = 1.0 + amount * (k.dot(q) + phase).sin();
        *p = (q * f).as_vec3();
    }
    out
}

/// A random height field on `[-1, 1]^2` (`n x n` quads, heights from a few sines): an open
/// surface with convex and concave creases, counter-clockwise seen from +y.
pub fn height_field(n: u32, rng: &mut Lcg, amplitude: f64) -> Mesh {
    let waves: Vec<(f64, f64, f64)> = (0..3)
        .map(|_| {
            (
                rng.range(-3.0, 3.0),
                rng.range(-3.0, 3.0),
                rng.range(0.0, 6.0),
            )
        })
        .collect();
    let mut mesh = Mesh::default();
    for j in 0..=n {
        for i in 0..=n {
            let x = -1.0 + 2.0 * f64::from(i) / f64::from(n);
            let z = -1.0 + 2.0 * f64::from(j) / f64::from(n);
            let y: f64 = waves
                .iter()
                .map(|(a, b, c)| (a * x + b * z + c).sin())
                .sum::<f64>()
                * amplitude
                + amplitude * rng.range(-0.3, 0.3);
            mesh.positions.push(DVec3::new(x, y, z).as_vec3());
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            mesh.triangles.push([a, d, c]);
            mesh.triangles.push([a, c, b]);
        }
    }
    mesh.normals = vec![Vec3::Y; mesh.positions.len()];
    mesh.uvs = vec![glam::Vec2::ZERO; mesh.positions.len()];
    mesh.materials = vec![0; mesh.triangles.len()];
    mesh
}

/// Unnormalised face normal in `f64` of world corners.
pub fn normal64(p: [DVec3; 3]) -> DVec3 {
    (p[1] - p[0]).cross(p[2] - p[0])
}

/// World corners of global face `f`.
pub fn corners(drawing: &LineDrawing, frame: &Frame, f: u32) -> [DVec3; 3] {
    drawing.faces()[f as usize]
        .v
        .map(|v| world_position(frame, v).as_dvec3())
}

/// A random rotation and a small translation.
pub fn random_rigid(rng: &mut Lcg) -> DMat4 {
    DMat4::from_rotation_translation(
        DQuat::from_axis_angle(rng.unit(), rng.range(0.0, 6.0)),
        rng.unit() * 0.3,
    )
}

/// The drawing, frame and classification words of `scene`.
pub fn classified(
    scene: &Scene,
    configs: &[LineConfig],
) -> (LineDrawing, Frame, Vec<u32>, Vec<u32>) {
    let drawing = LineDrawing::new(scene, configs).expect("drawing");
    let frame = drawing.frame(scene).expect("frame");
    let (edges, faces) = classify(&drawing.classify_inputs(&frame));
    (drawing, frame, edges, faces)
}

/// A bumpy sphere, torus or box (by `case`).
pub fn random_closed_mesh(case: usize, rng: &mut Lcg) -> Mesh {
    let base = match case % 3 {
        0 => sphere(DVec3::ZERO, 1.0, 12, 18).expect("sphere"),
        1 => torus(DVec3::ZERO, 0.6, 1.4, 20, 10).expect("torus"),
        _ => subdivided_cube(DVec3::ZERO, 1.6, 4, 5, 3).expect("cube"),
    };
    bumpy(&base, rng, 0.12)
}
