//! `imsynth diff`: exit 0 within tolerance, 1 over it (an id off by one is caught and its
//! pixel named), 1 for different sizes, 65 for corrupt or foreign files, 74 for missing ones;
//! the JSON report parses and has the documented shape; the heat maps are written.

mod common;

use std::path::{Path, PathBuf};

use common::{assert_code, assert_fails, imsynth, s};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_scene::io::exr::{write_exr, ExrMetadata};
use serde_json::Value;

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli_diff", name)
}

/// A 20x10 image with a gradient, background pixels (Z = +inf, id 0) on the left column.
fn image() -> Framebuffer {
    let (w, h) = (20, 10);
    let mut fb = Framebuffer::new(w, h, [0.0, 0.0, 0.0, 1.0]);
    for y in 0..h {
        for x in 1..w {
            let i = (y * w + x) as usize;
            let (fx, fy) = (x as f32 / w as f32, y as f32 / h as f32);
            fb.color[i] = [fx, fy, 0.5, 1.0];
            fb.depth[i] = 2.0 + fx;
            fb.normal[i] = [0.0, 0.0, 1.0];
            fb.id[i] = 1 + x / 10;
            fb.prim[i] = 1 + x + y * w;
        }
    }
    fb
}

fn save(dir: &Path, name: &str, fb: &Framebuffer) -> String {
    let path = dir.join(name);
    let meta = ExrMetadata {
        device: "test".into(),
        driver: "test".into(),
        scene_hash: 1,
        version: "0".into(),
    };
    write_exr(&path, fb, &meta).unwrap();
    s(&path)
}

fn json(args: &[&str]) -> (i32, Value) {
    let run = imsynth(&[args, &["--json"]].concat(), &[]);
    let value = serde_json::from_str(&run.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}):\n{}\n{}", run.stdout, run.stderr));
    (run.code, value)
}

fn channel<'a>(report: &'a Value, name: &str) -> &'a Value {
    report["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no channel {name} in {report}"))
}

#[test]
fn identical_files_exit_0() {
    let dir = scratch("identical");
    let a = save(&dir, "a.exr", &image());
    let b = save(&dir, "b.exr", &image());
    let run = imsynth(&["diff", &a, &b], &[]);
    assert_code(&run, 0);
    assert!(
        run.stdout.contains("result: within tolerance"),
        "{}",
        run.stdout
    );
    let (code, report) = json(&["diff", &a, &b]);
    assert_eq!(code, 0);
    assert_eq!(report["within_tolerance"], true);
    // +inf depth on both sides counts as equal.
    assert_eq!(channel(&report, "Z")["non_finite_mismatches"], 0);
    assert_eq!(channel(&report, "Z")["max_abs"], 0.0);
}

#[test]
fn id_off_by_one_exits_1_naming_the_pixel() {
    let dir = scratch("id");
    let mut other = image();
    other.id[3 * 20 + 7] += 1;
    let a = save(&dir, "a.exr", &image());
    let b = save(&dir, "b.exr", &other);
    let run = imsynth(&["diff", &a, &b], &[]);
    assert_code(&run, 1);
    assert!(
        run.stdout.contains("1 pixels differ") && run.stdout.contains("first at (7, 3): 1 vs 2"),
        "{}",
        run.stdout
    );
    assert!(
        run.stdout.contains("result: 1 of 10 channels differ (id)"),
        "{}",
        run.stdout
    );
    let (code, report) = json(&["diff", &a, &b]);
    assert_eq!(code, 1);
    let id = channel(&report, "id");
    assert_eq!(id["kind"], "uint");
    assert_eq!(id["passes"], false);
    assert_eq!(id["differing"], 1);
    assert_eq!(id["first"]["at"]["x"], 7);
    assert_eq!(id["first"]["at"]["y"], 3);
    assert_eq!(
        (id["first"]["a"].as_u64(), id["first"]["b"].as_u64()),
        (Some(1), Some(2))
    );
    // Comparing only the colour channels ignores it.
    let colour = imsynth(&["diff", &a, &b, "--channels", "R,G,B,A"], &[]);
    assert_code(&colour, 0);
}

