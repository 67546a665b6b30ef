//! Image operations against OpenCV (issue 15): random images through both our CPU reference
//! (`imsynth_kernel::image`) and OpenCV 4.6 (Debian 12's `python3-opencv`, driven by
//! `tests/oracles/opencv_ops.py`), compared exactly on 8-bit and integer outputs and within a
//! stated tolerance on f32 ones. These tests fail, not skip, when python3 or its cv2 module is
//! missing (`tools/setup.sh` installs `python3-opencv python3-numpy`).
//!
//! Python: `IMSYNTH_PYTHON`, else `/usr/bin/python3` (Debian's, where apt puts cv2), else
//! `python3` on the path.

use std::path::{Path, PathBuf};
use std::process::Command;

use imsynth_kernel::image::arith::{Arith, ArithOp, LogicOp, Operand};
use imsynth_kernel::image::colour::{self, ColourSpace};
use imsynth_kernel::image::contour::{
    self, Canny, Depth, Gradient, Laplacian, Norm, Sobel, SobelOutput,
};
use imsynth_kernel::image::filter::{self, Gaussian};
use imsynth_kernel::image::histogram::{self, Normalize, Normalized};
use imsynth_kernel::image::label::{label, Connectivity};
use imsynth_kernel::image::morphology::{self, Element, MorphOp, Shape};
use imsynth_kernel::image::segment::{
    self, AdaptiveMethod, AdaptiveThreshold, Otsu, Threshold, ThresholdType,
};
use imsynth_kernel::image::{arith, Border, ImageF32, ImageU8};
use serde_json::{json, Value};

/// The interpreter that has cv2.
fn python() -> String {
    if let Ok(p) = std::env::var("IMSYNTH_PYTHON") {
        return p;
    }
    if Path::new("/usr/bin/python3").exists() {
        return "/usr/bin/python3".into();
    }
    "python3".into()
}

/// An array written by the oracle.
#[derive(Debug)]
enum Raw {
    U8(Vec<u8>),
    F32(Vec<f32>),
    I32(Vec<i32>),
    F64(Vec<f64>),
}

#[derive(Debug)]
struct Array {
    /// `[height, width, channels]`.
    shape: [usize; 3],
    data: Raw,
}

impl Array {
    fn len(&self) -> usize {
        match &self.data {
            Raw::U8(v) => v.len(),
            Raw::F32(v) => v.len(),
            Raw::I32(v) => v.len(),
            Raw::F64(v) => v.len(),
        }
    }
    fn u8(&self) -> &[u8] {
        match &self.data {
            Raw::U8(v) => v,
            other => panic!("expected u8, got {other:?}"),
        }
    }
    fn f32(&self) -> &[f32] {
        match &self.data {
            Raw::F32(v) => v,
            other => panic!("expected f32, got {other:?}"),
        }
    }
    fn i32(&self) -> &[i32] {
        match &self.data {
            Raw::I32(v) => v,
            other => panic!("expected i32, got {other:?}"),
        }
    }
    fn f64(&self) -> &[f64] {
        match &self.data {
            Raw::F64(v) => v,
            other => panic!("expected f64, got {other:?}"),
        }
    }
}

