//! GPU timing statistics for `imsynth profile`: every dispatch of N timed runs (after W
//! warm-up runs) grouped by label, with median, min, max and relative spread
//! `(max - min) / median`; the z-buffer comparison against the device's own rasterizer; the
//! ray tracer's full render with its primary and shadow rays timed apart; the deformation
//! stage. Times come from the timestamps around each dispatch (`Batch`), never from the host
//! clock, and are only reported, never asserted.

use crate::batch::DispatchTime;
use crate::context::{Context, DeviceInfo};
use crate::deform::{DeformStage, GpuDeformError};
use crate::driver_raster::DriverRaster;
use crate::error::Result;
use crate::raytrace::{RayQuery, RayTracer};
use crate::zbuffer::ZBuffer;
use imsynth_kernel::bvh::BvhStats;
use imsynth_kernel::deform::gpu::GpuStack;
use imsynth_kernel::deform::ResolvedStack;
use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::mesh::Mesh;
use imsynth_kernel::raytrace::whitted::{camera_ray, shadow_ray};
use imsynth_kernel::raytrace::{self, Ray, TraceOptions};
use imsynth_kernel::scene::Scene;

/// Summary of one quantity over the timed runs, in nanoseconds.
#[derive(Clone, Debug, PartialEq)]
pub struct Stats {
    /// Number of samples.
    pub runs: usize,
    /// Median (mean of the two middle samples for an even count).
    pub median_ns: f64,
    /// Smallest sample.
    pub min_ns: f64,
    /// Largest sample.
    pub max_ns: f64,
    /// `(max - min) / median`, 0 when the median is 0.
    pub relative_spread: f64,
}

impl Stats {
    /// Statistics of `samples` (an empty slice gives zeros).
    #[must_use]
    pub fn of(samples: &[f64]) -> Self {
        let mut s: Vec<f64> = samples.iter().copied().filter(|v| v.is_finite()).collect();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        if n == 0 {
            return Self {
                runs: 0,
                median_ns: 0.0,
                min_ns: 0.0,
                max_ns: 0.0,
                relative_spread: 0.0,
            };
        }
        let median = if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        let (min, max) = (s[0], s[n - 1]);
        Self {
            runs: n,
            median_ns: median,
            min_ns: min,
            max_ns: max,
            relative_spread: if median > 0.0 {
                (max - min) / median
            } else {
                0.0
            },
        }
    }
}

/// Statistics of one labelled dispatch.
#[derive(Clone, Debug, PartialEq)]
pub struct StageStats {
    /// Debug label of the dispatch.
    pub label: String,
    /// Its GPU time over the runs.
    pub stats: Stats,
}

/// Groups the dispatches of several runs by label (in first-seen order) and summarises each;
/// the last entry, labelled `total`, is the sum of each run's dispatches.
#[must_use]
pub fn stage_stats(runs: &[Vec<DispatchTime>]) -> Vec<StageStats> {
    let mut labels: Vec<String> = Vec::new();
    for d in runs.iter().flatten() {
        if !labels.contains(&d.label) {
            labels.push(d.label.clone());
        }
    }
    let mut out: Vec<StageStats> = labels
        .into_iter()
        .map(|label| {
            let samples: Vec<f64> = runs
                .iter()
                .map(|r| {
                    r.iter()
                        .filter(|d| d.label == label)
                        .map(|d| d.duration_ns)
                        .sum()
                })
                .collect();
            StageStats {
                stats: Stats::of(&samples),
                label,
            }
        })
        .collect();
    out.push(StageStats {
        label: "total".into(),
        stats: Stats::of(&run_totals(runs)),
    });
    out
}

