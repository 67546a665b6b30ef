//! Our EXR files read back by readers that share no code with imsynth (issue 19 item 9), so a
//! writer bug mirrored by our own reader cannot pass: OpenEXR's `exrheader` (Debian 12's
//! `openexr`, installed by tools/setup.sh) for the header (size, channels and their types,
//! compression, the `imsynth.*` attributes), and `tests/oracles/exr_read.py` for the pixels
//! (OpenCV's EXR decoder for the colour channels, and a decoder of the file layout written from
//! the specification for every channel). These tests fail, not skip, when a tool is missing.

mod common;

use std::path::Path;
use std::process::Command;

use common::{assert_code, imsynth, s, write, TINY};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_scene::io::exr::{read_exr, write_exr, ExrMetadata};
use serde_json::Value;

/// The channels in file order (sorted by name) with the type `exrheader` names.
const CHANNELS: [(&str, &str); 10] = [
    ("A", "32-bit floating-point"),
    ("B", "32-bit floating-point"),
    ("G", "32-bit floating-point"),
    ("R", "32-bit floating-point"),
    ("Z", "32-bit floating-point"),
    ("id", "32-bit unsigned integer"),
    ("normal.X", "32-bit floating-point"),
    ("normal.Y", "32-bit floating-point"),
    ("normal.Z", "32-bit floating-point"),
    ("prim", "32-bit unsigned integer"),
];

/// The output of `exrheader FILE`.
fn exrheader(path: &Path) -> String {
    let out = Command::new("exrheader")
        .arg(path)
        .output()
        .expect("exrheader (Debian package openexr, see tools/setup.sh) must be installed");
    assert!(out.status.success(), "exrheader failed: {out:?}");
    String::from_utf8(out.stdout).unwrap()
}

/// Checks the header `exrheader` prints for a `width x height` imsynth EXR carrying `meta`.
fn check_header(path: &Path, width: u32, height: u32, meta: &ExrMetadata) {
    let text = exrheader(path);
    let window = format!("({} {}) - ({} {})", 0, 0, width - 1, height - 1);
    for line in [
        format!("dataWindow (type box2i): {window}"),
        format!("displayWindow (type box2i): {window}"),
        "compression (type compression): zip, multi-scanline blocks".into(),
        "lineOrder (type lineOrder): increasing y".into(),
        format!("imsynth.device (type string): \"{}\"", meta.device),
        format!("imsynth.driver (type string): \"{}\"", meta.driver),
        format!(
            "imsynth.scene_hash (type string): \"fnv1a64:{:016x}\"",
            meta.scene_hash
        ),
        format!("imsynth.version (type string): \"{}\"", meta.version),
    ] {
        assert!(
            text.lines().any(|l| l.trim() == line),
            "{}: no line {line:?} in\n{text}",
            path.display()
        );
    }
    // Exactly the ten channels, in order, each full resolution.
    let lines: Vec<&str> = text.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with("channels (type chlist):"))
        .unwrap_or_else(|| panic!("no channel list in\n{text}"));
    let listed: Vec<&str> = lines[start + 1..]
        .iter()
        .take_while(|l| l.starts_with("    "))
        .map(|l| l.trim())
        .collect();
    let expected: Vec<String> = CHANNELS
        .iter()
        .map(|(name, kind)| format!("{name}, {kind}, sampling 1 1"))
        .collect();
    assert_eq!(listed, expected, "{}", path.display());
}

/// The interpreter with cv2 and numpy (as tests/tests/image_opencv.rs chooses it).
fn python() -> String {
    if let Ok(p) = std::env::var("IMSYNTH_PYTHON") {
        return p;
    }
    if Path::new("/usr/bin/python3").exists() {
        return "/usr/bin/python3".into();
    }
    "python3".into()
}

/// What tests/oracles/exr_read.py read from `path`: its summary, each channel's raw samples
/// and OpenCV's BGRA image.
struct SecondReader {
    summary: Value,
    dir: std::path::PathBuf,
}

