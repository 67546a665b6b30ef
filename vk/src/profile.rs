//! GPU timing statistics for `imsynth profile`: every dispatch of N timed runs (after W
//! warm-up runs) grouped by label, with median, min, max and relative spread
//! `(max - min) / median`; and the z-buffer comparison against the device's own rasterizer.

use crate::batch::DispatchTime;
use crate::context::{Context, DeviceInfo};
use crate::driver_raster::DriverRaster;
use crate::error::Result;
use crate::zbuffer::ZBuffer;
use imsynth_kernel::raster::prepare::prepare;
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
            return Self { runs: 0, median_ns: 0.0, min_ns: 0.0, max_ns: 0.0, relative_spread: 0.0 };
        }
        let median = if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) };
        let (min, max) = (s[0], s[n - 1]);
        Self { runs: n, median_ns: median, min_ns: min, max_ns: max, relative_spread: if median > 0.0 { (max - min) / median } else { 0.0 } }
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
            let samples: Vec<f64> = runs.iter().map(|r| r.iter().filter(|d| d.label == label).map(|d| d.duration_ns).sum()).collect();
            StageStats { stats: Stats::of(&samples), label }
        })
        .collect();
    let totals: Vec<f64> = runs.iter().map(|r| r.iter().map(|d| d.duration_ns).sum()).collect();
    out.push(StageStats { label: "total".into(), stats: Stats::of(&totals) });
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
    /// Share of pixels where the driver's triangle id equals the compute `prim`.
    pub agreement: Option<f64>,
}

impl ZBufferProfile {
    /// Median total compute time.
    #[must_use]
    pub fn total(&self) -> &Stats {
        &self.stages.last().expect("stage_stats always ends with total").stats
    }

    /// Speed of the compute z-buffer relative to the driver (`driver median / compute
    /// median`; above 1 means compute is faster).
    #[must_use]
    pub fn ratio(&self) -> Option<f64> {
        self.driver.as_ref().map(|d| d.median_ns / self.total().median_ns)
    }
}

/// Profiles the compute z-buffer on `scene`: `warmup` untimed renders, then `runs` timed ones,
/// then the driver's rasterizer on the same triangles with the same counts.
///
/// # Errors
/// An invalid scene, a limit, a timeout or a failed Vulkan call.
pub fn profile_zbuffer(ctx: &Context, scene: &Scene, warmup: u32, runs: u32, mut progress: impl FnMut(&str)) -> Result<ZBufferProfile> {
    let zbuffer = ZBuffer::new(ctx)?;
    let runs = runs.max(1);
    for i in 0..warmup {
        progress(&format!("zbuffer warm-up {}/{warmup}", i + 1));
        zbuffer.render(scene)?;
    }
    let mut timed = Vec::new();
    let mut last = None;
    for i in 0..runs {
        progress(&format!("zbuffer run {}/{runs}", i + 1));
        let r = zbuffer.render(scene)?;
        timed.push(r.timings.clone());
        last = Some(r);
    }
    let prepared = prepare(scene)?;
    let (driver, agreement) = match DriverRaster::new(ctx) {
        Ok(d) => {
            progress("driver rasterizer");
            let f = &prepared.frame;
            let run = d.run(&prepared.positions, &prepared.indices, &f.view_proj, f.width, f.height, warmup + runs)?;
            let times = &run.times_ns[warmup as usize..];
            let agreement = last.as_ref().map(|l| {
                let same = run.prim.iter().zip(&l.framebuffer.prim).filter(|(a, b)| a == b).count();
                same as f64 / run.prim.len().max(1) as f64
            });
            (Some(Stats::of(times)), agreement)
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
        driver,
        agreement,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let d = |label: &str, ns: f64| DispatchTime { label: label.into(), start_ns: 0.0, duration_ns: ns };
        let runs = vec![vec![d("a", 1.0), d("b", 10.0)], vec![d("a", 3.0), d("b", 20.0)]];
        let s = stage_stats(&runs);
        assert_eq!(s.iter().map(|x| x.label.as_str()).collect::<Vec<_>>(), ["a", "b", "total"]);
        assert_eq!(s[0].stats.median_ns, 2.0);
        assert_eq!(s[2].stats.median_ns, 17.0);
    }
}