/// A z-buffer profile: per-stage times and the driver-rasterizer comparison.
#[derive(Clone, Debug)]
pub struct ZBufferProfile {
    /// The device the runs used.
    pub device: DeviceInfo,
    /// Triangles in the scene.
    pub triangles: u64,
    /// Pixels in the image.
    pub pixels: u64,
    /// Per-stage statistics, `total` last.
    pub stages: Vec<StageStats>,
    /// Every timed run's dispatches (for traces).
    pub runs: Vec<Vec<DispatchTime>>,
    /// The driver's graphics pipeline on the same triangles, if the device supports it.
    pub driver: Option<Stats>,
    /// Its timed draws, nanoseconds each (for traces).
    pub driver_times: Option<Vec<f64>>,
    /// Share of pixels where the driver's triangle id equals the compute `prim`.
    pub agreement: Option<f64>,
    /// Host wall-clock time of one whole compute render (flattening, uploads, every
    /// dispatch, read-back), per timed run: a check on the GPU timestamps, which lavapipe
    /// reports implausibly for very short dispatches.
    pub wall: Stats,
    /// Host wall-clock time of one whole driver-rasterizer frame (uploads, draw, id
    /// read-back), per timed run.
    pub driver_wall: Option<Stats>,
}

impl ZBufferProfile {
    /// Median total compute time.
    #[must_use]
    pub fn total(&self) -> &Stats {
        &self
            .stages
            .last()
            .expect("stage_stats always ends with total")
            .stats
    }

    /// Whether the GPU timestamps are plausible against the wall clock of the same frames,
    /// for the compute z-buffer and for the driver's rasterizer (see
    /// [`timestamps_plausible`]).
    #[must_use]
    pub fn timestamps_trusted(&self) -> bool {
        let driver = match (&self.driver, &self.driver_wall) {
            (Some(d), Some(w)) => timestamps_plausible(d.median_ns, w.median_ns),
            _ => true,
        };
        timestamps_plausible(self.total().median_ns, self.wall.median_ns) && driver
    }

    /// Speed of the compute z-buffer relative to the driver (`driver median / compute
    /// median`; above 1 means compute is faster): from the GPU timestamps when they are
    /// trusted, from the wall clock of whole frames when they are not.
    #[must_use]
    pub fn ratio(&self) -> Option<f64> {
        if self.timestamps_trusted() {
            self.driver
                .as_ref()
                .map(|d| d.median_ns / self.total().median_ns)
        } else {
            self.wall_ratio()
        }
    }

    /// Driver wall-clock median / compute wall-clock median.
    #[must_use]
    pub fn wall_ratio(&self) -> Option<f64> {
        self.driver_wall
            .as_ref()
            .map(|d| d.median_ns / self.wall.median_ns)
    }
}

/// How far GPU timestamps may fall below the host wall clock of the same work before they are
/// not believed: the wall clock also holds uploads, submission and read-back, but a frame
/// whose dispatches add up to less than a tenth of it was mis-timed (lavapipe can report
/// sub-millisecond totals for a frame that takes most of a second after another scene ran).
pub const TIMESTAMP_TRUST_FACTOR: f64 = 10.0;

/// Whether a GPU timestamp median `gpu_ns` is plausible for work whose host wall-clock median
/// is `wall_ns`: at most the wall clock (5% over for clock granularity) and at least
/// `wall_ns / TIMESTAMP_TRUST_FACTOR`.
#[must_use]
pub fn timestamps_plausible(gpu_ns: f64, wall_ns: f64) -> bool {
    gpu_ns.is_finite()
        && wall_ns.is_finite()
        && gpu_ns <= 1.05 * wall_ns
        && gpu_ns * TIMESTAMP_TRUST_FACTOR >= wall_ns
}

/// `warmup` untimed calls of `run`, then `runs` (at least 1) timed ones: the dispatch times of
/// each timed call and the last call's value. `what` names the runs in `progress`.
///
/// # Errors
/// The first error of `run`.
pub fn timed_runs<T>(
    what: &str,
    warmup: u32,
    runs: u32,
    progress: &mut impl FnMut(&str),
    mut run: impl FnMut() -> Result<(Vec<DispatchTime>, T)>,
) -> Result<(Vec<Vec<DispatchTime>>, T)> {
    for i in 0..warmup {
        progress(&format!("{what} warm-up {}/{warmup}", i + 1));
        run()?;
    }
    let runs = runs.max(1);
    let mut timed = Vec::with_capacity(runs as usize);
    let mut i = 0;
    loop {
        i += 1;
        progress(&format!("{what} run {i}/{runs}"));
        let (times, value) = run()?;
        timed.push(times);
        if i == runs {
            return Ok((timed, value));
        }
    }
}

