//! Deformation inside the render batch (`vk::place`, `shaders/place/`) against the f32 CPU
//! twins (`imsynth_kernel::place` after `imsynth_kernel::deform::gpu::deform_vertices`): the
//! object-space vertices copied into the scene's arrays, deformed there, placed in the world,
//! and the face normals recomputed, in one batch on the buffers of one upload. Placement alone
//! is exact on positions (the same `precise` operations) and within 4 ulp on unit normals
//! (`sqrt` and the division are the driver's); with a deformation the deformation kernel's own
//! tolerance applies. Validation stays clean.

use glam::{DMat4, DQuat, DVec3};
use imsynth_kernel::deform::barr::{Bend, Taper, Twist};
use imsynth_kernel::deform::gpu::{deform_vertices, GpuStack};
use imsynth_kernel::deform::{Axis, ControlFunction, Deformation, Extension, ResolvedStack};
use imsynth_kernel::gpu_scene::layout::TriInfo;
use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::mesh::{sphere, subdivided_cube};
use imsynth_kernel::place::{place_faces, place_object, place_vertices};
use imsynth_kernel::scene::{Scene, ShadingMode};
use imsynth_tests::{
    assert_no_validation_messages, gpu_context, gpu_context_with, perspective_camera, scene_with,
};
use imsynth_vk::deform::{DeformInputs, DeformStage};
use imsynth_vk::place::{DeformedObjects, PlaceStage};
use imsynth_vk::Validation;
use imsynth_vk::{Batch, Context, SceneBuffers};

/// A ball, an undeformed slab and a bar, the first and last deformed, each with a transform
/// (rotation, non-uniform scale, translation) so that normals need the inverse transpose.
fn scene() -> Scene {
    let camera = perspective_camera(
        DVec3::new(2.2, 1.6, 2.8),
        DVec3::ZERO,
        40.0,
        64,
        48,
        0.5,
        20.0,
    );
    let ball = sphere(DVec3::ZERO, 0.7, 17, 24).expect("sphere");
    let slab = subdivided_cube(DVec3::ZERO, 1.0, 3, 3, 3).expect("cube");
    let bar = subdivided_cube(DVec3::ZERO, 1.0, 5, 5, 9).expect("cube");
    let mut s = scene_with(
        camera,
        64,
        48,
        vec![
            (ball, ShadingMode::Phong),
            (slab, ShadingMode::Flat),
            (bar, ShadingMode::Flat),
        ],
    );
    s.objects[0].transform = DMat4::from_scale_rotation_translation(
        DVec3::new(1.0, 0.6, 1.4),
        DQuat::from_rotation_x(0.4),
        DVec3::new(-0.5, 0.2, 0.0),
    );
    s.objects[1].transform = DMat4::from_translation(DVec3::new(0.0, -1.0, 0.0));
    s.objects[2].transform = DMat4::from_scale_rotation_translation(
        DVec3::new(0.5, 0.8, 1.6),
        DQuat::from_rotation_y(-0.9),
        DVec3::new(1.2, 0.0, -0.6),
    );
    s
}

/// The deformed objects of [`scene`] and their stacks, twisted by `k` radians per unit.
fn stacks(k: f64) -> Vec<(usize, ResolvedStack)> {
    let bend = ResolvedStack::composition(vec![
        Deformation::Taper(Taper {
            axis: Axis::Z,
            f: ControlFunction::linear(1.0, 0.3),
            g: ControlFunction::linear(1.0, -0.2),
        }),
        Deformation::Bend(Bend::new(-0.8, 0.8, 0.0, 0.6)),
    ])
    .expect("valid stack");
    let twist = ResolvedStack::composition(vec![Deformation::Twist(Twist {
        axis: Axis::Z,
        f: ControlFunction::linear(0.0, k),
    })])
    .expect("valid stack");
    vec![(0, bend), (2, twist)]
}

/// The world arrays one frame leaves in the scene buffers, and the non-finite flags.
struct Placed {
    positions: Vec<f32>,
    normals: Vec<f32>,
    tris: Vec<TriInfo>,
    non_finite: Vec<Option<u32>>,
}

/// The records of each job's stack in one `GpuStack` (or none, for placement alone).
fn encode(jobs: &[(usize, ResolvedStack)], deform: bool) -> (GpuStack, Vec<std::ops::Range<u32>>) {
    let mut gpu = GpuStack::default();
    let records = jobs
        .iter()
        .map(|(_, s)| {
            if deform {
                gpu.push(s).expect("encodable")
            } else {
                0..0
            }
        })
        .collect();
    (gpu, records)
}