/// One input image of a case.
enum Input<'a> {
    U8(&'a ImageU8),
    F32(&'a ImageF32),
}

/// The outputs of one case and its scalars.
struct Outcome {
    outputs: Vec<Array>,
    extra: Value,
}

/// A batch of oracle cases run by one python process.
struct Oracle {
    dir: PathBuf,
    cases: Vec<Value>,
}

impl Oracle {
    fn new(name: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("imsynth-opencv-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        Self {
            dir,
            cases: Vec::new(),
        }
    }

    /// Adds a case; returns its index.
    fn case(&mut self, op: &str, params: Value, inputs: &[Input<'_>]) -> usize {
        let i = self.cases.len();
        let specs: Vec<Value> = inputs
            .iter()
            .enumerate()
            .map(|(k, input)| {
                let file = self.dir.join(format!("in{i}_{k}.bin"));
                let (shape, dtype, bytes): ([u32; 3], &str, Vec<u8>) = match input {
                    Input::U8(im) => (
                        [im.height(), im.width(), im.channels()],
                        "u8",
                        im.data().to_vec(),
                    ),
                    Input::F32(im) => (
                        [im.height(), im.width(), im.channels()],
                        "f32",
                        bytemuck::cast_slice(im.data()).to_vec(),
                    ),
                };
                std::fs::write(&file, bytes).expect("write input");
                json!({"file": file, "shape": shape, "dtype": dtype})
            })
            .collect();
        self.cases.push(json!({
            "id": i.to_string(),
            "op": op,
            "params": params,
            "inputs": specs,
            "out": self.dir.join(format!("out{i}")),
        }));
        i
    }

    /// Runs every case; panics (failing the test) when python or cv2 is missing.
    fn run(self) -> Vec<Outcome> {
        let job = self.dir.join("job.json");
        let results = self.dir.join("results.json");
        std::fs::write(&job, json!({"cases": self.cases, "threads": 2}).to_string()).expect("job");
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("oracles/opencv_ops.py");
        let py = python();
        let out = Command::new(&py)
            .arg(&script)
            .arg(&job)
            .arg(&results)
            .output()
            .unwrap_or_else(|e| {
                panic!(
                    "cannot run {py} (install python3-opencv python3-numpy, tools/setup.sh): {e}"
                )
            });
        assert!(
            out.status.success(),
            "OpenCV oracle failed ({py} {}; needs python3-opencv python3-numpy): {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&results).expect("results"))
            .expect("json");
        assert!(
            v["opencv"].as_str().is_some_and(|s| s.starts_with('4')),
            "OpenCV 4 expected: {}",
            v["opencv"]
        );
        let outcomes = v["results"]
            .as_array()
            .expect("results")
            .iter()
            .map(|r| Outcome {
                outputs: r["outputs"]
                    .as_array()
                    .expect("outputs")
                    .iter()
                    .map(|o| {
                        let s: Vec<usize> = o["shape"]
                            .as_array()
                            .unwrap()
                            .iter()
                            .map(|x| x.as_u64().unwrap() as usize)
                            .collect();
                        let bytes = std::fs::read(o["file"].as_str().unwrap()).expect("output");
                        let data = match o["dtype"].as_str().unwrap() {
                            "u8" => Raw::U8(bytes),
                            "f32" => Raw::F32(bytemuck::pod_collect_to_vec(&bytes)),
                            "i32" => Raw::I32(bytemuck::pod_collect_to_vec(&bytes)),
                            "f64" => Raw::F64(bytemuck::pod_collect_to_vec(&bytes)),
                            d => panic!("dtype {d}"),
                        };
                        let array = Array {
                            shape: [s[0], s[1], s[2]],
                            data,
                        };
                        assert_eq!(
                            array.len(),
                            array.shape.iter().product::<usize>(),
                            "oracle output {} holds its shape",
                            o["file"]
                        );
                        array
                    })
                    .collect(),
                extra: r["extra"].clone(),
            })
            .collect();
        let _ = std::fs::remove_dir_all(&self.dir);
        outcomes
    }
}

/// A deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1 << 24) as f32
    }
    /// Uniform noise.
    fn image_u8(&mut self, w: u32, h: u32, c: u32) -> ImageU8 {
        ImageU8::from_fn(w, h, c, |_, _, _| self.next() as u8).unwrap()
    }
    /// Smooth structure (a few random gradients and discs) plus noise: edges for Canny,
    /// plateaus and gaps in the histogram for Otsu.
    fn scene_u8(&mut self, w: u32, h: u32, c: u32) -> ImageU8 {
        let discs: Vec<(f32, f32, f32, f32)> = (0..6)
            .map(|_| {
                (
                    self.unit() * w as f32,
                    self.unit() * h as f32,
                    3.0 + self.unit() * w as f32 / 3.0,
                    self.unit() * 160.0,
                )
            })
            .collect();
        let (gx, gy) = (self.unit() * 2.0 - 1.0, self.unit() * 2.0 - 1.0);
        let noise = self.below(20) as f32;
        ImageU8::from_fn(w, h, c, |x, y, ch| {
            let mut v = 40.0 + gx * x as f32 * 0.5 + gy * y as f32 * 0.5 + ch as f32 * 7.0;
            for &(cx, cy, r, a) in &discs {
                if (x as f32 - cx).powi(2) + (y as f32 - cy).powi(2) < r * r {
                    v += a;
                }
            }
            let n = (self.unit() - 0.5) * noise;
            (v + n).clamp(0.0, 255.0) as u8
        })
        .unwrap()
    }
    fn image_f32(&mut self, w: u32, h: u32, c: u32) -> ImageF32 {
        ImageF32::from_fn(w, h, c, |_, _, _| self.unit()).unwrap()
    }
}

/// Asserts two 8-bit buffers are equal, printing the first differences.
fn assert_eq_u8(what: &str, ours: &[u8], cv: &[u8]) {
    assert_eq!(ours.len(), cv.len(), "{what}: sizes");
    let diff: Vec<(usize, u8, u8)> = ours
        .iter()
        .zip(cv)
        .enumerate()
        .filter(|(_, (a, b))| a != b)
        .map(|(i, (&a, &b))| (i, a, b))
        .take(8)
        .collect();
    let count = ours.iter().zip(cv).filter(|(a, b)| a != b).count();
    assert!(
        diff.is_empty(),
        "{what}: {count} of {} samples differ (index, ours, OpenCV): {diff:?}",
        ours.len()
    );
}

/// Asserts two f32 buffers agree within `tol * max(1, |opencv|)`.
fn assert_close_f32(what: &str, ours: &[f32], cv: &[f32], tol: f32) {
    assert_eq!(ours.len(), cv.len(), "{what}: sizes");
    let worst = ours
        .iter()
        .zip(cv)
        .enumerate()
        .map(|(i, (&a, &b))| (i, a, b, (a - b).abs() / b.abs().max(1.0)))
        .fold((0, 0.0, 0.0, 0.0_f32), |w, x| {
            if x.3 > w.3 || x.3.is_nan() {
                x
            } else {
                w
            }
        });
    assert!(
        worst.3 <= tol,
        "{what}: worst relative difference {} at {} (ours {}, OpenCV {}), tolerance {tol}",
        worst.3,
        worst.0,
        worst.1,
        worst.2
    );
}

fn border_name(b: Border) -> &'static str {
    match b {
        Border::Reflect101 => "reflect101",
        Border::Reflect => "reflect",
        Border::Replicate => "replicate",
        Border::Constant(_) => "constant",
    }
}

