//! The report of `imsynth profile`: built from the GPU profiles of `imsynth_vk::profile`,
//! printed as text or as JSON, and laid out as a Chrome trace ([`crate::trace_json`]).
//!
//! The JSON schema (`schema_version` 1) and the trace format are described once, in
//! `docs/profile.md`; `tests` in this module and `tools/tests/cli_profile.rs` hold this code to it.

use imsynth_vk::profile::{
    per_second, DeformProfile, RayQueryProfile, RayTraceProfile, StageStats, Stats, ZBufferProfile,
    TIMESTAMP_TRUST_FACTOR,
};
use imsynth_vk::{DeviceInfo, DispatchTime};
use serde::Serialize;

/// The version of the JSON layout described in the module docs.
pub const SCHEMA_VERSION: u32 = 1;

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct ProfileReport {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The program version.
    pub imsynth_version: String,
    /// The device every profile ran on.
    pub device: DeviceReport,
    /// Untimed runs.
    pub warmup: u32,
    /// Timed runs.
    pub runs: u32,
    /// One per kernel and scene.
    pub profiles: Vec<KernelReport>,
}

/// The device.
#[derive(Clone, Debug, Serialize)]
pub struct DeviceReport {
    /// `deviceName`.
    pub name: String,
    /// Device type.
    pub kind: String,
    /// `driverName` and `driverInfo`.
    pub driver: String,
    /// Vulkan API version.
    pub api_version: String,
    /// `timestampPeriod`: nanoseconds per timestamp tick.
    pub timestamp_period_ns: f64,
}

impl From<&DeviceInfo> for DeviceReport {
    fn from(d: &DeviceInfo) -> Self {
        Self {
            name: d.name.clone(),
            kind: d.kind.clone(),
            driver: d.driver.clone(),
            api_version: d.api_version.clone(),
            timestamp_period_ns: f64::from(d.timestamp_period_ns),
        }
    }
}

/// Statistics of one quantity over the timed runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StatsReport {
    /// Samples.
    pub runs: usize,
    /// Median.
    pub median_ns: f64,
    /// Minimum.
    pub min_ns: f64,
    /// Maximum.
    pub max_ns: f64,
    /// `(max - min) / median`.
    pub relative_spread: f64,
}

impl From<&Stats> for StatsReport {
    fn from(s: &Stats) -> Self {
        Self {
            runs: s.runs,
            median_ns: s.median_ns,
            min_ns: s.min_ns,
            max_ns: s.max_ns,
            relative_spread: s.relative_spread,
        }
    }
}

/// One stage (dispatch label) or the total.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StageReport {
    /// The dispatch label, or `total`.
    pub label: String,
    /// Its statistics.
    #[serde(flatten)]
    pub stats: StatsReport,
}

/// A throughput.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Throughput {
    /// What is counted.
    pub quantity: &'static str,
    /// Items per run.
    pub count: u64,
    /// Median time of a run's items.
    pub median_ns: f64,
    /// `count / median`.
    pub per_second: f64,
    /// The unit of `value`.
    pub unit: &'static str,
    /// `per_second / 1e6`.
    pub value: f64,
}

impl Throughput {
    fn new(quantity: &'static str, unit: &'static str, count: u64, median_ns: f64) -> Self {
        let per_second = per_second(count, median_ns);
        Self {
            quantity,
            count,
            median_ns,
            per_second,
            unit,
            value: per_second / 1e6,
        }
    }
}

/// The z-buffer's comparison with the driver's rasterizer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ZBufferExtra {
    /// The driver's draw times (`None`: the device lacks the features it needs).
    pub driver: Option<StatsReport>,
    /// Driver median / compute median: from the GPU timestamps when `timestamps_trusted`,
    /// else from the wall clock.
    pub driver_over_compute: Option<f64>,
    /// Whether the GPU timestamps agree with the wall clock within
    /// `imsynth_vk::profile::TIMESTAMP_TRUST_FACTOR` (compute and driver).
    pub timestamps_trusted: bool,
    /// Share of pixels where both found the same triangle.
    pub agreement: Option<f64>,
    /// Host wall-clock times of whole frames (uploads and read-back included).
    pub wall: WallClock,
}