/// The CPU twins over `scene`'s prepared arrays.
fn twin(scene: &Scene, jobs: &[(usize, ResolvedStack)], deform: bool) -> Placed {
    let p = prepare(scene).expect("prepare");
    let (gpu, records) = encode(jobs, deform);
    let (mut positions, mut normals, mut tris) = (p.positions, p.normals, p.tris);
    let mut non_finite = Vec::new();
    let placements: Vec<_> = jobs
        .iter()
        .map(|(i, _)| place_object(scene, *i).expect("placement"))
        .collect();
    for (((i, _), o), r) in jobs.iter().zip(&placements).zip(&records) {
        let span = 3 * o.first_vertex as usize..3 * (o.first_vertex + o.vertex_count) as usize;
        let mesh = &scene.objects[*i].mesh;
        let mut q: Vec<f32> = mesh.positions.iter().flat_map(|v| v.to_array()).collect();
        let mut m: Vec<f32> = mesh.normals.iter().flat_map(|v| v.to_array()).collect();
        deform_vertices(&gpu, r.clone(), &mut q, &mut m);
        positions[span.clone()].copy_from_slice(&q);
        normals[span].copy_from_slice(&m);
        non_finite.push(place_vertices(o, &mut positions, &mut normals));
    }
    for o in &placements {
        place_faces(o, &positions, &p.indices, &mut tris);
    }
    Placed {
        positions,
        normals,
        tris,
        non_finite,
    }
}

/// The GPU path: one upload, then one batch per frame (each `jobs` list a frame's stacks of
/// the same objects), returning what every frame left.
fn gpu(ctx: &Context, scene: &Scene, frames: &[(&[(usize, ResolvedStack)], bool)]) -> Vec<Placed> {
    let p = prepare(scene).expect("prepare");
    let buffers = SceneBuffers::upload(ctx, &p).expect("upload");
    let (deform, place) = (
        DeformStage::new(ctx).expect("deformation pipelines"),
        PlaceStage::new(ctx).expect("placement pipelines"),
    );
    let objects: Vec<_> = frames[0]
        .0
        .iter()
        .map(|(i, _)| {
            (
                place_object(scene, *i).expect("placement"),
                &scene.objects[*i].mesh,
            )
        })
        .collect();
    let deformed = DeformedObjects::upload(ctx, &objects).expect("upload deformed objects");
    frames
        .iter()
        .map(|(jobs, d)| {
            let (stack, records) = encode(jobs, *d);
            let inputs = DeformInputs::new(ctx, &stack).expect("records");
            let mut batch = Batch::new(ctx, "place test").expect("batch");
            deformed
                .record(&mut batch, (&deform, &place), &inputs, &records, &buffers)
                .expect("record");
            batch.submit().expect("submit");
            Placed {
                positions: buffers
                    .positions
                    .read(p.positions.len())
                    .expect("positions"),
                normals: buffers.normals.read(p.normals.len()).expect("normals"),
                tris: buffers.tris.read(p.tris.len()).expect("tris"),
                non_finite: deformed.non_finite().expect("flags"),
            }
        })
        .collect()
}

/// The largest `|a - b| / max(1, |b|)`.
fn max_error(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f32::max)
}

fn face_normals(t: &[TriInfo]) -> Vec<f32> {
    t.iter().flat_map(|t| t.face_normal).collect()
}

#[test]
fn placement_alone_matches_the_twin() {
    let ctx = gpu_context();
    let s = scene();
    let jobs = stacks(1.2);
    let cpu = twin(&s, &jobs, false);
    let gpu = gpu(&ctx, &s, &[(&jobs, false)]).remove(0);
    assert_eq!(gpu.positions, cpu.positions, "positions are exact");
    let ulp4 = 4.0 * f32::EPSILON;
    assert!(max_error(&gpu.normals, &cpu.normals) <= ulp4);
    assert!(max_error(&face_normals(&gpu.tris), &face_normals(&cpu.tris)) <= ulp4);
    for (g, c) in gpu.tris.iter().zip(&cpu.tris) {
        assert_eq!(
            (g.material, g.object, g.shading),
            (c.material, c.object, c.shading)
        );
    }
    // Placed, the undeformed vertices are prepare's (f64) world arrays up to f32 rounding; the
    // slab, not deformed, is untouched.
    let reference = prepare(&s).expect("prepare");
    assert!(max_error(&gpu.positions, &reference.positions) <= 4e-6);
    assert!(max_error(&gpu.normals, &reference.normals) <= 1e-6);
    let slab = place_object(&s, 1).expect("placement");
    let span = 3 * slab.first_vertex as usize..3 * (slab.first_vertex + slab.vertex_count) as usize;
    assert_eq!(gpu.positions[span.clone()], reference.positions[span]);
    assert_eq!(gpu.non_finite, vec![None, None]);
    assert_no_validation_messages(&ctx);
}