/// All 2^24 colours as a 4096 x 4096 RGB image (R the high byte).
fn every_colour() -> ImageU8 {
    ImageU8::from_fn(4096, 4096, 3, |x, y, c| {
        let v = y * 4096 + x;
        (v >> (16 - 8 * c)) as u8
    })
    .unwrap()
}

#[test]
fn colour_conversions_of_every_8_bit_colour_equal_opencv() {
    let all = every_colour();
    // The same bytes read as HSV with H < 180 (what HSV2RGB accepts): 180 * 256 * 256 triples.
    let hsv_in = ImageU8::from_fn(1024, 180 * 64, 3, |x, y, c| {
        let v = y * 1024 + x;
        [(v >> 16) as u8, (v >> 8) as u8, v as u8][c as usize]
    })
    .unwrap();
    let mut o = Oracle::new("colour");
    o.case("cvt", json!({"code": "COLOR_RGB2GRAY"}), &[Input::U8(&all)]);
    o.case("cvt", json!({"code": "COLOR_RGB2HSV"}), &[Input::U8(&all)]);
    o.case("cvt", json!({"code": "COLOR_RGB2YUV"}), &[Input::U8(&all)]);
    o.case("cvt", json!({"code": "COLOR_YUV2RGB"}), &[Input::U8(&all)]);
    o.case(
        "cvt",
        json!({"code": "COLOR_HSV2RGB"}),
        &[Input::U8(&hsv_in)],
    );
    let rgba =
        ImageU8::from_fn(64, 64, 4, |x, y, c| ((x * 4 + y * 97 + c * 31) % 256) as u8).unwrap();
    o.case(
        "cvt",
        json!({"code": "COLOR_RGBA2GRAY"}),
        &[Input::U8(&rgba)],
    );
    let r = o.run();
    assert_eq_u8(
        "gray",
        colour::gray_u8(&all).unwrap().data(),
        r[0].outputs[0].u8(),
    );
    assert_eq_u8(
        "hsv",
        colour::hsv_u8(&all).unwrap().data(),
        r[1].outputs[0].u8(),
    );
    assert_eq_u8(
        "yuv",
        colour::yuv_u8(&all).unwrap().data(),
        r[2].outputs[0].u8(),
    );
    assert_eq_u8(
        "yuv -> rgb",
        colour::rgb_u8(&all, ColourSpace::Yuv).unwrap().data(),
        r[3].outputs[0].u8(),
    );
    assert_eq_u8(
        "hsv -> rgb",
        colour::rgb_u8(&hsv_in, ColourSpace::Hsv).unwrap().data(),
        r[4].outputs[0].u8(),
    );
    assert_eq_u8(
        "rgba gray",
        colour::gray_u8(&rgba).unwrap().data(),
        r[5].outputs[0].u8(),
    );
}

