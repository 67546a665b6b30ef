//! `imsynth image` (issue 15): a chain on the GPU and on the CPU reference gives the same file
//! as the kernel's own chain, Sobel on the `Z` channel of a render, the labelling report, and
//! bad input with its exit codes and no output left behind.

mod common;

use std::path::Path;

use common::{assert_code, assert_fails, imsynth, s};
use imsynth_kernel::image::{run_chain, AnyImage, ImageU8, Op};

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch("cli_image", name)
}

/// A 8-bit grey test image: a ramp with two bright discs.
fn grey() -> ImageU8 {
    ImageU8::from_fn(83, 61, 1, |x, y, _| {
        let disc = |cx: i64, cy: i64, r: i64| {
            (i64::from(x) - cx).pow(2) + (i64::from(y) - cy).pow(2) < r * r
        };
        if disc(20, 20, 9) || disc(60, 40, 12) {
            240
        } else {
            ((x + 2 * y) % 90) as u8
        }
    })
    .unwrap()
}

fn write_png(path: &Path, im: &ImageU8) {
    image::save_buffer(
        path,
        im.data(),
        im.width(),
        im.height(),
        image::ExtendedColorType::L8,
    )
    .unwrap();
}

fn read_png(path: &Path) -> Vec<u8> {
    image::open(path).unwrap().into_luma8().into_raw()
}

fn run(args: &[&str]) -> common::Run {
    imsynth(args, &[("IMSYNTH_VALIDATION", "1")])
}

#[test]
fn gpu_and_cpu_chains_write_the_kernel_result() {
    let dir = scratch("chain");
    let input = dir.join("in.png");
    let im = grey();
    write_png(&input, &im);
    let ops: Vec<Op> = vec![
        Op::parse("gaussian", &["sigma=1.5"]).unwrap(),
        Op::parse("otsu", &[] as &[&str]).unwrap(),
        Op::parse("close", &["shape=ellipse", "ksize=5"]).unwrap(),
    ];
    let expected = match run_chain(&ops, &AnyImage::U8(im)).unwrap().image {
        AnyImage::U8(i) => i.data().to_vec(),
        other => panic!("{}", other.shape()),
    };
    for backend in ["gpu", "cpu"] {
        let out = dir.join(format!("{backend}.png"));
        let r = run(&[
            "image",
            &s(&input),
            "--op",
            "gaussian",
            "sigma=1.5",
            "--op",
            "otsu",
            "--op",
            "close",
            "shape=ellipse",
            "ksize=5",
            "--out",
            &s(&out),
            "--backend",
            backend,
        ]);
        assert_code(&r, 0);
        assert!(r.stdout.contains("otsu threshold"), "{}", r.stdout);
        assert_eq!(read_png(&out), expected, "{backend}");
    }
}

#[test]
fn labelling_reports_components_as_json() {
    let dir = scratch("label");
    let input = dir.join("in.png");
    write_png(&input, &grey());
    let mut tables = Vec::new();
    for backend in ["gpu", "cpu"] {
        let out = dir.join(format!("{backend}.exr"));
        let r = run(&[
            "image",
            &s(&input),
            "--op",
            "threshold",
            "thresh=200",
            "--op",
            "label",
            "connectivity=8",
            "--out",
            &s(&out),
            "--backend",
            backend,
            "--json",
        ]);
        assert_code(&r, 0);
        let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        // The two discs, numbered in raster order of their first pixel.
        assert_eq!(v["components"], 2, "{}", r.stdout);
        let table = v["component_table"].as_array().unwrap().clone();
        let c0 = &table[0];
        assert_eq!(
            (c0["left"].as_u64(), c0["top"].as_u64()),
            (Some(12), Some(12))
        );
        let cx = c0["centroid"][0].as_f64().unwrap();
        assert!((cx - 20.0).abs() < 0.5, "{cx}");
        assert_eq!(v["shape"], "83x61, 1 channel, u32");
        assert!(out.exists());
        if backend == "gpu" {
            assert!(!v["timings"].as_array().unwrap().is_empty());
        }
        tables.push(table);
    }
    assert_eq!(tables[0], tables[1], "GPU and CPU component tables");
}

