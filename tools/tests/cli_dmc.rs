//! `imsynth dmc generate` and `imsynth dmc read`: a code rendered on a plane, a cylinder and a
//! sphere
//! reads back as its text (and as JSON with the ground truth's module matrix); no symbol,
//! a truncated image and bad options fail with one line and the documented exit code.

mod common;

use common::{assert_code, assert_fails, imsynth, s, scratch};

fn generate(dir: &std::path::Path, name: &str, extra: &[&str]) -> String {
    let out = s(&dir.join(name));
    let mut args = vec!["dmc", "generate", "--out", &out];
    args.extend_from_slice(extra);
    let run = imsynth(&args, &[]);
    assert_code(&run, 0);
    out
}

#[test]
fn generated_codes_read_back() {
    let dir = scratch("cli_dmc", "round_trip");
    for (name, extra, radius) in [
        (
            "plane.png",
            &[
                "--text",
                "PLANE-17",
                "--surface",
                "plane",
                "--view-angle",
                "25",
            ][..],
            None,
        ),
        (
            "cylinder.png",
            &["--text", "CYL-17", "--surface", "cylinder", "--arc", "0.8"][..],
            Some("12.5"),
        ),
        (
            "sphere.png",
            &["--text", "SPHERE-17", "--surface", "sphere", "--arc", "0.4"][..],
            Some("25"),
        ),
    ] {
        let img = generate(&dir, name, extra);
        let truth: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(format!("{img}.json")).unwrap()).unwrap();
        let text = truth["text"].as_str().unwrap().to_string();
        let mut args = vec!["dmc", "read", &img, "--symbol-size", "10"];
        if let Some(r) = radius {
            args.extend_from_slice(&["--radius", r]);
        }
        let run = imsynth(&args, &[]);
        assert_code(&run, 0);
        assert_eq!(run.stdout.trim(), text, "{name}");
        args.push("--json");
        let run = imsynth(&args, &[]);
        assert_code(&run, 0);
        let read: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
        assert_eq!(read["text"], truth["text"], "{name}");
        assert_eq!(read["modules"], truth["modules"], "{name}");
        assert_eq!(
            read["control_points"].as_array().unwrap().len(),
            15,
            "{name}"
        );
    }
}

#[test]
fn bad_input_fails_with_one_line() {
    let dir = scratch("cli_dmc", "bad");
    // No symbol: a uniform image.
    let blank = s(&dir.join("blank.png"));
    image::GrayImage::from_pixel(64, 64, image::Luma([200u8]))
        .save(&blank)
        .unwrap();
    let run = imsynth(&["dmc", "read", &blank, "--symbol-size", "10"], &[]);
    assert_fails(&run, 65, &["no symbol found"]);
    // A truncated PNG.
    let img = generate(&dir, "code.png", &["--text", "TRUNC", "--surface", "plane"]);
    let bytes = std::fs::read(&img).unwrap();
    let cut = s(&dir.join("cut.png"));
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let run = imsynth(&["dmc", "read", &cut, "--symbol-size", "10"], &[]);
    assert_fails(&run, 65, &["cut.png"]);
    // A missing file.
    let run = imsynth(
        &[
            "dmc",
            "read",
            &s(&dir.join("none.png")),
            "--symbol-size",
            "10",
        ],
        &[],
    );
    assert_fails(&run, 74, &["none.png"]);
    // A sphere without a radius, a negative size.
    let run = imsynth(
        &[
            "dmc",
            "read",
            &img,
            "--symbol-size",
            "10",
            "--surface",
            "sphere",
        ],
        &[],
    );
    assert_fails(&run, 2, &["radius"]);
    let run = imsynth(&["dmc", "read", &img, "--symbol-size=-1"], &[]);
    assert_fails(&run, 2, &["symbol_size"]);
    // Text too long for the largest symbol; nothing is written.
    let long = "X".repeat(4000);
    let out = dir.join("long.png");
    let run = imsynth(
        &["dmc", "generate", "--text", &long, "--out", &s(&out)],
        &[],
    );
    assert_fails(&run, 2, &["too long"]);
    assert!(!out.exists());
}

#[test]
fn the_study_writes_its_table_json_and_plot() {
    // Two cases the reader reads (a plane and a sphere at arc/R 0.4) and one it does not (a
    // sphere at 1.3): the table, the JSON rows and the plot are written together, and the
    // scores are those of the reading.
    let dir = scratch("cli_dmc", "study");
    let out = dir.join("study");
    let run = imsynth(
        &[
            "dmc",
            "study",
            "--surfaces",
            "plane,sphere",
            "--arcs",
            "0.4,1.3",
            "--views",
            "20",
            "--noises",
            "0",
            "--out",
            &s(&out),
        ],
        &[("IMSYNTH_VALIDATION", "1")],
    );
    assert_code(&run, 0);
    assert!(
        run.stdout.contains("decoded 2 of 3 cases"),
        "{}",
        run.stdout
    );
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for r in rows {
        let decoded = r["decoded"].as_bool().unwrap();
        let hard = r["case"]["surface"] == "Sphere" && r["case"]["arc"].as_f64().unwrap() > 1.0;
        assert_eq!(decoded, !hard, "{r}");
        if decoded {
            assert_eq!(r["module_errors"], 0, "{r}");
            assert_eq!(r["classified_right"], true, "{r}");
            let rms = r["reprojection_rms_px"].as_f64().unwrap();
            assert!(rms < r["pitch_px"].as_f64().unwrap() / 3.0, "{r}");
        } else {
            assert!(r["failure"].as_str().is_some(), "{r}");
        }
    }
    let table = std::fs::read_to_string(out.join("study.md")).unwrap();
    assert_eq!(table.lines().count(), 2 + 3);
    let plot = image::open(out.join("read_rate.png")).unwrap();
    assert_eq!((plot.width(), plot.height()), (800, 500));

    for (arg, value) in [("--arcs", "0"), ("--views", "95"), ("--noises", "-1")] {
        let run = imsynth(
            &["dmc", "study", arg, value, "--out", &s(&dir.join("bad"))],
            &[],
        );
        assert_fails(&run, 2, &[arg]);
        assert!(!dir.join("bad").exists());
    }
}