/// Host wall-clock medians of whole frames, a check on the GPU timestamps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WallClock {
    /// Compute z-buffer frame (flattening, uploads, dispatches, read-back).
    pub compute_median_ns: f64,
    /// Driver-rasterizer frame (uploads, draw, read-back).
    pub driver_median_ns: Option<f64>,
    /// Driver median / compute median.
    pub driver_over_compute: Option<f64>,
}

/// The BVH of a ray-tracing profile.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BvhReport {
    /// Internal nodes.
    pub nodes: u32,
    /// Non-empty leaves.
    pub leaves: u32,
    /// Depth of the deepest leaf.
    pub depth: u32,
    /// Most triangles in a leaf.
    pub max_leaf_triangles: u32,
    /// SAH cost.
    pub sah_cost: f64,
    /// CPU build time, wall clock, milliseconds.
    pub build_ms: f64,
}

/// A batch of ray queries.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RaysReport {
    /// Rays per run.
    pub rays: u64,
    /// Their GPU time.
    #[serde(flatten)]
    pub stats: StatsReport,
}

impl From<&RayQueryProfile> for RaysReport {
    fn from(q: &RayQueryProfile) -> Self {
        Self {
            rays: q.rays,
            stats: (&q.stats).into(),
        }
    }
}

/// The ray tracer's extra facts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RayTraceExtra {
    /// Lights (shadow rays per primary hit).
    pub lights: u64,
    /// Bounces after the primary hit.
    pub max_depth: u32,
    /// Whether shadow rays were cast.
    pub shadows: bool,
    /// The BVH.
    pub bvh: BvhReport,
    /// Primary rays alone.
    pub primary: RaysReport,
    /// Shadow rays alone.
    pub shadow: Option<RaysReport>,
}

/// The deformation's extra facts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DeformExtra {
    /// Records in the stack.
    pub records: u64,
    /// Whether normals were deformed.
    pub normals: bool,
}

/// A sequence of timed runs on one timeline row of the Chrome trace.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    /// Trace category (`compute`, `rays`, `driver`).
    pub category: &'static str,
    /// Trace thread: 1 for the compute kernels, 2 for the driver's graphics pipeline.
    pub thread: u32,
    /// Each run's dispatches (start relative to the run).
    pub runs: Vec<Vec<DispatchTime>>,
}

/// One kernel on one scene.
#[derive(Clone, Debug, Serialize)]
pub struct KernelReport {
    /// The kernel's name.
    pub kernel: &'static str,
    /// The scene's name or path.
    pub scene: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// `width * height`.
    pub pixels: u64,
    /// Triangles.
    pub triangles: u64,
    /// Vertices (deformed vertices for `deform`, else the scene's).
    pub vertices: u64,
    /// Per stage, `total` last.
    pub stages: Vec<StageReport>,
    /// Throughputs.
    pub throughput: Vec<Throughput>,
    /// `zbuffer` only.
    pub zbuffer: Option<ZBufferExtra>,
    /// `raytrace` only.
    pub raytrace: Option<RayTraceExtra>,
    /// `deform` only.
    pub deform: Option<DeformExtra>,
    /// The dispatch timelines (for [`crate::trace_json`]; not in the JSON report).
    #[serde(skip)]
    pub phases: Vec<Phase>,
}

/// What a profile ran on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneFacts {
    /// Name or path.
    pub name: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Vertices of the flattened scene.
    pub vertices: u64,
}

fn stages(s: &[StageStats]) -> Vec<StageReport> {
    s.iter()
        .map(|s| StageReport {
            label: s.label.clone(),
            stats: (&s.stats).into(),
        })
        .collect()
}

/// The total's median (0 when there are no stages).
fn total_median(s: &[StageStats]) -> f64 {
    s.last().map_or(0.0, |t| t.stats.median_ns)
}

fn finite(v: Option<f64>) -> Option<f64> {
    v.filter(|x| x.is_finite())
}

fn compute(runs: &[Vec<DispatchTime>], category: &'static str) -> Phase {
    Phase {
        category,
        thread: 1,
        runs: runs.to_vec(),
    }
}

impl KernelReport {
    fn base(kernel: &'static str, scene: &SceneFacts, triangles: u64, s: &[StageStats]) -> Self {
        Self {
            kernel,
            scene: scene.name.clone(),
            width: scene.width,
            height: scene.height,
            pixels: u64::from(scene.width) * u64::from(scene.height),
            triangles,
            vertices: scene.vertices,
            stages: stages(s),
            throughput: Vec::new(),
            zbuffer: None,
            raytrace: None,
            deform: None,
            phases: Vec::new(),
        }
    }