#[test]
fn sobel_on_the_depth_of_a_render() {
    let dir = scratch("depth");
    let render = dir.join("r.exr");
    let r = imsynth(
        &[
            "render",
            "--backend",
            "cpu",
            "--width",
            "64",
            "--height",
            "48",
            "--out",
            &s(&render),
        ],
        &[],
    );
    assert_code(&r, 0);
    let out = dir.join("edges.exr");
    let r = run(&[
        "image",
        &s(&render),
        "--channel",
        "Z",
        "--op",
        "sobel",
        "depth=f32",
        "--out",
        &s(&out),
        "--json",
    ]);
    assert_code(&r, 0);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["shape"], "64x48, 1 channel, f32");
    assert!(out.exists());
    let missing = run(&[
        "image",
        &s(&render),
        "--channel",
        "Q",
        "--op",
        "sobel",
        "--out",
        &s(&dir.join("q.exr")),
    ]);
    assert_fails(&missing, 65, &["no channel 'Q'", "Z"]);
    assert!(!dir.join("q.exr").exists());
}

#[test]
fn bad_input_fails_with_one_line_and_no_output() {
    let dir = scratch("bad");
    let input = dir.join("in.png");
    write_png(&input, &grey());
    let text = dir.join("not.png");
    std::fs::write(&text, "not an image").unwrap();
    let out = dir.join("out.png");
    let o = s(&out);
    let i = s(&input);
    let t = s(&text);
    let h = s(&dir.join("plot.jpg"));
    let cases: Vec<(Vec<&str>, i32, &[&str])> = vec![
        (
            vec!["image", "missing.png", "--op", "gray", "--out", &o],
            74,
            &["missing.png"],
        ),
        (
            vec!["image", &t, "--op", "gray", "--out", &o],
            65,
            &["not a readable image"],
        ),
        (
            vec!["image", &i, "--op", "box", "ksize=4", "--out", &o],
            2,
            &["box", "ksize"],
        ),
        (
            vec!["image", &i, "--op", "gaussian", "sigma=0", "--out", &o],
            2,
            &["sigma"],
        ),
        (
            vec![
                "image", &i, "--op", "canny", "low=90", "high=30", "--out", &o,
            ],
            2,
            &["canny"],
        ),
        (vec!["image", &i, "--op", "frob", "--out", &o], 2, &["frob"]),
        (
            vec!["image", &i, "--op", "median", "size=3", "--out", &o],
            2,
            &["size"],
        ),
        (
            vec!["image", &i, "--op", "sobel", "depth=f32", "--out", &o],
            2,
            &[".exr"],
        ),
        (vec!["image", &i, "--op", "hsv", "--out", &o], 2, &["hsv"]),
        (
            vec![
                "image",
                &i,
                "--op",
                "equalize",
                "--out",
                &o,
                "--histogram",
                &h,
            ],
            2,
            &["--histogram", "PNG"],
        ),
        (
            vec![
                "image",
                &i,
                "--op",
                "equalize",
                "--out",
                &o,
                "--histogram",
                &o,
            ],
            2,
            &["--histogram", "same path"],
        ),
    ];
    for (args, code, fragments) in cases {
        let r = run(&args);
        assert_fails(&r, code, fragments);
        assert!(!out.exists(), "{args:?} left {o}");
    }
}

#[test]
fn histogram_plot_is_written_with_the_result() {
    // Equalisation with --histogram: the result is the same file as without it, and the plot
    // beside it is an 800x600 RGB PNG whose two panels differ (before and after).
    let dir = scratch("histogram");
    let input = dir.join("in.png");
    write_png(&input, &grey());
    let plain = dir.join("plain.png");
    let out = dir.join("eq.png");
    let plot = dir.join("plots/eq_histogram.png");
    let r = run(&["image", &s(&input), "--op", "equalize", "--out", &s(&plain)]);
    assert_code(&r, 0);
    let r = run(&[
        "image",
        &s(&input),
        "--op",
        "equalize",
        "--out",
        &s(&out),
        "--histogram",
        &s(&plot),
    ]);
    assert_code(&r, 0);
    assert!(r.stdout.contains("eq_histogram.png"), "{}", r.stdout);
    assert_eq!(read_png(&out), read_png(&plain));
    let picture = image::open(&plot).unwrap().into_rgb8();
    assert_eq!(picture.dimensions(), (800, 600));
    let (w, h) = picture.dimensions();
    let half = (w * 3 * h / 2) as usize;
    let raw = picture.into_raw();
    assert_ne!(
        raw[..half],
        raw[half..],
        "the before and after panels are the same"
    );
}
