//! Ray-tracing benchmark (issue 6): BVH build time and quality, Mrays/s of primary
//! (closest-hit) and shadow (any-hit) rays on the GPU (timestamps of the query dispatch only,
//! uploads excluded) and on the CPU reference, single-threaded and with rayon, plus one full
//! Whitted render, on scenes of about 10k, 100k and 1M triangles.
//!
//! `cargo bench -p imsynth-vk --bench raytrace` (`IMSYNTH_DEVICE` picks the device). Every
//! figure is the median of `RUNS` runs after one warm-up. The 1M scene traces a quarter of the
//! pixels (every other row and column) so the run stays short on lavapipe.

use imsynth_kernel::mesh::{sphere, Mesh};
use imsynth_kernel::projection::perspective_fov;
use imsynth_kernel::raytrace::whitted::{camera_ray, shadow_ray};
use imsynth_kernel::raytrace::{
    closest_hit, occluded, prepare, Hit, Ray, TraceOptions, TraceScene, NO_HIT,
};
use imsynth_kernel::reference_frame::look_at;
use imsynth_kernel::scene::{Camera, Object, Scene};
use imsynth_kernel::scene::{Light, Material, ShadingMode};
use imsynth_vk::raytrace::RayTracer;
use imsynth_vk::{Context, ContextOptions};
use rayon::prelude::*;
use std::time::Instant;

const RUNS: usize = 3;
const SIDE: u32 = 256;

