//! Deformed objects rendered (issue 5): the GPU deformation kernel runs before the compute
//! z-buffer, and the picture is checked against the same shape tessellated directly (a twisted
//! box with closed-form positions and normals) and against the CPU path (f64 reference
//! deformation, CPU z-buffer), deformed with a read-back and inside the render's own batch.

use glam::{DVec3, Vec3};
use imsynth_kernel::deform::barr::{Bend, Taper, Twist};
use imsynth_kernel::deform::{Axis, ControlFunction, Deformation, ResolvedStack};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::mesh::{sphere, subdivided_cube, Mesh};
use imsynth_kernel::scene::Scene;
use imsynth_kernel::scene::ShadingMode;
use imsynth_kernel::deform::gpu::GpuStack;
use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::place::place_object;
use imsynth_tests::{
    assert_framebuffer_finite, assert_no_validation_messages, gpu_context, max_abs_diff,
    perspective_camera, scene_with,
};
use imsynth_vk::deform::{DeformInputs, DeformStage};
use imsynth_vk::place::{DeformedObjects, PlaceStage};
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::SceneBuffers;

const WIDTH: u32 = 160;
const HEIGHT: u32 = 120;
/// Twist rate (radians per unit of z).
const K: f64 = 1.2;

fn twisted_box_stack() -> ResolvedStack {
    ResolvedStack::composition(vec![Deformation::Twist(Twist {
        axis: Axis::Z,
        f: ControlFunction::linear(0.0, K),
    })])
    .expect("valid stack")
}

/// A box of 0.8 x 0.8 x 1.6 centred at the origin, long along z (the twist axis).
fn tall_box() -> Mesh {
    let mut m = subdivided_cube(DVec3::ZERO, 1.0, 9, 9, 25).expect("valid cube");
    for p in &mut m.positions {
        *p *= Vec3::new(0.8, 0.8, 1.6);
    }
    m
}

/// The twisted box tessellated directly: every vertex twisted by the closed form
/// `(x cos kz - y sin kz, x sin kz + y cos kz, z)` in f64, and its normal the cross product of
/// the twisted tangents (closed-form partial derivatives), independent of the kernel's
/// Jacobians.
fn directly_twisted(m: &Mesh) -> Mesh {
    let mut out = m.clone();
    for (i, (p, n0)) in m.positions.iter().zip(&m.normals).enumerate() {
        let (p, n0) = (p.as_dvec3(), n0.as_dvec3());
        let (s, c) = (K * p.z).sin_cos();
        out.positions[i] = DVec3::new(p.x * c - p.y * s, p.x * s + p.y * c, p.z).as_vec3();
        let d = |v: DVec3| {
            DVec3::new(v.x * c - v.y * s, v.x * s + v.y * c, v.z)
                + v.z * K * DVec3::new(-p.x * s - p.y * c, p.x * c - p.y * s, 0.0)
        };
        // Box vertices on edges carry averaged normals; tangents perpendicular to them.
        let t1 = n0.any_orthonormal_vector();
        out.normals[i] = d(t1).cross(d(n0.cross(t1))).normalize().as_vec3();
    }
    out
}

fn scene_of(meshes: Vec<Mesh>) -> Scene {
    let camera = perspective_camera(
        DVec3::new(2.2, 1.6, 2.8),
        DVec3::ZERO,
        40.0,
        WIDTH,
        HEIGHT,
        0.5,
        20.0,
    );
    scene_with(
        camera,
        WIDTH,
        HEIGHT,
        meshes
            .into_iter()
            .map(|m| (m, ShadingMode::Phong))
            .collect(),
    )
}