#[test]
fn deformation_and_placement_in_one_batch_match_the_twin_frame_after_frame() {
    let ctx = gpu_context();
    let s = scene();
    let (a, b) = (stacks(1.2), stacks(-0.7));
    let frames = gpu(&ctx, &s, &[(&a, true), (&b, true), (&a, true)]);
    for (frame, jobs) in frames.iter().zip([&a, &b, &a]) {
        let cpu = twin(&s, jobs, true);
        // The deformation kernel's tolerance (its sin, cos and atan are the driver's).
        assert!(max_error(&frame.positions, &cpu.positions) <= 1e-5);
        assert!(max_error(&frame.normals, &cpu.normals) <= 1e-5);
        // Face normals of triangles about 0.1 across: the positions' error over an edge.
        assert!(max_error(&face_normals(&frame.tris), &face_normals(&cpu.tris)) <= 1e-3);
        assert_eq!(frame.non_finite, vec![None, None]);
    }
    // Each frame starts again from the undeformed vertices: the third frame is the first.
    assert_eq!(frames[2].positions, frames[0].positions);
    assert_eq!(frames[2].normals, frames[0].normals);
    assert_eq!(face_normals(&frames[2].tris), face_normals(&frames[0].tris));
    assert_ne!(frames[1].positions, frames[0].positions);
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_non_finite_deformed_position_is_flagged_at_its_first_vertex() {
    let ctx = gpu_context();
    let s = scene();
    // Two tapers f(z) = 1 + 1e30 z on [0, 1], clamped to f(0) = 1 below: vertices with z > 0
    // overflow f32 (x 1e30 1e30 z^2), those with z <= 0 are only placed. The slab's first
    // vertices lie at z = -0.5, so the first overflowing index is a later one, and the GPU must
    // find that same vertex.
    let huge = || {
        Deformation::Taper(Taper {
            axis: Axis::Z,
            f: ControlFunction::linear(1.0, 1e30).on(0.0, 1.0, Extension::Clamp),
            g: ControlFunction::constant(1.0),
        })
    };
    let overflow = ResolvedStack::composition(vec![huge(), huge()]).expect("valid");
    let mut jobs = stacks(1.2);
    jobs[1].1 = overflow;
    let cpu = twin(&s, &jobs, true);
    let first = cpu.non_finite[1].expect("the twin overflows");
    assert!(
        first > 0,
        "the first overflowing vertex is a later one, not {first}"
    );
    let mesh = &s.objects[2].mesh;
    assert!(mesh.positions[first as usize].z > 0.0);
    assert!(mesh.positions[..first as usize].iter().all(|p| p.z <= 0.0));
    let gpu = gpu(&ctx, &s, &[(&jobs, true)]).remove(0);
    assert_eq!(gpu.non_finite, vec![None, Some(first)]);
    assert_no_validation_messages(&ctx);
}

#[test]
fn a_position_placed_past_the_coordinate_range_is_flagged_like_a_non_finite_one() {
    // A taper of slope 1e10 leaves the slab finite (about 1e9 across) but past 2^24
    // (docs/scene-format.md, "Accepted ranges"): GPU and twin flag the same first vertex.
    let ctx = gpu_context();
    let s = scene();
    let far = Deformation::Taper(Taper {
        axis: Axis::Z,
        f: ControlFunction::linear(1.0, 1e10),
        g: ControlFunction::constant(1.0),
    });
    let mut jobs = stacks(1.2);
    jobs[1].1 = ResolvedStack::composition(vec![far]).expect("valid");
    let cpu = twin(&s, &jobs, true);
    assert!(cpu.positions.iter().all(|x| x.is_finite()));
    let first = cpu.non_finite[1].expect("the twin flags the slab");
    let gpu = gpu(&ctx, &s, &[(&jobs, true)]).remove(0);
    assert_eq!(gpu.non_finite, vec![None, Some(first)]);
    assert_no_validation_messages(&ctx);
}

#[test]
fn deformation_and_placement_are_clean_under_gpu_assisted_validation() {
    // Every buffer access of the deformation and both placement kernels bounds-checked.
    let ctx = gpu_context_with(Validation::GpuAssisted);
    let s = scene();
    let jobs = stacks(1.2);
    let cpu = twin(&s, &jobs, true);
    let gpu = gpu(&ctx, &s, &[(&jobs, true)]).remove(0);
    assert!(max_error(&gpu.positions, &cpu.positions) <= 1e-5);
    assert_eq!(gpu.non_finite, vec![None, None]);
    assert_no_validation_messages(&ctx);
}
