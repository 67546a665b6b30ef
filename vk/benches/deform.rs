//! Deformation throughput (issue 5): Mvertices/s of FFD with 4x4x4 and 8x8x8 control points
//! (Bernstein degrees 3 and 7) and of a twist + taper + bend stack on a mesh of about 1M
//! vertices, on the GPU (`shaders/deform/apply.comp`; kernel time from timestamps, and end to
//! end with upload and read-back) and on the CPU (the f64 reference `ResolvedStack::deform_mesh`
//! and the f32 twin `deform_vertices`, one thread each), in the same run.
//!
//! `cargo bench -p imsynth-vk --bench deform`. Environment: `IMSYNTH_DEVICE` (device),
//! `IMSYNTH_BENCH_SIDE` (points per cube edge, default 409: 6 * 409^2 = 1.0M vertices),
//! `IMSYNTH_BENCH_RUNS` (timed runs after one warm-up, default 3; medians are reported).

use std::time::Instant;

use imsynth_kernel::deform::barr::{Bend, Taper, Twist};
use imsynth_kernel::deform::ffd::{Ffd, Parallelepiped};
use imsynth_kernel::deform::gpu::{deform_vertices, GpuStack};
use imsynth_kernel::deform::{Axis, ControlFunction, Deformation, ResolvedStack};
use imsynth_kernel::mesh::{subdivided_cube, Mesh};
use imsynth_vk::deform::{DeformInputs, DeformStage, DeformTarget};
use imsynth_vk::{Batch, Buffer, Context, ContextOptions, MemoryLocation};

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// An FFD lattice with `points` control points per axis around the mesh, the inner ones
/// moved (a bulge and a shear).
fn lattice(mesh: &Mesh, points: usize) -> Ffd {
    let lo = mesh
        .positions
        .iter()
        .copied()
        .reduce(|a, b| a.min(b))
        .unwrap_or_default()
        .as_dvec3();
    let hi = mesh
        .positions
        .iter()
        .copied()
        .reduce(|a, b| a.max(b))
        .unwrap_or_default()
        .as_dvec3();
    let pad = (hi - lo) * 0.05;
    let frame = Parallelepiped::axis_aligned(lo - pad, hi + pad);
    let d = points - 1;
    let base = Ffd::new(frame, [d, d, d]).expect("valid lattice");
    let moved = base
        .points()
        .iter()
        .map(|&p| {
            let mut q = p;
            q.x += 0.15 * (2.0 * p.y).sin();
            q.z += 0.1 * (3.0 * p.x).cos();
            q
        })
        .collect();
    Ffd::from_points(frame, [d, d, d], moved).expect("valid lattice")
}

fn twist_taper_bend() -> ResolvedStack {
    ResolvedStack::composition(vec![
        Deformation::Twist(Twist {
            axis: Axis::Z,
            f: ControlFunction::linear(0.0, 0.8),
        }),
        Deformation::Taper(Taper {
            axis: Axis::Z,
            f: ControlFunction::linear(1.0, 0.2),
            g: ControlFunction::linear(1.0, -0.15),
        }),
        Deformation::Bend(Bend::new(-0.5, 0.5, 0.0, 0.6)),
    ])
    .expect("valid stack")
}

struct Row {
    name: String,
    gpu_kernel: f64,
    gpu_total: f64,
    cpu_f64: f64,
    cpu_f32: f64,
}