    /// The report of a z-buffer profile.
    #[must_use]
    pub fn zbuffer(scene: &SceneFacts, p: &ZBufferProfile) -> Self {
        let mut r = Self::base("zbuffer", scene, p.triangles, &p.stages);
        let t = total_median(&p.stages);
        r.throughput = vec![
            Throughput::new("triangles", "Mtriangles/s", p.triangles, t),
            Throughput::new("pixels", "Mpixels/s", p.pixels, t),
        ];
        r.zbuffer = Some(ZBufferExtra {
            driver: p.driver.as_ref().map(Into::into),
            driver_over_compute: finite(p.ratio()),
            timestamps_trusted: p.timestamps_trusted(),
            agreement: p.agreement,
            wall: WallClock {
                compute_median_ns: p.wall.median_ns,
                driver_median_ns: p.driver_wall.as_ref().map(|d| d.median_ns),
                driver_over_compute: finite(p.wall_ratio()),
            },
        });
        r.phases.push(compute(&p.runs, "compute"));
        if let Some(times) = &p.driver_times {
            let runs = times
                .iter()
                .map(|&ns| {
                    vec![DispatchTime {
                        label: "driver.draw".into(),
                        start_ns: 0.0,
                        duration_ns: ns,
                    }]
                })
                .collect();
            r.phases.push(Phase {
                category: "driver",
                thread: 2,
                runs,
            });
        }
        r
    }

    /// The report of a ray-tracer profile traced with `max_depth` and `shadows`.
    #[must_use]
    pub fn raytrace(scene: &SceneFacts, p: &RayTraceProfile, max_depth: u32) -> Self {
        let mut r = Self::base("raytrace", scene, p.triangles, &p.stages);
        r.throughput = vec![Throughput::new(
            "pixels",
            "Mpixels/s",
            p.pixels,
            total_median(&p.stages),
        )];
        let rays = |quantity, q: &RayQueryProfile| {
            Throughput::new(quantity, "Mrays/s", q.rays, q.stats.median_ns)
        };
        r.throughput.push(rays("primary_rays", &p.primary));
        r.phases.push(compute(&p.runs, "compute"));
        r.phases.push(compute(&p.primary.runs, "rays"));
        if let Some(shadow) = &p.shadow {
            r.throughput.push(rays("shadow_rays", shadow));
            r.phases.push(compute(&shadow.runs, "rays"));
        }
        let b = &p.bvh;
        r.raytrace = Some(RayTraceExtra {
            lights: p.lights,
            max_depth,
            shadows: p.shadow.is_some(),
            bvh: BvhReport {
                nodes: b.nodes,
                leaves: b.leaves,
                depth: b.depth,
                max_leaf_triangles: b.max_leaf_triangles,
                sah_cost: b.sah_cost,
                build_ms: b.build_seconds * 1e3,
            },
            primary: (&p.primary).into(),
            shadow: p.shadow.as_ref().map(Into::into),
        });
        r
    }

    /// The report of a deformation profile.
    #[must_use]
    pub fn deform(scene: &SceneFacts, triangles: u64, p: &DeformProfile) -> Self {
        let mut r = Self::base("deform", scene, triangles, &p.stages);
        r.vertices = p.vertices;
        r.throughput = vec![Throughput::new(
            "vertices",
            "Mvertices/s",
            p.vertices,
            total_median(&p.stages),
        )];
        r.deform = Some(DeformExtra {
            records: p.records,
            normals: p.normals,
        });
        r.phases.push(compute(&p.runs, "compute"));
        r
    }
}

/// Milliseconds with enough digits for sub-microsecond stages.
fn ms(ns: f64) -> String {
    format!("{:.4}", ns / 1e6)
}

/// The text lines of a statistics row.
fn stats_row(label: &str, s: &StatsReport) -> String {
    format!(
        "  {label:<28} {:>11} {:>11} {:>11} {:>7.1}%",
        ms(s.median_ns),
        ms(s.min_ns),
        ms(s.max_ns),
        s.relative_spread * 100.0
    )
}