/// Share of pixels whose object id differs, and the largest and mean colour difference over
/// the pixels where both show the same triangle.
fn compare(a: &Framebuffer, b: &Framebuffer) -> (f64, f32, f64) {
    assert_framebuffer_finite("first", a);
    assert_framebuffer_finite("second", b);
    let n = a.id.len();
    let id_diff = a.id.iter().zip(&b.id).filter(|(x, y)| x != y).count();
    let (mut max, mut sum, mut count) = (0.0_f32, 0.0_f64, 0_usize);
    for i in 0..n {
        if a.prim[i] == b.prim[i] && a.prim[i] != 0 {
            let d = max_abs_diff(a.color[i][..3].to_vec(), b.color[i][..3].to_vec())
                .unwrap_or_else(|e| panic!("pixel {i} colour: {e}"));
            max = max.max(d);
            for c in 0..3 {
                sum += f64::from((a.color[i][c] - b.color[i][c]).abs());
            }
            count += 3;
        }
    }
    (id_diff as f64 / n as f64, max, sum / count.max(1) as f64)
}

/// Asserts that at most `id_share` of the pixels differ in object id and that, where both show
/// the same triangle, colours agree to `1e-4` (mean `1e-6`): f32 rounding, not shading.
fn assert_close(a: &Framebuffer, b: &Framebuffer, id_share: f64) {
    let (ids, max, mean) = compare(a, b);
    assert!(
        ids <= id_share,
        "{:.4}% of pixels differ in id",
        ids * 100.0
    );
    assert!(
        max < 1e-4 && mean < 1e-6,
        "colour differs: max {max}, mean {mean}"
    );
}

#[test]
fn twisted_box_renders_like_the_directly_tessellated_twist() {
    let ctx = gpu_context();
    let stage = DeformStage::new(&ctx).expect("deformation pipelines");
    let zbuffer = ZBuffer::new(&ctx).expect("z-buffer pipelines");
    let stack = twisted_box_stack();
    let original = tall_box();
    let (deformed, timings) = stage
        .deform_meshes(&[(&original, &stack)])
        .expect("GPU deformation");
    assert_eq!(timings.len(), 1, "one dispatch");
    let render = |m: Mesh| {
        zbuffer
            .render(&scene_of(vec![m]))
            .expect("render")
            .framebuffer
    };
    let via_kernel = render(deformed[0].clone());
    // Same input, same output: deforming and rendering again gives the same bits.
    let (again, _) = stage
        .deform_meshes(&[(&original, &stack)])
        .expect("GPU deformation");
    assert_eq!(again[0], deformed[0], "the deformation is deterministic");
    let second = render(again[0].clone());
    assert!(
        second.color == via_kernel.color
            && second.depth == via_kernel.depth
            && second.prim == via_kernel.prim,
        "the deformed render is deterministic"
    );
    let direct = render(directly_twisted(&original));
    let covered = via_kernel.id.iter().filter(|&&i| i != 0).count();
    assert!(covered > 2000, "the box covers only {covered} pixels");
    assert_close(&via_kernel, &direct, 1e-3);

    // The same twisted positions with the undeformed normals shade visibly differently, so the
    // comparison above does check the normals.
    let mut wrong = deformed[0].clone();
    wrong.normals.clone_from(&original.normals);
    let (_, max_wrong, _) = compare(&render(wrong), &direct);
    assert!(max_wrong > 0.05, "normals barely matter: {max_wrong}");
    assert_no_validation_messages(&ctx);
}

/// A bent, tapered ball and a twisted bar, and their stacks.
fn ball_and_bar() -> (Vec<Mesh>, Vec<ResolvedStack>) {
    let ball = sphere(DVec3::new(0.0, 0.0, 0.0), 0.7, 33, 48).expect("valid sphere");
    let bend = ResolvedStack::composition(vec![
        Deformation::Taper(Taper {
            axis: Axis::Z,
            f: ControlFunction::linear(1.0, 0.3),
            g: ControlFunction::linear(1.0, -0.2),
        }),
        Deformation::Bend(Bend::new(-0.8, 0.8, 0.0, 0.6)),
    ])
    .expect("valid stack");
    (vec![ball, tall_box()], vec![bend, twisted_box_stack()])
}