#[test]
fn colour_within_tolerance_passes_and_beyond_fails() {
    let dir = scratch("colour");
    let a = save(&dir, "a.exr", &image());
    let shifted = |d: f32| {
        let mut fb = image();
        fb.color[5 * 20 + 9][1] += d;
        fb
    };
    let under = save(&dir, "under.exr", &shifted(4e-6));
    let over = save(&dir, "over.exr", &shifted(1e-3));
    assert_code(&imsynth(&["diff", &a, &under], &[]), 0);
    let (code, report) = json(&["diff", &a, &over]);
    assert_eq!(code, 1);
    let g = channel(&report, "G");
    assert_eq!(g["kind"], "float");
    assert_eq!(g["over_tolerance"], 1);
    assert_eq!(g["max_at"]["x"], 9);
    assert_eq!(g["max_at"]["y"], 5);
    assert!((g["max_abs"].as_f64().unwrap() - 1e-3).abs() < 1e-6, "{g}");
    assert!(g["psnr_db"].as_f64().unwrap() > 60.0, "{g}");
    assert_eq!(g["tolerance"], 1e-5);
    assert_eq!(channel(&report, "R")["passes"], true);
    let loose = ["diff", &a, &over, "--tolerance", "G=2e-3"];
    assert_code(&imsynth(&loose, &[]), 0);
    let loose_all = ["diff", &a, &over, "--tolerance", "color=2e-3"];
    assert_code(&imsynth(&loose_all, &[]), 0);
}

#[test]
fn nan_against_a_number_differs() {
    let dir = scratch("nan");
    let mut nan = image();
    nan.normal[45][0] = f32::NAN;
    let a = save(&dir, "a.exr", &image());
    let b = save(&dir, "b.exr", &nan);
    let (code, report) = json(&["diff", &a, &b, "--tolerance", "all=1"]);
    assert_eq!(code, 1);
    let n = channel(&report, "normal.X");
    assert_eq!(n["non_finite_mismatches"], 1);
    assert_eq!(n["max_abs"], Value::Null, "infinite error is null in JSON");
}

#[test]
fn mismatched_sizes_exit_1() {
    let dir = scratch("sizes");
    let a = save(&dir, "a.exr", &image());
    let b = save(&dir, "b.exr", &Framebuffer::new(4, 4, [0.0; 4]));
    let run = imsynth(&["diff", &a, &b], &[]);
    assert_code(&run, 1);
    assert!(
        run.stdout
            .contains("the images differ in size: 20x10 and 4x4"),
        "{}",
        run.stdout
    );
    let (code, report) = json(&["diff", &a, &b]);
    assert_eq!(code, 1);
    assert_eq!(report["within_tolerance"], false);
    assert!(report["shape_mismatch"].as_str().unwrap().contains("20x10"));
    assert_eq!(report["channels"].as_array().unwrap().len(), 0);
}

#[test]
fn corrupt_foreign_and_missing_files_exit_65_or_74() {
    let dir = scratch("bad");
    let a = save(&dir, "a.exr", &image());
    let bytes = std::fs::read(&a).unwrap();
    let truncated = dir.join("truncated.exr");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    assert_fails(
        &imsynth(&["diff", &a, &s(&truncated)], &[]),
        65,
        &["truncated.exr"],
    );
    let garbage = dir.join("garbage.exr");
    std::fs::write(&garbage, b"not an exr at all").unwrap();
    assert_fails(
        &imsynth(&["diff", &s(&garbage), &a], &[]),
        65,
        &["garbage.exr"],
    );
    let missing = dir.join("missing.exr");
    assert_fails(
        &imsynth(&["diff", &a, &s(&missing)], &[]),
        74,
        &["cannot read", "missing.exr"],
    );
}

#[test]
fn heat_map_exr_and_png_are_written() {
    let dir = scratch("heat");
    let mut other = image();
    other.color[21][0] += 0.5;
    other.prim[22] += 1;
    let a = save(&dir, "a.exr", &image());
    let b = save(&dir, "b.exr", &other);
    let heat = dir.join("out").join("heat.exr");
    let (code, report) = json(&["diff", &a, &b, "--heatmap", &s(&heat)]);
    assert_eq!(code, 1);
    assert_eq!(report["heatmap"]["exr"], s(&heat));
    assert_eq!(
        image::image_dimensions(heat.with_extension("png")).unwrap(),
        (20, 10)
    );
    let bytes = std::fs::read(&heat).unwrap();
    let meta =
        exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(&bytes), false).unwrap();
    let names: Vec<String> = meta.headers[0]
        .channels
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    assert_eq!(names, ["R", "differs"]);
    let png = image::open(heat.with_extension("png")).unwrap().to_rgba8();
    // The float difference is red-to-yellow, the prim-only one magenta, equal pixels black.
    assert_eq!(png.get_pixel(1, 1).0, [255, 255, 0, 255]);
    assert_eq!(png.get_pixel(2, 1).0, [255, 0, 255, 255]);
    assert_eq!(png.get_pixel(5, 5).0, [0, 0, 0, 255]);
}