/// A `k x k` grid of spheres of `npv x nph` points over a floor, two lights.
fn sphere_grid(k: u32, npv: u32, nph: u32) -> Scene {
    let mut objects = Vec::new();
    let spacing = 8.0 / f64::from(k);
    for i in 0..k {
        for j in 0..k {
            let c = [
                (f64::from(i) + 0.5) * spacing - 4.0,
                0.5 * spacing,
                (f64::from(j) + 0.5) * spacing - 4.0,
            ];
            let mesh = sphere(c.into(), 0.4 * spacing, npv, nph).expect("sphere");
            objects.push(Object {
                name: format!("s{i}_{j}"),
                mesh,
                transform: Default::default(),
                shading: ShadingMode::Phong,
            });
        }
    }
    let floor = Mesh {
        positions: [
            [-6.0, 0.0, 6.0],
            [6.0, 0.0, 6.0],
            [6.0, 0.0, -6.0],
            [-6.0, 0.0, -6.0],
        ]
        .map(Into::into)
        .to_vec(),
        normals: vec![[0.0, 1.0, 0.0].into(); 4],
        uvs: vec![Default::default(); 4],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        materials: vec![0, 0],
    };
    objects.push(Object {
        name: "floor".into(),
        mesh: floor,
        transform: Default::default(),
        shading: ShadingMode::Phong,
    });
    let view = look_at(
        [0.0, 5.0, 9.0].into(),
        [0.0; 3].into(),
        [0.0, 1.0, 0.0].into(),
    )
    .expect("view")
    .matrix();
    let projection = perspective_fov(50_f64.to_radians(), 1.0, 0.1, 100.0).expect("projection");
    Scene {
        width: SIDE,
        height: SIDE,
        background: [0.1, 0.1, 0.15, 1.0],
        camera: Camera {
            view,
            projection,
            parallel: false,
        },
        ambient: [0.2; 3].into(),
        lights: vec![
            Light::Directional {
                direction: [-0.4, -1.0, -0.3].into(),
                color: [0.8; 3].into(),
            },
            Light::Point {
                position: [2.0, 6.0, 3.0].into(),
                color: [0.5; 3].into(),
                attenuation: [1.0, 0.0, 0.0],
            },
        ],
        materials: vec![Material {
            reflectivity: 0.2,
            ..Material::default()
        }],
        textures: Vec::new(),
        objects,
        cull_backfaces: false,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median wall time of `f` over `RUNS` runs after a warm-up, in seconds.
fn time<T>(mut f: impl FnMut() -> T) -> f64 {
    std::hint::black_box(f());
    median(
        (0..RUNS)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(f());
                t.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

/// Median GPU time (seconds) of the dispatch of `f`, which returns its timings.
fn gpu_time(mut f: impl FnMut() -> Vec<imsynth_vk::DispatchTime>) -> f64 {
    let _ = f();
    median(
        (0..RUNS)
            .map(|_| f().iter().map(|d| d.duration_ns).sum::<f64>() * 1e-9)
            .collect(),
    )
}

fn shadow_rays(ts: &TraceScene, primary: &[Ray], hits: &[Hit]) -> Vec<Ray> {
    let mut rays = Vec::new();
    for (r, h) in primary.iter().zip(hits) {
        if h.tri == NO_HIT {
            continue;
        }
        let p: [f32; 3] = std::array::from_fn(|i| r.origin[i] + r.dir[i] * h.t);
        let f = ts.prepared.tris[h.tri as usize].face_normal;
        for light in &ts.prepared.lights {
            rays.push(shadow_ray(p.into(), [f[0], f[1], f[2]].into(), light));
        }
    }
    rays
}

fn main() {
    let options = ContextOptions::from_env().expect("environment");
    let ctx = Context::new(&options).expect("Vulkan context");
    let tracer = RayTracer::new(&ctx).expect("pipelines");
    let threads = rayon::current_num_threads();
    println!("device: {}", ctx.info());
    println!("CPU reference: 1 thread and {threads} rayon threads; {RUNS} runs, median\n");
    println!("| scene | triangles | BVH build s | SAH cost | nodes | leaves | depth | rays | primary GPU | primary CPU 1T | primary CPU {threads}T | shadow rays | shadow GPU | shadow CPU 1T | shadow CPU {threads}T | render GPU ms | render CPU {threads}T ms |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, k, npv, nph, step) in [
        ("10k", 4, 14, 26, 1),
        ("100k", 10, 22, 24, 1),
        ("1M", 20, 27, 50, 2),
    ] {
        let scene = sphere_grid(k, npv, nph);
        let trace_options = TraceOptions::default();
        let ts = prepare(&scene, &trace_options).expect("prepare");
        let stats = ts.bvh.stats;
        let accel = ts.accel();
        let primary: Vec<Ray> = (0..SIDE)
            .step_by(step)
            .flat_map(|y| (0..SIDE).step_by(step).map(move |x| (x, y)))
            .map(|(x, y)| camera_ray(&ts.params, x, y))
            .collect();
        let hits: Vec<Hit> = primary
            .iter()
            .map(|r| closest_hit(&accel, r, false))
            .collect();
        let shadows = shadow_rays(&ts, &primary, &hits);
        let mrays = |n: usize, s: f64| n as f64 / s * 1e-6;
        let p_gpu = gpu_time(|| {
            tracer
                .closest_hits(&accel, &primary, false)
                .expect("gpu")
                .timings
        });
        let p_cpu1 = time(|| {
            primary
                .iter()
                .map(|r| closest_hit(&accel, r, false).t)
                .sum::<f32>()
        });
        let p_cpun = time(|| {
            primary
                .par_iter()
                .map(|r| closest_hit(&accel, r, false).t)
                .sum::<f32>()
        });
        let s_gpu = gpu_time(|| tracer.occluded(&accel, &shadows).expect("gpu").timings);
        let s_cpu1 = time(|| shadows.iter().filter(|r| occluded(&accel, r)).count());
        let s_cpun = time(|| shadows.par_iter().filter(|r| occluded(&accel, r)).count());
        let (render_gpu, render_cpu) = if step == 1 {
            let g = gpu_time(|| tracer.render_prepared(&ts).expect("render").timings);
            let c = time(|| {
                ts.framebuffer(
                    (0..SIDE)
                        .into_par_iter()
                        .flat_map_iter(|y| ts.trace_row(y))
                        .collect::<Vec<_>>(),
                )
            });
            (format!("{:.1}", g * 1e3), format!("{:.1}", c * 1e3))
        } else {
            ("-".into(), "-".into())
        };
        println!(
            "| {name} | {} | {:.3} | {:.1} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {} | {:.2} | {:.2} | {:.2} | {render_gpu} | {render_cpu} |",
            stats.triangles,
            stats.build_seconds,
            stats.sah_cost,
            stats.nodes,
            stats.leaves,
            stats.depth,
            primary.len(),
            mrays(primary.len(), p_gpu),
            mrays(primary.len(), p_cpu1),
            mrays(primary.len(), p_cpun),
            shadows.len(),
            mrays(shadows.len(), s_gpu),
            mrays(shadows.len(), s_cpu1),
            mrays(shadows.len(), s_cpun),
        );
    }
    println!("\nMrays/s columns: millions of rays per second; GPU figures are dispatch timestamps (uploads excluded).");
}
