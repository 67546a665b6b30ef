//! `imsynth profile` on lavapipe with a tiny scene, `-n 2 --warmup 1`: the JSON report has
//! the documented shape (schema_version 1) for each kernel and the Chrome trace parses back
//! with one complete event per dispatch per run, runs laid out one after another; where the
//! device can draw, the driver comparison's numbers exist and are finite. Speed is never
//! asserted.

mod common;

use std::path::Path;

use common::{assert_code, imsynth, s, write, TINY};
use serde_json::Value;

/// Profiles `kernel` on TINY with `-n 2 --warmup 1 --json --trace`; returns the report and the
/// trace.
fn profile(kernel: &str) -> (Value, Value) {
    let dir = common::scratch("cli_profile", kernel);
    profile_scene(kernel, &write(&dir, "tiny.toml", TINY), &dir)
}

/// `imsynth profile KERNEL SCENE --json --trace` (validation on): the report and the trace.
fn profile_scene(kernel: &str, scene: &str, dir: &Path) -> (Value, Value) {
    let trace = dir.join("trace.json");
    let args = [
        "profile",
        kernel,
        scene,
        "-n",
        "2",
        "--warmup",
        "1",
        "--json",
        "--trace",
        &s(&trace),
    ];
    let run = imsynth(&args, &[("IMSYNTH_VALIDATION", "1")]);
    assert_code(&run, 0);
    assert!(
        !run.stderr.contains("validation layer reported"),
        "{}",
        run.stderr
    );
    let report: Value = serde_json::from_str(&run.stdout)
        .unwrap_or_else(|e| panic!("report is not JSON ({e}):\n{}", run.stdout));
    (report, read_json(&trace))
}

/// Whether the device `imsynth profile` picks (IMSYNTH_DEVICE unset) can run the driver's
/// rasterizer: its queue family has graphics and the device has `geometryShader`.
fn device_draws() -> bool {
    let ctx = imsynth_vk::Context::new(&imsynth_vk::ContextOptions::default())
        .unwrap_or_else(|e| panic!("the profile tests need a Vulkan device: {e}"));
    // SAFETY: the physical device belongs to the context's instance, alive here.
    let families = unsafe {
        ctx.instance()
            .get_physical_device_queue_family_properties(ctx.physical_device())
    };
    let graphics = families[ctx.queue().1 as usize]
        .queue_flags
        .contains(ash::vk::QueueFlags::GRAPHICS);
    graphics && ctx.info().geometry_shader
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// Checks the common part of the report and returns the one profile.
fn check_report<'a>(report: &'a Value, kernel: &str) -> &'a Value {
    assert_eq!(report["schema_version"], 1);
    assert!(report["imsynth_version"].is_string());
    let device = &report["device"];
    for key in ["name", "kind", "driver", "api_version"] {
        assert!(!device[key].as_str().unwrap().is_empty(), "device.{key}");
    }
    assert!(num(&device["timestamp_period_ns"]) > 0.0);
    assert_eq!(
        (report["runs"].as_u64(), report["warmup"].as_u64()),
        (Some(2), Some(1))
    );
    let profiles = report["profiles"].as_array().unwrap();
    assert_eq!(profiles.len(), 1);
    let p = &profiles[0];
    assert_eq!(p["kernel"], kernel);
    assert!(p["scene"].as_str().unwrap().ends_with("tiny.toml"));
    assert_eq!(
        (p["width"].as_u64(), p["height"].as_u64()),
        (Some(24), Some(16))
    );
    assert_eq!(p["pixels"], 24 * 16);
    assert!(p["triangles"].as_u64().unwrap() > 0);
    let stages = p["stages"].as_array().unwrap();
    assert!(stages.len() >= 2);
    assert_eq!(stages.last().unwrap()["label"], "total");
    for st in stages {
        assert_eq!(st["runs"], 2, "{st}");
        let (lo, mid, hi) = (
            num(&st["min_ns"]),
            num(&st["median_ns"]),
            num(&st["max_ns"]),
        );
        assert!(lo <= mid && mid <= hi, "{st}");
        assert!(num(&st["relative_spread"]) >= 0.0);
    }
    for t in p["throughput"].as_array().unwrap() {
        for key in ["count", "median_ns", "per_second", "value"] {
            assert!(num(&t[key]) >= 0.0, "{t}");
        }
        assert!(
            (num(&t["value"]) * 1e6 - num(&t["per_second"])).abs() <= 1e-6 * num(&t["per_second"])
        );
    }
    for other in ["zbuffer", "raytrace", "deform"] {
        assert_eq!(p[other].is_null(), other != kernel, "{other}");
    }
    p
}