#[test]
fn f32_colour_conversions_agree_with_opencv() {
    let mut rng = Rng(11);
    let img = rng.image_f32(256, 128, 3);
    let mut o = Oracle::new("colour_f32");
    for code in [
        "COLOR_RGB2GRAY",
        "COLOR_RGB2HSV",
        "COLOR_RGB2YUV",
        "COLOR_YUV2RGB",
    ] {
        o.case("cvt", json!({"code": code}), &[Input::F32(&img)]);
    }
    let hsv = colour::hsv_f32(&img).unwrap();
    o.case("cvt", json!({"code": "COLOR_HSV2RGB"}), &[Input::F32(&hsv)]);
    let r = o.run();
    // 1e-6 relative: the same f32 formulas, OpenCV's vector code may fuse or reorder.
    assert_close_f32(
        "gray",
        colour::gray_f32(&img).unwrap().data(),
        r[0].outputs[0].f32(),
        1e-6,
    );
    let ours = colour::hsv_f32(&img).unwrap();
    let cv = r[1].outputs[0].f32();
    for (i, (a, b)) in ours.data().iter().zip(cv).enumerate() {
        // Hue in degrees: compare on the circle (0 and 360 are the same hue); 2e-3 degrees.
        let d = if i % 3 == 0 {
            ((a - b).abs() % 360.0).min(360.0 - (a - b).abs() % 360.0)
        } else {
            (a - b).abs() * 360.0
        };
        assert!(d <= 2e-3, "hsv sample {i}: ours {a}, OpenCV {b}");
    }
    assert_close_f32(
        "yuv",
        colour::yuv_f32(&img).unwrap().data(),
        r[2].outputs[0].f32(),
        1e-6,
    );
    assert_close_f32(
        "yuv -> rgb",
        colour::rgb_f32(&img, ColourSpace::Yuv).unwrap().data(),
        r[3].outputs[0].f32(),
        2e-6,
    );
    assert_close_f32(
        "hsv -> rgb",
        colour::rgb_f32(&hsv, ColourSpace::Hsv).unwrap().data(),
        r[4].outputs[0].f32(),
        2e-6,
    );
}

#[test]
fn arithmetic_and_logic_equal_opencv_on_8_bit() {
    let mut rng = Rng(3);
    let (a, mut b) = (rng.image_u8(67, 41, 3), rng.image_u8(67, 41, 3));
    for v in b.data_mut().iter_mut().step_by(7) {
        *v = 0; // division by zero
    }
    let a1 = rng.image_u8(67, 41, 1);
    let mut o = Oracle::new("arith");
    let img = Operand::Image("b".into());
    let mut expected: Vec<(String, ImageU8)> = Vec::new();
    for (op, name) in [
        (ArithOp::Add, "add"),
        (ArithOp::Sub, "sub"),
        (ArithOp::Mul, "mul"),
        (ArithOp::Div, "div"),
    ] {
        for scale in [1.0, 0.37, 2.5] {
            if scale != 1.0 && matches!(op, ArithOp::Add | ArithOp::Sub) {
                continue;
            }
            let p = Arith {
                scale,
                ..Arith::new(op, img.clone())
            };
            o.case(
                name,
                json!({"scale": scale}),
                &[Input::U8(&a), Input::U8(&b)],
            );
            expected.push((
                format!("{name} scale {scale}"),
                arith::arith_u8(&a, &p, Some(&b)).unwrap(),
            ));
        }
        for s in [3.0, 2.5, -1.5, 0.5, 100.7, 0.0] {
            o.case(name, json!({"value": s}), &[Input::U8(&a1)]);
            expected.push((
                format!("{name} value {s}"),
                arith::arith_u8(&a1, &Arith::new(op, Operand::Scalar(s)), None).unwrap(),
            ));
        }
    }
    for (alpha, beta, gamma) in [(0.3, 0.7, 1.5), (0.5, 0.5, 0.0), (0.25, 0.9, -3.3)] {
        let p = Arith {
            alpha,
            beta,
            gamma,
            ..Arith::new(ArithOp::Add, img.clone())
        };
        o.case(
            "add_weighted",
            json!({"alpha": alpha, "beta": beta, "gamma": gamma}),
            &[Input::U8(&a), Input::U8(&b)],
        );
        expected.push((
            format!("addWeighted {alpha} {beta} {gamma}"),
            arith::arith_u8(&a, &p, Some(&b)).unwrap(),
        ));
    }
    for (op, name) in [
        (LogicOp::And, "and"),
        (LogicOp::Or, "or"),
        (LogicOp::Xor, "xor"),
    ] {
        o.case(name, json!({}), &[Input::U8(&a), Input::U8(&b)]);
        expected.push((
            name.into(),
            arith::logic_u8_image(&a, op, &img, Some(&b)).unwrap(),
        ));
    }
    o.case("not", json!({}), &[Input::U8(&a)]);
    expected.push(("not".into(), arith::not_u8(&a)));
    let r = o.run();
    for ((what, ours), out) in expected.iter().zip(&r) {
        assert_eq_u8(what, ours.data(), out.outputs[0].u8());
    }
}