/// A rate with about four significant digits (scientific below 0.01).
fn rate(v: f64) -> String {
    if v == 0.0 || v >= 100.0 {
        format!("{v:.1}")
    } else if v >= 0.01 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// Percent with two decimals, or `n/a`.
fn percent(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |v| format!("{:.2}%", v * 100.0))
}

impl ProfileReport {
    /// The human-readable report.
    #[must_use]
    pub fn to_text(&self) -> String {
        let d = &self.device;
        let mut out = vec![
            format!("device: {} ({})", d.name, d.kind),
            format!("driver: {}", d.driver),
            format!(
                "Vulkan API {}; timestampPeriod {} ns",
                d.api_version, d.timestamp_period_ns
            ),
            format!(
                "{} timed runs after {} warm-up runs; GPU timestamps; spread = (max - min) / median",
                self.runs, self.warmup
            ),
        ];
        for p in &self.profiles {
            out.push(String::new());
            out.push(format!(
                "{} on {} ({}x{}, {} triangles, {} vertices)",
                p.kernel, p.scene, p.width, p.height, p.triangles, p.vertices
            ));
            out.push(format!(
                "  {:<28} {:>11} {:>11} {:>11} {:>8}",
                "stage", "median ms", "min ms", "max ms", "spread"
            ));
            out.extend(p.stages.iter().map(|s| stats_row(&s.label, &s.stats)));
            if let Some(rt) = &p.raytrace {
                out.push(stats_row("primary rays (alone)", &rt.primary.stats));
                if let Some(s) = &rt.shadow {
                    out.push(stats_row("shadow rays (alone)", &s.stats));
                }
            }
            let rates: Vec<String> = p
                .throughput
                .iter()
                .map(|t| format!("{} {} ({})", rate(t.value), t.unit, t.quantity))
                .collect();
            out.push(format!("  throughput: {}", rates.join(", ")));
            if let Some(z) = &p.zbuffer {
                if !z.timestamps_trusted {
                    out.push(format!(
                        "  WARNING: the GPU timestamps disagree with the wall clock by more than {TIMESTAMP_TRUST_FACTOR}x: untrusted; the driver / compute ratio below is from the wall clock"
                    ));
                }
                match &z.driver {
                    Some(s) => {
                        out.push(stats_row("driver rasterizer", s));
                        out.push(format!(
                            "  driver / compute median: {}; same triangle on {} of pixels",
                            z.driver_over_compute
                                .map_or("n/a".into(), |r| format!("{r:.3}")),
                            percent(z.agreement)
                        ));
                    }
                    None => out.push("  driver rasterizer: not available on this device".into()),
                }
                let w = &z.wall;
                out.push(format!(
                    "  wall clock per frame (uploads and read-back included): compute {:.3} ms, driver {}; driver / compute {}",
                    w.compute_median_ns / 1e6,
                    w.driver_median_ns.map_or("n/a".into(), |d| format!("{:.3} ms", d / 1e6)),
                    w.driver_over_compute.map_or("n/a".into(), |r| format!("{r:.3}")),
                ));
            }
            if let Some(rt) = &p.raytrace {
                let b = &rt.bvh;
                out.push(format!(
                    "  BVH: {} nodes, {} leaves, depth {}, <= {} triangles per leaf, SAH {:.2}, built in {:.1} ms (CPU)",
                    b.nodes, b.leaves, b.depth, b.max_leaf_triangles, b.sah_cost, b.build_ms
                ));
                out.push(format!(
                    "  {} primary rays, {} shadow rays ({} light(s)), max depth {}",
                    rt.primary.rays,
                    rt.shadow.as_ref().map_or(0, |s| s.rays),
                    rt.lights,
                    rt.max_depth
                ));
            }
            if let Some(df) = &p.deform {
                out.push(format!(
                    "  {} records, normals {}",
                    df.records,
                    if df.normals {
                        "deformed"
                    } else {
                        "not deformed"
                    }
                ));
            }
        }
        out.join("\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn throughput_is_count_over_median() {
        let t = Throughput::new("triangles", "Mtriangles/s", 2_000_000, 1e9);
        assert_eq!((t.per_second, t.value), (2e6, 2.0));
        assert_eq!(Throughput::new("x", "u", 5, 0.0).per_second, 0.0);
    }
}