/// The dispatches of consecutive batches as one run: each batch's `start_ns` (relative to its
/// own first timestamp) is shifted to begin where the previous batch's last dispatch ended.
#[must_use]
pub fn concat_batches(batches: Vec<Vec<DispatchTime>>) -> Vec<DispatchTime> {
    let mut out: Vec<DispatchTime> = Vec::new();
    for batch in batches {
        let offset = out.last().map_or(0.0, |d| d.start_ns + d.duration_ns);
        out.extend(batch.into_iter().map(|d| DispatchTime {
            start_ns: d.start_ns + offset,
            ..d
        }));
    }
    out
}

/// Profiles the compute z-buffer on `scene` on `ctx`: `warmup` untimed renders, then `runs`
/// timed ones, then the driver's rasterizer on the same triangles with the same counts, on
/// `driver_ctx`.
///
/// Give the driver a logical device of its own (a second [`Context`] on the same physical
/// device): on lavapipe, once a graphics pipeline has drawn on a queue, the compute dispatches
/// submitted to it afterwards get timestamps that are all but equal (a frame of seconds read
/// as 0.5 ms), so the second scene of a run was mis-timed when both shared one device.
///
/// # Errors
/// An invalid scene, a limit, a timeout or a failed Vulkan call.
pub fn profile_zbuffer(
    ctx: &Context,
    driver_ctx: &Context,
    scene: &Scene,
    warmup: u32,
    runs: u32,
    mut progress: impl FnMut(&str),
) -> Result<ZBufferProfile> {
    let zbuffer = ZBuffer::new(ctx)?;
    let mut wall = Vec::new();
    let (timed, last) = timed_runs("zbuffer", warmup, runs, &mut progress, || {
        let start = std::time::Instant::now();
        let r = zbuffer.render(scene)?;
        wall.push(start.elapsed().as_secs_f64() * 1e9);
        Ok((r.timings.clone(), r))
    })?;
    // The closure also ran for the warm-up renders; keep the timed ones.
    let wall = Stats::of(&wall[wall.len().saturating_sub(timed.len())..]);
    let prepared = prepare(scene)?;
    let mut driver_wall = None;
    let (driver_times, agreement) = match DriverRaster::new(driver_ctx) {
        Ok(d) => {
            progress("driver rasterizer");
            let f = &prepared.params;
            let mut frames = Vec::new();
            for i in 0..warmup + timed.len() as u32 {
                let start = std::time::Instant::now();
                d.run(
                    &prepared.positions,
                    &prepared.indices,
                    &f.view_proj,
                    f.width,
                    f.height,
                    1,
                )?;
                if i >= warmup {
                    frames.push(start.elapsed().as_secs_f64() * 1e9);
                }
            }
            driver_wall = Some(Stats::of(&frames));
            let count = warmup + timed.len() as u32;
            let run = d.run(
                &prepared.positions,
                &prepared.indices,
                &f.view_proj,
                f.width,
                f.height,
                count,
            )?;
            let times = run
                .times_ns
                .get(warmup as usize..)
                .unwrap_or_default()
                .to_vec();
            let same = run
                .prim
                .iter()
                .zip(&last.framebuffer.prim)
                .filter(|(a, b)| a == b)
                .count();
            (
                Some(times),
                Some(same as f64 / run.prim.len().max(1) as f64),
            )
        }
        Err(crate::VkError::MissingFeature { .. }) => (None, None),
        Err(e) => return Err(e),
    };
    Ok(ZBufferProfile {
        device: ctx.info().clone(),
        triangles: prepared.tris.len() as u64,
        pixels: u64::from(scene.width) * u64::from(scene.height),
        stages: stage_stats(&timed),
        runs: timed,
        driver: driver_times.as_deref().map(Stats::of),
        driver_times,
        agreement,
        wall,
        driver_wall,
    })
}