#[test]
fn filters_equal_opencv_on_8_bit() {
    let mut rng = Rng(5);
    let mut o = Oracle::new("filters");
    let mut expected: Vec<(String, ImageU8)> = Vec::new();
    let images = [
        rng.image_u8(61, 37, 1),
        rng.image_u8(45, 29, 3),
        rng.image_u8(23, 17, 4),
        rng.image_u8(1, 9, 1),
        rng.image_u8(7, 2, 1),
    ];
    for img in &images {
        for sigma in [0.5, 0.8, 1.0, 1.3, 2.0, 3.7] {
            for border in [
                Border::Reflect101,
                Border::Replicate,
                Border::Reflect,
                Border::Constant(0.0),
            ] {
                let g = Gaussian {
                    sigma,
                    ksize: 0,
                    border,
                };
                let k = g.size(true);
                o.case(
                    "gaussian",
                    json!({"ksize": k, "sigma": sigma, "border": border_name(border)}),
                    &[Input::U8(img)],
                );
                expected.push((
                    format!(
                        "gaussian {sigma} {border:?} {}x{}x{}",
                        img.width(),
                        img.height(),
                        img.channels()
                    ),
                    filter::gaussian_u8(img, &g).unwrap(),
                ));
            }
        }
        for ksize in [3, 5, 9] {
            let g = Gaussian {
                sigma: 1.1,
                ksize,
                border: Border::Reflect101,
            };
            o.case(
                "gaussian",
                json!({"ksize": ksize, "sigma": 1.1}),
                &[Input::U8(img)],
            );
            expected.push((
                format!("gaussian ksize {ksize}"),
                filter::gaussian_u8(img, &g).unwrap(),
            ));
        }
        for ksize in [1, 3, 5, 15, 17] {
            for border in [Border::Reflect101, Border::Replicate] {
                o.case(
                    "box",
                    json!({"ksize": ksize, "border": border_name(border)}),
                    &[Input::U8(img)],
                );
                expected.push((
                    format!("box {ksize} {border:?}"),
                    filter::box_u8(img, ksize, border).unwrap(),
                ));
            }
        }
        if img.channels() != 2 {
            for ksize in [3, 5] {
                o.case("median", json!({"ksize": ksize}), &[Input::U8(img)]);
                expected.push((
                    format!("median {ksize} {}ch", img.channels()),
                    filter::median_u8(img, ksize).unwrap(),
                ));
            }
        }
    }
    let r = o.run();
    for ((what, ours), out) in expected.iter().zip(&r) {
        assert_eq_u8(what, ours.data(), out.outputs[0].u8());
    }
}

#[test]
fn f32_filters_agree_with_opencv() {
    let mut rng = Rng(6);
    let img = rng.image_f32(53, 31, 2);
    let mut o = Oracle::new("filters_f32");
    let g = Gaussian {
        sigma: 1.7,
        ksize: 0,
        border: Border::Reflect101,
    };
    o.case(
        "gaussian",
        json!({"ksize": g.size(false), "sigma": 1.7}),
        &[Input::F32(&img)],
    );
    o.case("box", json!({"ksize": 5}), &[Input::F32(&img)]);
    o.case("median", json!({"ksize": 5}), &[Input::F32(&img)]);
    let r = o.run();
    // 2e-6: f32 sums of at most 13 x 13 taps in another order.
    assert_close_f32(
        "gaussian f32",
        filter::gaussian_f32(&img, &g).unwrap().data(),
        r[0].outputs[0].f32(),
        2e-6,
    );
    assert_close_f32(
        "box f32",
        filter::box_f32(&img, 5, Border::Reflect101).unwrap().data(),
        r[1].outputs[0].f32(),
        2e-6,
    );
    assert_close_f32(
        "median f32",
        filter::median_f32(&img, 5).unwrap().data(),
        r[2].outputs[0].f32(),
        0.0,
    );
}

