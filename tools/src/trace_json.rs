//! `imsynth profile --trace FILE.json`: the timed dispatches as a Chrome trace-event file
//! (the JSON object format of the Trace Event Format, read by chrome://tracing, Perfetto and
//! speedscope).
//!
//! ```text
//! { "traceEvents": [
//!     { "name": "process_name", "ph": "M", "pid": 1, "tid": 0,
//!       "args": { "name": "zbuffer on small" } },
//!     { "name": "thread_name", "ph": "M", "pid": 1, "tid": 1, "args": { "name": "GPU compute" } },
//!     { "name": "zbuffer.raster_small", "cat": "compute", "ph": "X",
//!       "ts": 12.5, "dur": 3.25,            // microseconds
//!       "pid": 1, "tid": 1,
//!       "args": { "run": 0, "dispatch": 2, "kernel": "zbuffer", "scene": "small",
//!                 "start_ns": 12500.0, "duration_ns": 3250.0 } },
//!     ... ],
//!   "displayTimeUnit": "ns" }
//! ```
//!
//! One process (`pid`, from 1) per profiled kernel and scene. Thread 1 holds the compute
//! kernels, thread 2 the driver rasterizer's draws (z-buffer only). There is one complete
//! event (`"ph": "X"`) per dispatch per timed run: within a run a dispatch starts at its
//! `DispatchTime::start_ns` (GPU timestamps from the run's first dispatch), and the runs are
//! laid out one after another on their thread (each starts where the previous one's last
//! dispatch ended), phase after phase (ray tracer: full renders, then the primary-ray and the
//! shadow-ray batches; category `compute`, `rays` or `driver`). `ts` and `dur` are
//! microseconds; `args` repeats the exact nanoseconds.

use std::path::Path;

use serde::Serialize;
use serde_json::{json, Value};

use crate::profile_report::{KernelReport, ProfileReport};
use imsynth_scene::io::atomic_write::write_bytes_atomically;
use imsynth_scene::Error;

/// A whole trace file.
#[derive(Clone, Debug, Serialize)]
pub struct TraceFile {
    /// The events.
    #[serde(rename = "traceEvents")]
    pub trace_events: Vec<TraceEvent>,
    /// How viewers display times.
    #[serde(rename = "displayTimeUnit")]
    pub display_time_unit: &'static str,
}

/// One trace event.
#[derive(Clone, Debug, Serialize)]
pub struct TraceEvent {
    /// Dispatch label, or the metadata kind.
    pub name: String,
    /// Category (`compute`, `rays`, `driver`), absent on metadata.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cat: Option<&'static str>,
    /// Phase: `X` complete event, `M` metadata.
    pub ph: &'static str,
    /// Start, microseconds (complete events).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ts: Option<f64>,
    /// Duration, microseconds (complete events).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dur: Option<f64>,
    /// Process.
    pub pid: u32,
    /// Thread.
    pub tid: u32,
    /// Details.
    pub args: Value,
}

fn metadata(kind: &str, pid: u32, tid: u32, name: &str) -> TraceEvent {
    TraceEvent {
        name: kind.into(),
        cat: None,
        ph: "M",
        ts: None,
        dur: None,
        pid,
        tid,
        args: json!({ "name": name }),
    }
}

/// The events of one profile as process `pid`.
fn profile_events(p: &KernelReport, pid: u32, out: &mut Vec<TraceEvent>) {
    out.push(metadata(
        "process_name",
        pid,
        0,
        &format!("{} on {}", p.kernel, p.scene),
    ));
    let mut threads: Vec<u32> = p.phases.iter().map(|ph| ph.thread).collect();
    threads.sort_unstable();
    threads.dedup();
    for tid in threads {
        let name = if tid == 1 {
            "GPU compute"
        } else {
            "driver rasterizer"
        };
        out.push(metadata("thread_name", pid, tid, name));
        let mut cursor_ns = 0.0_f64;
        for phase in p.phases.iter().filter(|ph| ph.thread == tid) {
            for (run, dispatches) in phase.runs.iter().enumerate() {
                let mut end_ns = 0.0_f64;
                for (k, d) in dispatches.iter().enumerate() {
                    let start = cursor_ns + d.start_ns;
                    end_ns = end_ns.max(d.start_ns + d.duration_ns);
                    out.push(TraceEvent {
                        name: d.label.clone(),
                        cat: Some(phase.category),
                        ph: "X",
                        ts: Some(start / 1e3),
                        dur: Some(d.duration_ns / 1e3),
                        pid,
                        tid,
                        args: json!({
                            "run": run,
                            "dispatch": k,
                            "kernel": p.kernel,
                            "scene": p.scene,
                            "start_ns": d.start_ns,
                            "duration_ns": d.duration_ns,
                        }),
                    });
                }
                cursor_ns += end_ns;
            }
        }
    }
}

/// The trace of every profile of `report`.
#[must_use]
pub fn trace_file(report: &ProfileReport) -> TraceFile {
    let mut trace_events = Vec::new();
    for (i, p) in report.profiles.iter().enumerate() {
        profile_events(p, i as u32 + 1, &mut trace_events);
    }
    TraceFile {
        trace_events,
        display_time_unit: "ns",
    }
}

/// Writes [`trace_file`] of `report` to `path` atomically.
///
/// # Errors
/// The file cannot be written (74), or serialisation fails (70).
pub fn write_trace(path: &Path, report: &ProfileReport) -> Result<(), Error> {
    let bytes = serde_json::to_vec(&trace_file(report))
        .map_err(|e| Error::Internal(format!("cannot serialise the trace: {e}")))?;
    write_bytes_atomically(path, &bytes)?;
    Ok(())
}