/// Most rays in one query batch (64 MiB of [`Ray`]s): larger sets are split so no binding
/// exceeds `maxStorageBufferRange` on common devices.
pub const MAX_RAYS_PER_BATCH: usize = 1 << 21;

/// Timing of one batch of ray queries (`raytrace.closest` or `raytrace.occluded`).
#[derive(Clone, Debug)]
pub struct RayQueryProfile {
    /// Rays per run.
    pub rays: u64,
    /// GPU time of all the rays of a run (the sum over its batches).
    pub stats: Stats,
    /// Every timed run's dispatches (batches laid end to end).
    pub runs: Vec<Vec<DispatchTime>>,
}

/// `count` items in `ns` nanoseconds as items per second (0 for a zero time).
#[must_use]
pub fn per_second(count: u64, ns: f64) -> f64 {
    if ns > 0.0 {
        count as f64 * 1e9 / ns
    } else {
        0.0
    }
}

/// A ray-tracer profile: the full Whitted render (`raytrace.render`, one ray tree per pixel)
/// and, measured apart, the primary rays (closest hit, one through each pixel centre) and the
/// shadow rays (any hit, one from each primary hit towards each light) as ray-query batches.
#[derive(Clone, Debug)]
pub struct RayTraceProfile {
    /// The device the runs used.
    pub device: DeviceInfo,
    /// Triangles in the scene.
    pub triangles: u64,
    /// Pixels in the image.
    pub pixels: u64,
    /// Lights in the scene.
    pub lights: u64,
    /// The BVH (built once on the CPU; its build time is wall-clock).
    pub bvh: BvhStats,
    /// Per-stage statistics of the full render, `total` last.
    pub stages: Vec<StageStats>,
    /// Every timed render's dispatches.
    pub runs: Vec<Vec<DispatchTime>>,
    /// Primary rays alone.
    pub primary: RayQueryProfile,
    /// Shadow rays alone; `None` when the scene has no light or shadows are off.
    pub shadow: Option<RayQueryProfile>,
}

/// Runs `query` on `rays` split into batches of at most [`MAX_RAYS_PER_BATCH`], concatenating
/// results and dispatch times.
fn batched<T>(
    rays: &[Ray],
    mut query: impl FnMut(&[Ray]) -> Result<RayQuery<T>>,
) -> Result<(Vec<DispatchTime>, Vec<T>)> {
    let mut results = Vec::with_capacity(rays.len());
    let mut batches = Vec::new();
    for chunk in rays.chunks(MAX_RAYS_PER_BATCH) {
        let q = query(chunk)?;
        results.extend(q.results);
        batches.push(q.timings);
    }
    Ok((concat_batches(batches), results))
}