#[test]
fn sobel_laplacian_and_canny_equal_opencv() {
    let mut rng = Rng(8);
    let mut o = Oracle::new("contour");
    let img = rng.scene_u8(83, 59, 1);
    let imgf = rng.image_f32(40, 30, 1);
    for border in [Border::Reflect101, Border::Replicate] {
        o.case(
            "sobel",
            json!({"border": border_name(border)}),
            &[Input::U8(&img)],
        );
        for neighbours in [4, 8] {
            o.case(
                "laplacian",
                json!({"neighbours": neighbours, "border": border_name(border)}),
                &[Input::U8(&img)],
            );
        }
    }
    o.case("sobel", json!({}), &[Input::F32(&imgf)]);
    let mut canny = Vec::new();
    for seed in 0..6 {
        let scene = Rng(100 + seed).scene_u8(97, 71, 1);
        for (low, high, l2) in [
            (20.0, 60.0, false),
            (50.0, 150.0, false),
            (30.5, 30.5, true),
            (10.0, 100.0, true),
            (0.0, 0.0, false),
        ] {
            let i = o.case(
                "canny",
                json!({"low": low, "high": high, "l2": l2}),
                &[Input::U8(&scene)],
            );
            canny.push((
                i,
                contour::canny_u8(&scene, &Canny { low, high, l2 }).unwrap(),
            ));
        }
    }
    let r = o.run();
    let sobel = |output, norm, depth, border| Sobel {
        output,
        norm,
        depth,
        border,
    };
    for (k, border) in [Border::Reflect101, Border::Replicate]
        .into_iter()
        .enumerate()
    {
        let out = &r[3 * k].outputs;
        for (j, output) in [SobelOutput::Dx, SobelOutput::Dy].into_iter().enumerate() {
            let Gradient::F32(ours) =
                contour::sobel_u8(&img, &sobel(output, Norm::L1, Some(Depth::F32), border))
                    .unwrap()
            else {
                unreachable!()
            };
            assert_close_f32(
                &format!("sobel {output:?} {border:?}"),
                ours.data(),
                out[j].f32(),
                0.0,
            );
        }
        let Gradient::U8(dx8) =
            contour::sobel_u8(&img, &sobel(SobelOutput::Dx, Norm::L1, None, border)).unwrap()
        else {
            unreachable!()
        };
        assert_eq_u8("|dx| 8-bit", dx8.data(), out[4].u8());
        let Gradient::U8(mag8) =
            contour::sobel_u8(&img, &sobel(SobelOutput::Magnitude, Norm::L2, None, border))
                .unwrap()
        else {
            unreachable!()
        };
        assert_eq_u8("L2 magnitude 8-bit", mag8.data(), out[5].u8());
        let Gradient::F32(dir) = contour::sobel_u8(
            &img,
            &sobel(SobelOutput::Direction, Norm::L2, Some(Depth::F32), border),
        )
        .unwrap() else {
            unreachable!()
        };
        for (i, (&a, &b)) in dir.data().iter().zip(out[3].f32()).enumerate() {
            // OpenCV's fastAtan2 is good to about 0.3 degrees; compare on the circle, and only
            // where the gradient is not zero (atan2(0, 0) is 0 in both).
            let d = (a - b).abs() % 360.0;
            assert!(
                d.min(360.0 - d) <= 0.35,
                "direction {i}: ours {a}, OpenCV {b}"
            );
        }
        for (j, neighbours) in [4, 8].into_iter().enumerate() {
            let out = &r[3 * k + 1 + j].outputs;
            let l = Laplacian {
                neighbours,
                depth: Some(Depth::F32),
                border,
            };
            let Gradient::F32(ours) = contour::laplacian_u8(&img, &l).unwrap() else {
                unreachable!()
            };
            assert_close_f32(
                &format!("laplacian {neighbours}"),
                ours.data(),
                out[0].f32(),
                0.0,
            );
            let Gradient::U8(ours8) =
                contour::laplacian_u8(&img, &Laplacian { depth: None, ..l }).unwrap()
            else {
                unreachable!()
            };
            assert_eq_u8("laplacian 8-bit", ours8.data(), out[1].u8());
        }
    }
    let ours = contour::sobel_f32_image(
        &imgf,
        &sobel(SobelOutput::Dx, Norm::L2, None, Border::Reflect101),
    )
    .unwrap();
    assert_close_f32("sobel f32", ours.data(), r[6].outputs[0].f32(), 1e-6);
    for (i, ours) in &canny {
        assert_eq_u8(
            &format!("canny case {i}"),
            ours.data(),
            r[*i].outputs[0].u8(),
        );
    }
}

#[test]
fn thresholds_otsu_and_adaptive_equal_opencv() {
    let mut rng = Rng(9);
    let mut o = Oracle::new("segment");
    let mut expected: Vec<(String, usize, ImageU8, Option<u8>)> = Vec::new();
    let img = rng.image_u8(71, 43, 1);
    let kinds = [
        (ThresholdType::Binary, "binary"),
        (ThresholdType::BinaryInv, "binary_inv"),
        (ThresholdType::Trunc, "trunc"),
        (ThresholdType::ToZero, "tozero"),
        (ThresholdType::ToZeroInv, "tozero_inv"),
    ];
    for (kind, name) in kinds {
        for (thresh, maxval) in [
            (127.0, 255.0),
            (99.5, 200.4),
            (-3.0, 255.0),
            (255.0, 128.0),
            (300.0, 90.0),
            (0.0, 1.0),
        ] {
            let i = o.case(
                "threshold",
                json!({"thresh": thresh, "maxval": maxval, "type": name}),
                &[Input::U8(&img)],
            );
            let t = Threshold {
                thresh,
                maxval: Some(maxval),
                kind,
            };
            expected.push((
                format!("threshold {name} {thresh} {maxval}"),
                i,
                segment::threshold_u8(&img, &t).unwrap(),
                None,
            ));
        }
    }
    for seed in 0..12 {
        let mut r2 = Rng(200 + seed);
        let scene = if seed % 3 == 0 {
            // Two or three grey levels only: wide plateaus of equal between-class variance.
            let levels = [
                r2.below(256) as u8,
                r2.below(256) as u8,
                r2.below(256) as u8,
            ];
            let n = 2 + (seed % 2) as usize;
            ImageU8::from_fn(64, 48, 1, |_, _, _| levels[r2.below(n as u64) as usize]).unwrap()
        } else {
            r2.scene_u8(80, 60, 1)
        };
        let i = o.case(
            "otsu",
            json!({"maxval": 255.0, "invert": seed % 2 == 1}),
            &[Input::U8(&scene)],
        );
        let (out, t) = segment::otsu(
            &scene,
            &Otsu {
                maxval: 255.0,
                invert: seed % 2 == 1,
            },
        )
        .unwrap();
        expected.push((format!("otsu {seed}"), i, out, Some(t)));
        for method in [AdaptiveMethod::Mean, AdaptiveMethod::Gaussian] {
            for (block, c, invert) in [
                (3, 0.0, false),
                (11, 2.0, false),
                (11, 2.5, true),
                (15, -3.7, false),
                (25, 7.0, true),
            ] {
                let name = if method == AdaptiveMethod::Mean {
                    "mean"
                } else {
                    "gaussian"
                };
                let i = o.case("adaptive", json!({"method": name, "block": block, "c": c, "invert": invert, "maxval": 255.0}), &[Input::U8(&scene)]);
                let p = AdaptiveThreshold {
                    method,
                    block,
                    c,
                    maxval: 255.0,
                    invert,
                };
                expected.push((
                    format!("adaptive {name} {block} {c} {invert} scene {seed}"),
                    i,
                    segment::adaptive_threshold(&scene, &p).unwrap(),
                    None,
                ));
            }
        }
    }
    let r = o.run();
    for (what, i, ours, t) in &expected {
        assert_eq_u8(what, ours.data(), r[*i].outputs[0].u8());
        if let Some(t) = t {
            assert_eq!(
                f64::from(*t),
                r[*i].extra["threshold"].as_f64().unwrap(),
                "{what}: Otsu threshold"
            );
        }
    }
}