impl SecondReader {
    fn read(path: &Path, dir: &Path) -> Self {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/oracles/exr_read.py");
        let out = Command::new(python())
            .arg(&script)
            .arg(path)
            .arg(dir)
            .env("OPENCV_IO_ENABLE_OPENEXR", "1")
            .output()
            .expect("python3 (with python3-opencv and python3-numpy, see tools/setup.sh) runs");
        assert!(
            out.status.success(),
            "{} failed on {}:\n{}",
            script.display(),
            path.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let summary = serde_json::from_slice(&out.stdout).expect("the reader prints JSON");
        Self {
            summary,
            dir: dir.to_path_buf(),
        }
    }

    /// The raw little-endian 32-bit words of `file`.
    fn words(&self, file: &str) -> Vec<u32> {
        std::fs::read(self.dir.join(file))
            .unwrap()
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect()
    }

    /// Asserts every channel holds exactly `fb`'s samples (bit for bit, NaN included).
    fn assert_holds(&self, fb: &Framebuffer, what: &str) {
        assert_eq!(self.summary["width"], fb.width, "{what}");
        assert_eq!(self.summary["height"], fb.height, "{what}");
        assert_eq!(self.summary["compression"], "zip", "{what}");
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<u32>>();
        let colour = |c: usize| fb.color.iter().map(|p| p[c]).collect::<Vec<f32>>();
        let normal = |c: usize| fb.normal.iter().map(|p| p[c]).collect::<Vec<f32>>();
        let expected: [(&str, Vec<u32>); 10] = [
            ("R", bits(&colour(0))),
            ("G", bits(&colour(1))),
            ("B", bits(&colour(2))),
            ("A", bits(&colour(3))),
            ("Z", bits(&fb.depth)),
            ("normal.X", bits(&normal(0))),
            ("normal.Y", bits(&normal(1))),
            ("normal.Z", bits(&normal(2))),
            ("id", fb.id.clone()),
            ("prim", fb.prim.clone()),
        ];
        for (name, want) in &expected {
            let got = self.words(&format!("{name}.bin"));
            let first = (0..want.len()).find(|&i| got.get(i) != want.get(i));
            assert!(
                got.len() == want.len() && first.is_none(),
                "{what}: channel {name} differs from what was written (first at sample {first:?})"
            );
        }
        // OpenCV: B, G, R, A per pixel.
        let bgra = self.words("cv2_bgra.bin");
        assert_eq!(bgra.len(), 4 * fb.len(), "{what}");
        for (i, p) in fb.color.iter().enumerate() {
            let want = [p[2], p[1], p[0], p[3]].map(f32::to_bits);
            assert_eq!(bgra[4 * i..4 * i + 4], want, "{what}: OpenCV at pixel {i}");
        }
    }
}

/// A framebuffer whose every sample is different and says where it is, with the special
/// values a render writes (+inf depth of the background, ids near u32::MAX, NaN in a colour).
fn pattern(width: u32, height: u32) -> Framebuffer {
    let mut fb = Framebuffer::new(width, height, [0.0; 4]);
    for y in 0..height {
        for x in 0..width {
            let i = (y * width + x) as usize;
            let f = i as f32;
            fb.color[i] = [f + 0.25, -f - 0.5, f * 1e-3, 1.0 + f * 1e-6];
            fb.depth[i] = if x == y { f32::INFINITY } else { 0.5 + f };
            fb.normal[i] = [f / 1e4, -(y as f32), x as f32 * 1e10];
            fb.id[i] = if x == 0 { u32::MAX - y } else { i as u32 };
            fb.prim[i] = (i as u32).wrapping_mul(2_654_435_761);
        }
    }
    fb.color[7][1] = f32::NAN;
    fb
}

#[test]
fn a_written_exr_reads_back_the_same_through_openexr_and_opencv() {
    let dir = common::scratch("exr_readers", "pattern");
    // 37 x 21: rows in two ZIP blocks of 16 lines, the last one short.
    let fb = pattern(37, 21);
    let meta = ExrMetadata {
        device: "test device".into(),
        driver: "test driver 1.2".into(),
        scene_hash: 0x0123_4567_89ab_cdef,
        version: "9.8.7".into(),
    };
    let path = dir.join("pattern.exr");
    write_exr(&path, &fb, &meta).unwrap();
    check_header(&path, 37, 21, &meta);
    let second = SecondReader::read(&path, &dir);
    second.assert_holds(&fb, "pattern.exr");
    assert_eq!(
        second.summary["strings"]["imsynth.scene_hash"],
        "fnv1a64:0123456789abcdef"
    );
}

/// `imsynth render` with `--width/--height`: the size comes back through both independent
/// readers, and they read what our reader reads, bit for bit.
#[test]
fn render_size_options_reach_the_file_read_by_independent_readers() {
    for (renderer, backend) in [("zbuffer", "cpu"), ("raytrace", "gpu")] {
        let dir = common::scratch("exr_readers", &format!("{renderer}-{backend}"));
        let scene = write(&dir, "tiny.toml", TINY);
        let out = dir.join("tiny.exr");
        let run = imsynth(
            &[
                "render",
                &scene,
                "--renderer",
                renderer,
                "--backend",
                backend,
                "--width",
                "53",
                "--height",
                "19",
                "--out",
                &s(&out),
            ],
            &[("IMSYNTH_VALIDATION", "1")],
        );
        assert_code(&run, 0);
        let ours = read_exr(&out).unwrap();
        let attr = |k: &str| ours.attributes.get(k).cloned().unwrap_or_default();
        let meta = ExrMetadata {
            device: attr("imsynth.device"),
            driver: attr("imsynth.driver"),
            scene_hash: imsynth_scene::format::source_hash(TINY.as_bytes()),
            version: env!("CARGO_PKG_VERSION").into(),
        };
        check_header(&out, 53, 19, &meta);
        let second = SecondReader::read(&out, &dir);
        second.assert_holds(&ours.framebuffer, &format!("{renderer} on {backend}"));
        assert!(
            ours.framebuffer.id.iter().any(|&id| id != 0),
            "{renderer} on {backend}: nothing rendered"
        );
    }
}