/// Profiles the GPU ray tracer on `scene` with `options`: the BVH is built once, then
/// `warmup` untimed and `runs` timed full renders, then the same counts of a primary-ray batch
/// (the camera ray of every pixel, `kernel::raytrace::whitted::camera_ray`, closest hit, back
/// faces culled when the scene culls them) and of a shadow-ray batch (from every primary hit
/// towards every light, `kernel::raytrace::whitted::shadow_ray`, any hit).
///
/// # Errors
/// An invalid scene or option, a limit, a timeout or a failed Vulkan call.
pub fn profile_raytrace(
    ctx: &Context,
    scene: &Scene,
    options: &TraceOptions,
    warmup: u32,
    runs: u32,
    mut progress: impl FnMut(&str),
) -> Result<RayTraceProfile> {
    progress("building the BVH");
    let ts = raytrace::prepare(scene, options)?;
    let tracer = RayTracer::new(ctx)?;
    let (timed, _) = timed_runs("raytrace", warmup, runs, &mut progress, || {
        let r = tracer.render_prepared(&ts)?;
        Ok((r.timings, ()))
    })?;
    let accel = ts.accel();
    let f = &ts.prepared.params;
    let cull = f.cull_backfaces != 0;
    let primary_rays: Vec<Ray> = (0..f.height)
        .flat_map(|y| (0..f.width).map(move |x| (x, y)))
        .map(|(x, y)| camera_ray(&ts.params, x, y))
        .collect();
    let (primary_runs, hits) = timed_runs("primary rays", warmup, runs, &mut progress, || {
        batched(&primary_rays, |r| tracer.closest_hits(&accel, r, cull))
    })?;
    let primary = RayQueryProfile {
        rays: primary_rays.len() as u64,
        stats: Stats::of(&run_totals(&primary_runs)),
        runs: primary_runs,
    };
    let lights = &ts.prepared.lights;
    let shadow = if options.shadows && !lights.is_empty() {
        let world = raytrace::world_triangles(&ts.prepared);
        let shadow_rays: Vec<Ray> = hits
            .iter()
            .filter_map(|h| world.get(h.tri as usize).map(|t| (*t, h)))
            .flat_map(|([a, b, c], h)| {
                let p = a * (1.0 - h.u - h.v) + b * h.u + c * h.v;
                let face = (b - a).cross(c - a).normalize_or_zero();
                lights.iter().map(move |l| shadow_ray(p, face, l))
            })
            .collect();
        let (shadow_runs, _) = timed_runs("shadow rays", warmup, runs, &mut progress, || {
            batched(&shadow_rays, |r| tracer.occluded(&accel, r))
        })?;
        Some(RayQueryProfile {
            rays: shadow_rays.len() as u64,
            stats: Stats::of(&run_totals(&shadow_runs)),
            runs: shadow_runs,
        })
    } else {
        None
    };
    Ok(RayTraceProfile {
        device: ctx.info().clone(),
        triangles: ts.triangles.len() as u64,
        pixels: u64::from(f.width) * u64::from(f.height),
        lights: lights.len() as u64,
        bvh: ts.bvh.stats,
        stages: stage_stats(&timed),
        runs: timed,
        primary,
        shadow,
    })
}

/// The summed dispatch time of each run.
fn run_totals(runs: &[Vec<DispatchTime>]) -> Vec<f64> {
    runs.iter()
        .map(|r| r.iter().map(|d| d.duration_ns).sum())
        .collect()
}

/// A deformation profile: the `deform.apply` stage on a packed vertex buffer.
#[derive(Clone, Debug)]
pub struct DeformProfile {
    /// The device the runs used.
    pub device: DeviceInfo,
    /// Vertices deformed per run.
    pub vertices: u64,
    /// Whether normals were deformed too.
    pub normals: bool,
    /// Deformation records in the stack.
    pub records: u64,
    /// Per-stage statistics, `total` last.
    pub stages: Vec<StageStats>,
    /// Every timed run's dispatches.
    pub runs: Vec<Vec<DispatchTime>>,
}

/// Profiles the GPU deformation of packed `xyz` `positions` (and `normals`, empty for none)
/// by every record of `stack`: `warmup` untimed and `runs` timed runs, each on a fresh upload
/// of the input (the kernel deforms in place).
///
/// # Errors
/// A vertex count over `u32`, a limit, a timeout or a failed Vulkan call.
pub fn profile_deform(
    ctx: &Context,
    positions: &[f32],
    normals: &[f32],
    stack: &GpuStack,
    warmup: u32,
    runs: u32,
    mut progress: impl FnMut(&str),
) -> Result<DeformProfile> {
    let stage = DeformStage::new(ctx)?;
    let records = u32::try_from(stack.records.len()).map_err(|_| crate::VkError::Limit {
        what: "deformation records".into(),
        value: stack.records.len() as u64,
        limit: u64::from(u32::MAX),
        limit_name: "u32 index",
    })?;
    let (timed, _) = timed_runs("deform", warmup, runs, &mut progress, || {
        let (_, _, times) = stage.run(stack, 0..records, positions, normals)?;
        Ok((times, ()))
    })?;
    Ok(DeformProfile {
        device: ctx.info().clone(),
        vertices: (positions.len() / 3) as u64,
        normals: !normals.is_empty() && normals.len() == positions.len(),
        records: u64::from(records),
        stages: stage_stats(&timed),
        runs: timed,
    })
}