#[test]
fn normalize_and_equalize_equal_opencv() {
    let mut rng = Rng(12);
    let mut o = Oracle::new("histogram");
    let mut cases = Vec::new();
    for seed in 0..20_u64 {
        let lo = rng.below(120) as u8;
        let hi = lo + 1 + rng.below(u64::from(255 - lo)) as u8;
        let img = ImageU8::from_fn(64, 40, 1 + (seed % 3) as u32, |_, _, _| {
            lo + rng.below(u64::from(hi - lo) + 1) as u8
        })
        .unwrap();
        for (alpha, beta) in [(0.0, 255.0), (10.0, 200.0), (0.0, 100.0)] {
            let i = o.case(
                "normalize",
                json!({"alpha": alpha, "beta": beta, "depth": "u8"}),
                &[Input::U8(&img)],
            );
            let Normalized::U8(ours) = histogram::normalize_u8(
                &img,
                &Normalize {
                    alpha,
                    beta: Some(beta),
                    depth: None,
                },
            )
            .unwrap() else {
                unreachable!()
            };
            cases.push((format!("normalize {seed} {alpha} {beta}"), i, ours));
        }
        let gray =
            ImageU8::from_fn(61, 67, 1, |_, _, _| (rng.unit().powi(3) * 255.0) as u8).unwrap();
        let i = o.case("equalize", json!({}), &[Input::U8(&gray)]);
        cases.push((format!("equalize {seed}"), i, histogram::equalize(&gray)));
    }
    let f = rng.image_f32(50, 20, 1).map(|v| v * 3.0 - 1.0);
    let fi = o.case(
        "normalize",
        json!({"alpha": 0.0, "beta": 1.0, "depth": "f32"}),
        &[Input::F32(&f)],
    );
    let f8 = o.case(
        "normalize",
        json!({"alpha": 0.0, "beta": 255.0, "depth": "u8"}),
        &[Input::F32(&f)],
    );
    let r = o.run();
    for (what, i, ours) in &cases {
        assert_eq_u8(what, ours.data(), r[*i].outputs[0].u8());
    }
    let Normalized::F32(ours) = histogram::normalize_f32(
        &f,
        &Normalize {
            alpha: 0.0,
            beta: None,
            depth: None,
        },
    )
    .unwrap() else {
        unreachable!()
    };
    assert_close_f32("normalize f32", ours.data(), r[fi].outputs[0].f32(), 1e-6);
    let Normalized::U8(ours) = histogram::normalize_f32(
        &f,
        &Normalize {
            alpha: 0.0,
            beta: None,
            depth: Some(Depth::U8),
        },
    )
    .unwrap() else {
        unreachable!()
    };
    assert_eq_u8("normalize f32 -> u8", ours.data(), r[f8].outputs[0].u8());
}