fn bench(
    ctx: &Context,
    stage: &DeformStage<'_>,
    mesh: &Mesh,
    name: &str,
    stack: &ResolvedStack,
    runs: usize,
) -> Row {
    let n = mesh.positions.len();
    let mvert = n as f64 / 1e6;
    let gpu = GpuStack::new(stack).expect("encodable");
    let records = 0..gpu.records.len() as u32;
    let positions: Vec<f32> = mesh.positions.iter().flat_map(|p| p.to_array()).collect();
    let normals: Vec<f32> = mesh.normals.iter().flat_map(|p| p.to_array()).collect();

    let inputs = DeformInputs::new(ctx, &gpu).expect("upload");
    let bytes = 12 * n as u64;
    let mut pb =
        Buffer::new(ctx, "bench.positions", bytes, MemoryLocation::GpuToCpu).expect("buffer");
    let mut nb =
        Buffer::new(ctx, "bench.normals", bytes, MemoryLocation::GpuToCpu).expect("buffer");
    let (mut kernel, mut total) = (Vec::new(), Vec::new());
    for run in 0..=runs {
        let start = Instant::now();
        pb.write(bytemuck::cast_slice(&positions)).expect("write");
        nb.write(bytemuck::cast_slice(&normals)).expect("write");
        let mut batch = Batch::new(ctx, "bench.deform").expect("batch");
        let target = DeformTarget {
            positions: &pb,
            normals: Some(&nb),
            vertices: 0..n as u32,
        };
        stage
            .record(&mut batch, &inputs, records.clone(), &target)
            .expect("record");
        let timings = batch.submit().expect("submit");
        let out: Vec<f32> = pb.read(3 * n).expect("read");
        let _normals: Vec<f32> = nb.read(3 * n).expect("read");
        let elapsed = start.elapsed().as_secs_f64();
        std::hint::black_box(out);
        if run > 0 {
            kernel.push(timings.iter().map(|t| t.duration_ns).sum::<f64>() * 1e-9);
            total.push(elapsed);
        }
    }

    let start = Instant::now();
    let reference = stack.deform_mesh(mesh).expect("valid mesh");
    let cpu_f64 = start.elapsed().as_secs_f64();
    std::hint::black_box(reference);
    let (mut p, mut q) = (positions.clone(), normals.clone());
    let start = Instant::now();
    deform_vertices(&gpu, records, &mut p, &mut q);
    let cpu_f32 = start.elapsed().as_secs_f64();
    std::hint::black_box((p, q));

    Row {
        name: name.into(),
        gpu_kernel: mvert / median(kernel),
        gpu_total: mvert / median(total),
        cpu_f64: mvert / cpu_f64,
        cpu_f32: mvert / cpu_f32,
    }
}

fn main() {
    let options = ContextOptions::from_env().expect("valid environment");
    let ctx = Context::new(&options).expect("a Vulkan device");
    let side = env_usize("IMSYNTH_BENCH_SIDE", 409) as u32;
    let runs = env_usize("IMSYNTH_BENCH_RUNS", 3);
    let mesh = subdivided_cube(Default::default(), 2.0, side, side, side).expect("valid mesh");
    println!("device: {}", ctx.info());
    println!("mesh: {} vertices (subdivided cube, {side} points per edge); {runs} GPU runs after a warm-up, medians", mesh.positions.len());
    let stage = DeformStage::new(&ctx).expect("pipeline");
    let cases = [
        ("FFD 4x4x4 (degree 3)", Deformation::Ffd(lattice(&mesh, 4))),
        ("FFD 8x8x8 (degree 7)", Deformation::Ffd(lattice(&mesh, 8))),
    ];
    let mut rows: Vec<Row> = cases
        .into_iter()
        .map(|(name, d)| {
            bench(
                &ctx,
                &stage,
                &mesh,
                name,
                &ResolvedStack::composition(vec![d]).expect("valid"),
                runs,
            )
        })
        .collect();
    rows.push(bench(
        &ctx,
        &stage,
        &mesh,
        "twist + taper + bend",
        &twist_taper_bend(),
        runs,
    ));
    println!();
    println!("| case | GPU kernel Mvert/s | GPU end-to-end Mvert/s | CPU f64 reference Mvert/s | CPU f32 twin Mvert/s |");
    println!("|---|---|---|---|---|");
    for r in rows {
        println!(
            "| {} | {:.2} | {:.2} | {:.2} | {:.2} |",
            r.name, r.gpu_kernel, r.gpu_total, r.cpu_f64, r.cpu_f32
        );
    }
}