fn units(p: &Value) -> Vec<(String, String)> {
    p["throughput"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["quantity"].as_str().unwrap().into(),
                t["unit"].as_str().unwrap().into(),
            )
        })
        .collect()
}

/// The complete events of the trace, checked field by field; per thread, in file order.
fn check_trace(trace: &Value, report: &Value) -> Vec<Value> {
    let events = trace["traceEvents"].as_array().unwrap();
    let complete: Vec<Value> = events.iter().filter(|e| e["ph"] == "X").cloned().collect();
    for e in &complete {
        assert!(e["name"].is_string() && e["cat"].is_string(), "{e}");
        assert!(num(&e["ts"]) >= 0.0 && num(&e["dur"]) >= 0.0, "{e}");
        assert_eq!(e["pid"], 1);
        assert!(e["tid"].as_u64().is_some() && e["args"].is_object(), "{e}");
    }
    assert!(events
        .iter()
        .any(|e| e["ph"] == "M" && e["name"] == "process_name"));
    // Runs follow each other on a thread: every event of a run starts at or after the end of
    // every event of the run before (runs are told apart by args.run changing).
    for tid in [1, 2] {
        let mut previous_end = f64::NEG_INFINITY;
        let (mut run_end, mut run) = (f64::NEG_INFINITY, None);
        for e in complete.iter().filter(|e| e["tid"] == tid) {
            if run != Some(&e["args"]["run"]) {
                previous_end = run_end;
                run = Some(&e["args"]["run"]);
            }
            let (ts, dur) = (num(&e["ts"]), num(&e["dur"]));
            assert!(
                ts >= previous_end - 1e-6,
                "tid {tid}: {e} starts before {previous_end}"
            );
            run_end = run_end.max(ts + dur);
        }
    }
    // One event per dispatch (stage label, without the total) per timed run.
    let p = &report["profiles"][0];
    let stages = p["stages"].as_array().unwrap().len() - 1;
    let compute = complete.iter().filter(|e| e["cat"] == "compute").count();
    assert_eq!(compute, 2 * stages);
    complete
}

#[test]
fn profile_zbuffer_json_and_trace() {
    let (report, trace) = profile("zbuffer");
    let p = check_report(&report, "zbuffer");
    assert_eq!(
        units(p),
        [
            ("triangles".into(), "Mtriangles/s".into()),
            ("pixels".into(), "Mpixels/s".into())
        ]
    );
    let z = &p["zbuffer"];
    let trusted = z["timestamps_trusted"]
        .as_bool()
        .expect("timestamps_trusted");
    if !trusted {
        assert_eq!(z["driver_over_compute"], z["wall"]["driver_over_compute"]);
    }
    // The driver comparison is there exactly where the device can draw (issue 19 item 8):
    // lavapipe can, so CI always checks its numbers.
    let draws = device_draws();
    assert_eq!(!z["driver"].is_null(), draws, "driver: {}", z["driver"]);
    if draws {
        assert_eq!(z["driver"]["runs"], 2);
        for key in ["median_ns", "min_ns", "max_ns"] {
            let v = num(&z["driver"][key]);
            assert!(v.is_finite() && v > 0.0, "driver.{key} = {v}");
        }
        assert!(num(&z["driver"]["relative_spread"]).is_finite());
        let agreement = num(&z["agreement"]);
        assert!((0.9..=1.0).contains(&agreement), "agreement {agreement}");
        let ratio = num(&z["driver_over_compute"]);
        assert!(
            ratio.is_finite() && ratio > 0.0,
            "driver_over_compute {ratio}"
        );
        let wall = num(&z["wall"]["driver_median_ns"]);
        assert!(
            wall.is_finite() && wall > 0.0,
            "wall.driver_median_ns {wall}"
        );
    }
    let events = check_trace(&trace, &report);
    let labels: Vec<&str> = events.iter().filter_map(|e| e["name"].as_str()).collect();
    assert!(labels.contains(&"zbuffer.resolve"), "{labels:?}");
    let run1 = events
        .iter()
        .filter(|e| e["args"]["run"] == 1 && e["tid"] == 1)
        .count();
    assert_eq!(run1 * 2, events.iter().filter(|e| e["tid"] == 1).count());
}