#[test]
fn morphology_equals_opencv() {
    let mut rng = Rng(13);
    let mut o = Oracle::new("morphology");
    let mut cases = Vec::new();
    let grey = rng.image_u8(37, 29, 1);
    let mask =
        ImageU8::from_fn(41, 33, 1, |_, _, _| if rng.below(3) == 0 { 255 } else { 0 }).unwrap();
    let rgb = rng.image_u8(19, 13, 3);
    for (shape, sname) in [
        (Shape::Rect, "rect"),
        (Shape::Cross, "cross"),
        (Shape::Ellipse, "ellipse"),
    ] {
        for ksize in [1, 3, 5, 7, 9, 13] {
            let e = Element::new(shape, ksize).unwrap();
            let i = o.case(
                "element",
                json!({"shape": sname, "ksize": ksize}),
                &[Input::U8(&grey)],
            );
            cases.push((
                format!("element {sname} {ksize}"),
                i,
                ImageU8::from_fn(ksize, ksize, 1, |x, y, _| u8::from(e.contains(x, y))).unwrap(),
            ));
            for (op, name) in [
                (MorphOp::Erode, "erode"),
                (MorphOp::Dilate, "dilate"),
                (MorphOp::Open, "open"),
                (MorphOp::Close, "close"),
            ] {
                for img in [&grey, &mask, &rgb] {
                    let i = o.case(
                        name,
                        json!({"shape": sname, "ksize": ksize}),
                        &[Input::U8(img)],
                    );
                    cases.push((
                        format!("{name} {sname} {ksize} {}ch", img.channels()),
                        i,
                        morphology::morph(img, op, &e),
                    ));
                }
            }
        }
    }
    let r = o.run();
    for (what, i, ours) in &cases {
        assert_eq_u8(what, ours.data(), r[*i].outputs[0].u8());
    }
}

#[test]
fn labelling_equals_opencv_up_to_numbering() {
    let mut o = Oracle::new("label");
    let mut cases = Vec::new();
    for seed in 0..8_u64 {
        let mut rng = Rng(300 + seed);
        let density = 20 + rng.below(50);
        let mask = ImageU8::from_fn(73 + seed as u32, 51, 1, |_, _, _| {
            if rng.below(100) < density {
                255
            } else {
                0
            }
        })
        .unwrap();
        for conn in [Connectivity::Four, Connectivity::Eight] {
            let c = if conn == Connectivity::Four { 4 } else { 8 };
            let i = o.case("label", json!({"connectivity": c}), &[Input::U8(&mask)]);
            cases.push((
                seed,
                conn,
                i,
                label(&mask, conn).unwrap(),
                mask.width() as usize,
            ));
        }
    }
    let r = o.run();
    for (seed, conn, i, ours, w) in &cases {
        let out = &r[*i];
        let (cv_labels, stats, centroids) = (
            out.outputs[0].i32(),
            out.outputs[1].i32(),
            out.outputs[2].f64(),
        );
        let n = out.extra["count"].as_u64().unwrap() as usize - 1; // OpenCV counts the background
        assert_eq!(
            ours.components.len(),
            n,
            "seed {seed} {conn:?}: component count"
        );
        // Renumber OpenCV's labels by first pixel in raster order.
        let mut map = vec![0_u32; n + 1];
        let mut next = 0;
        for &l in cv_labels {
            if l > 0 && map[l as usize] == 0 {
                next += 1;
                map[l as usize] = next;
            }
        }
        let renumbered: Vec<u32> = cv_labels.iter().map(|&l| map[l as usize]).collect();
        assert_eq!(
            ours.image.data(),
            &renumbered[..],
            "seed {seed} {conn:?}: labels"
        );
        for l in 1..=n {
            let c = &ours.components[map[l] as usize - 1];
            let s = &stats[5 * l..5 * l + 5];
            assert_eq!(
                [c.left, c.top, c.width, c.height],
                [s[0] as u32, s[1] as u32, s[2] as u32, s[3] as u32],
                "bbox of {l}"
            );
            assert_eq!(c.area, s[4] as u64, "area of {l}");
            for k in 0..2 {
                assert!(
                    (c.centroid[k] - centroids[2 * l + k]).abs() <= 1e-9 * (*w as f64),
                    "centroid of {l}"
                );
            }
        }
    }
}

#[test]
fn gaussian_kernels_equal_opencv() {
    let mut o = Oracle::new("kernel");
    let sizes = [
        (3, 0.0),
        (5, 0.0),
        (7, 0.0),
        (9, 0.0),
        (11, 0.0),
        (13, 2.0),
        (7, 1.0),
        (31, 5.0),
        (5, 0.3),
    ];
    for (k, s) in sizes {
        o.case("kernel", json!({"ksize": k, "sigma": s}), &[]);
    }
    let r = o.run();
    for ((k, s), out) in sizes.iter().zip(&r) {
        let ours = filter::gaussian_kernel(*k, *s);
        for (a, b) in ours.iter().zip(out.outputs[0].f64()) {
            // OpenCV's softfloat exp against the platform's: a few ulps.
            assert!((a - b).abs() <= 1e-15, "kernel {k} {s}: {a} vs {b}");
        }
    }
}