/// The scene of `meshes` with the second moved aside.
fn ball_and_bar_scene(meshes: Vec<Mesh>) -> Scene {
    let mut s = scene_of(meshes);
    s.objects[1].transform = glam::DMat4::from_translation(DVec3::new(1.2, 0.0, -0.6));
    s
}

/// The CPU path: the f64 reference deformation, then the CPU z-buffer.
fn cpu_reference(meshes: &[Mesh], stacks: &[ResolvedStack]) -> Framebuffer {
    let cpu_meshes: Vec<Mesh> = meshes
        .iter()
        .zip(stacks)
        .map(|(m, s)| s.deform_mesh(m).expect("CPU deformation"))
        .collect();
    imsynth_kernel::zbuffer::render(&ball_and_bar_scene(cpu_meshes)).expect("CPU render")
}

fn assert_both_visible(f: &Framebuffer) {
    assert!(
        f.id.iter().filter(|&&i| i == 1).count() > 1000
            && f.id.iter().filter(|&&i| i == 2).count() > 1000,
        "both objects are visible"
    );
}

#[test]
fn gpu_deformed_render_matches_the_cpu_reference_path() {
    let ctx = gpu_context();
    let stage = DeformStage::new(&ctx).expect("deformation pipelines");
    let zbuffer = ZBuffer::new(&ctx).expect("z-buffer pipelines");
    let (meshes, stacks) = ball_and_bar();
    let jobs: Vec<_> = meshes.iter().zip(&stacks).collect();
    let (gpu_meshes, _) = stage.deform_meshes(&jobs).expect("GPU deformation");
    let gpu = zbuffer
        .render(&ball_and_bar_scene(gpu_meshes))
        .expect("GPU render")
        .framebuffer;
    assert_both_visible(&gpu);
    assert_close(&gpu, &cpu_reference(&meshes, &stacks), 2e-3);
    assert_no_validation_messages(&ctx);
}

/// The deformation recorded in the render's own batch (`ZBuffer::render_after` with
/// `DeformedObjects::record`) on one upload of the undeformed scene: the same picture as the
/// CPU path, to the same tolerance as the read-back path above, and the same bits on a second
/// frame (the vertices start again from the undeformed copy).
#[test]
fn in_batch_deformed_render_matches_the_cpu_reference_path() {
    let ctx = gpu_context();
    let (deform, place) = (
        DeformStage::new(&ctx).expect("deformation pipelines"),
        PlaceStage::new(&ctx).expect("placement pipelines"),
    );
    let zbuffer = ZBuffer::new(&ctx).expect("z-buffer pipelines");
    let (meshes, stacks) = ball_and_bar();
    let scene = ball_and_bar_scene(meshes.clone());
    let mut buffers =
        SceneBuffers::upload(&ctx, &prepare(&scene).expect("prepare")).expect("upload");
    let objects: Vec<_> = (0..2)
        .map(|i| (place_object(&scene, i).expect("placement"), &meshes[i]))
        .collect();
    let deformed = DeformedObjects::upload(&ctx, &objects).expect("deformed objects");
    let mut gpu_stack = GpuStack::default();
    let records: Vec<_> = stacks
        .iter()
        .map(|s| gpu_stack.push(s).expect("encodable"))
        .collect();
    let inputs = DeformInputs::new(&ctx, &gpu_stack).expect("records");
    let mut render = || {
        zbuffer
            .render_after(&mut buffers, &|batch, b| {
                deformed.record(batch, (&deform, &place), &inputs, &records, b)
            })
            .expect("in-batch render")
            .framebuffer
    };
    let gpu = render();
    let again = render();
    assert!(
        again.color == gpu.color && again.depth == gpu.depth && again.prim == gpu.prim,
        "the second frame is the first"
    );
    assert_eq!(deformed.non_finite().expect("flags"), vec![None, None]);
    assert_both_visible(&gpu);
    assert_close(&gpu, &cpu_reference(&meshes, &stacks), 2e-3);
    assert_no_validation_messages(&ctx);
}