/// Profiles the GPU deformation of every `(mesh, stack)` pair, in one submission per run
/// ([`DeformStage::deform_meshes`]: one dispatch per mesh): a first run that checks the meshes
/// and stacks, then `warmup` untimed and `runs` timed runs.
///
/// # Errors
/// A bad mesh or stack, a limit, a timeout or a failed Vulkan call.
pub fn profile_deform_meshes(
    ctx: &Context,
    jobs: &[(&Mesh, &ResolvedStack)],
    warmup: u32,
    runs: u32,
    mut progress: impl FnMut(&str),
) -> std::result::Result<DeformProfile, GpuDeformError> {
    let stage = DeformStage::new(ctx)?;
    stage.deform_meshes(jobs)?;
    let (timed, ()) = timed_runs("deform", warmup, runs, &mut progress, || {
        match stage.deform_meshes(jobs) {
            Ok((_, times)) => Ok((times, ())),
            Err(GpuDeformError::Vk(e)) => Err(e),
            // The first run checked every mesh and stack.
            Err(GpuDeformError::Deform(e)) => Err(crate::VkError::BufferUse {
                name: "deform.apply".into(),
                reason: e.to_string(),
            }),
        }
    })?;
    Ok(DeformProfile {
        device: ctx.info().clone(),
        vertices: jobs.iter().map(|(m, _)| m.positions.len() as u64).sum(),
        normals: jobs
            .iter()
            .any(|(m, _)| !m.normals.is_empty() && m.normals.len() == m.positions.len()),
        records: jobs.iter().map(|(_, s)| s.steps().len() as u64).sum(),
        stages: stage_stats(&timed),
        runs: timed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zbuffer_profile(total_ns: f64, wall_ns: f64, driver: Option<(f64, f64)>) -> ZBufferProfile {
        let run = vec![DispatchTime {
            label: "zbuffer.vertex".into(),
            start_ns: 0.0,
            duration_ns: total_ns,
        }];
        ZBufferProfile {
            device: DeviceInfo {
                index: 0,
                name: "test".into(),
                kind: "cpu".into(),
                driver: "test".into(),
                api_version: "1.3.0".into(),
                max_storage_buffer_range: 1 << 27,
                max_memory_allocation_size: 1 << 31,
                device_local_heap: 1 << 32,
                max_compute_work_group_count: [65535; 3],
                timestamp_period_ns: 1.0,
                buffer_int64_atomics: true,
                geometry_shader: true,
                subgroup_append: true,
            },
            triangles: 1,
            pixels: 1,
            stages: stage_stats(std::slice::from_ref(&run)),
            runs: vec![run],
            driver: driver.map(|(d, _)| Stats::of(&[d])),
            driver_times: driver.map(|(d, _)| vec![d]),
            agreement: None,
            wall: Stats::of(&[wall_ns]),
            driver_wall: driver.map(|(_, w)| Stats::of(&[w])),
        }
    }

    #[test]
    fn timestamps_are_trusted_only_within_the_factor_of_the_wall_clock() {
        assert!(timestamps_plausible(357e6, 529e6));
        assert!(timestamps_plausible(100.0, 100.0 * TIMESTAMP_TRUST_FACTOR));
        assert!(!timestamps_plausible(0.5e6, 800e6), "the lavapipe case");
        assert!(
            !timestamps_plausible(2.0, 1.0),
            "more GPU time than wall time"
        );
        assert!(!timestamps_plausible(f64::NAN, 1.0));
        assert!(!timestamps_plausible(1.0, f64::INFINITY));
    }

    #[test]
    fn untrusted_timestamps_give_the_wall_clock_ratio() {
        // Plausible: driver 160 ms / compute 360 ms from the timestamps.
        let p = zbuffer_profile(360e6, 530e6, Some((160e6, 170e6)));
        assert!(p.timestamps_trusted());
        assert_eq!(p.ratio(), Some(160e6 / 360e6));
        // The compute total is 0.5 ms for an 800 ms frame: wall clock 170 / 800.
        let p = zbuffer_profile(0.5e6, 800e6, Some((160e6, 170e6)));
        assert!(!p.timestamps_trusted());
        assert_eq!(p.ratio(), Some(170e6 / 800e6));
        // The driver's timestamps are implausible: the same.
        let p = zbuffer_profile(360e6, 530e6, Some((73e6, 900e6)));
        assert!(!p.timestamps_trusted());
        assert_eq!(p.ratio(), Some(900e6 / 530e6));
        // Without a driver there is no ratio either way.
        assert_eq!(zbuffer_profile(0.5e6, 800e6, None).ratio(), None);
    }

    #[test]
    fn stats_of_odd_and_even_counts() {
        let s = Stats::of(&[5.0, 1.0, 3.0]);
        assert_eq!((s.median_ns, s.min_ns, s.max_ns), (3.0, 1.0, 5.0));
        assert!((s.relative_spread - 4.0 / 3.0).abs() < 1e-12);
        assert_eq!(Stats::of(&[1.0, 2.0, 3.0, 10.0]).median_ns, 2.5);
        assert_eq!(Stats::of(&[]).runs, 0);
    }

    #[test]
    fn stages_are_grouped_by_label_with_a_total() {
        let d = |label: &str, ns: f64| DispatchTime {
            label: label.into(),
            start_ns: 0.0,
            duration_ns: ns,
        };
        let runs = vec![
            vec![d("a", 1.0), d("b", 10.0)],
            vec![d("a", 3.0), d("b", 20.0)],
        ];
        let s = stage_stats(&runs);
        assert_eq!(
            s.iter().map(|x| x.label.as_str()).collect::<Vec<_>>(),
            ["a", "b", "total"]
        );
        assert_eq!(s[0].stats.median_ns, 2.0);
        assert_eq!(s[2].stats.median_ns, 17.0);
    }

    #[test]
    fn concatenated_batches_follow_each_other() {
        let d = |start: f64, ns: f64| DispatchTime {
            label: "q".into(),
            start_ns: start,
            duration_ns: ns,
        };
        let run = concat_batches(vec![vec![d(0.0, 5.0), d(6.0, 4.0)], vec![d(0.0, 3.0)]]);
        let starts: Vec<f64> = run.iter().map(|x| x.start_ns).collect();
        assert_eq!(starts, [0.0, 6.0, 10.0]);
        assert!(concat_batches(Vec::new()).is_empty());
    }

    #[test]
    fn timed_runs_skip_warm_up_and_keep_the_last_value() {
        let mut calls = 0;
        let (runs, last) = timed_runs("k", 2, 3, &mut |_| {}, || {
            calls += 1;
            Ok((
                vec![DispatchTime {
                    label: "a".into(),
                    start_ns: 0.0,
                    duration_ns: f64::from(calls),
                }],
                calls,
            ))
        })
        .unwrap();
        assert_eq!((calls, last), (5, 5));
        let times: Vec<f64> = runs.iter().map(|r| r[0].duration_ns).collect();
        assert_eq!(times, [3.0, 4.0, 5.0]);
        let (one, _) = timed_runs("k", 0, 0, &mut |_| {}, || Ok((Vec::new(), ()))).unwrap();
        assert_eq!(one.len(), 1, "at least one timed run");
    }
}