#[test]
fn profile_raytrace_json_separates_primary_and_shadow_rays() {
    let (report, trace) = profile("raytrace");
    let p = check_report(&report, "raytrace");
    assert_eq!(
        units(p),
        [
            ("pixels".into(), "Mpixels/s".into()),
            ("primary_rays".into(), "Mrays/s".into()),
            ("shadow_rays".into(), "Mrays/s".into())
        ]
    );
    let rt = &p["raytrace"];
    assert_eq!(rt["primary"]["rays"], 24 * 16);
    assert_eq!(rt["lights"], 1);
    assert_eq!(
        (rt["max_depth"].as_u64(), rt["shadows"].as_bool()),
        (Some(4), Some(true))
    );
    let shadow_rays = rt["shadow"]["rays"].as_u64().unwrap();
    assert!(shadow_rays > 0 && shadow_rays <= 24 * 16, "{shadow_rays}");
    assert!(rt["bvh"]["nodes"].as_u64().unwrap() > 0);
    let events = check_trace(&trace, &report);
    assert_eq!(events.iter().filter(|e| e["cat"] == "rays").count(), 4);
}

#[test]
fn profile_deform_json_reports_vertices() {
    let (report, trace) = profile("deform");
    let p = check_report(&report, "deform");
    assert_eq!(units(p), [("vertices".into(), "Mvertices/s".into())]);
    assert_eq!(p["throughput"][0]["count"], p["vertices"]);
    assert_eq!(p["deform"]["records"], 2);
    assert_eq!(p["deform"]["normals"], true);
    check_trace(&trace, &report);
}

#[test]
fn profile_deform_of_an_animated_scene_times_its_own_stacks() {
    // tests/reference/deformations.toml: five deformed objects with 2 + 4 + 1 + 1 + 1
    // deformations, one dispatch each (labelled by object), at frame 0.
    let dir = common::scratch("cli_profile", "deform-scene");
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/reference/deformations.toml"
    );
    let (report, trace) = profile_scene("deform", scene, &dir);
    let p = &report["profiles"][0];
    assert_eq!(p["kernel"], "deform");
    assert!(p["scene"].as_str().unwrap().ends_with("deformations.toml"));
    assert_eq!(p["deform"]["records"], 9);
    assert_eq!(p["throughput"][0]["count"], p["vertices"]);
    let stages: Vec<&str> = p["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["label"].as_str().unwrap())
        .collect();
    assert_eq!(
        stages,
        [
            "deform.apply_selection[0]",
            "deform.apply_selection[1]",
            "deform.apply_ffd[2]",
            "deform.apply_cylindrical[3]",
            "deform.apply_drag[4]",
            "total"
        ]
    );
    check_trace(&trace, &report);
}

#[test]
fn profile_text_names_device_timestamp_period_and_stages() {
    let dir = common::scratch("cli_profile", "text");
    let scene = write(&dir, "tiny.toml", TINY);
    let run = imsynth(
        &["profile", "zbuffer", &scene, "-n", "2", "--warmup", "0"],
        &[],
    );
    assert_code(&run, 0);
    for fragment in [
        "device: ",
        "driver: ",
        "timestampPeriod",
        "median ms",
        "total",
        "Mtriangles/s",
        "Mpixels/s",
    ] {
        assert!(
            run.stdout.contains(fragment),
            "{fragment} missing:\n{}",
            run.stdout
        );
    }
}
