//! `imsynth diff A.exr B.exr`: compares two imsynth EXR files channel by channel
//! ([`crate::diff`] has the metrics and tolerances) and exits 0 when every chosen channel is
//! within tolerance, 1 when one is not or the images differ in size, 65 when a file is not a
//! readable imsynth EXR (corrupt, truncated, other channels), 74 when it cannot be read.
//!
//! The JSON report (`--json`, `schema_version` 1) is described once, in `docs/cli.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::cli::DiffArgs;
use crate::exit::ExitStatus;
use imsynth_scene::diff::{
    compare, heat_map, write_heat_map_exr, write_heat_map_png, Channel, ChannelDiff, ChannelStats,
    Diff, Tolerances,
};
use imsynth_scene::io::exr::{read_exr, ExrImage, ATTR_DEVICE, ATTR_SCENE_HASH};
use imsynth_scene::Error;

/// The version of the JSON layout in the module docs.
pub const DIFF_SCHEMA_VERSION: u32 = 1;

/// One input file in the JSON report.
#[derive(Debug, Serialize)]
struct FileReport<'a> {
    path: &'a Path,
    width: u32,
    height: u32,
    attributes: &'a BTreeMap<String, String>,
}

impl<'a> FileReport<'a> {
    fn new(path: &'a Path, image: &'a ExrImage) -> Self {
        Self {
            path,
            width: image.framebuffer.width,
            height: image.framebuffer.height,
            attributes: &image.attributes,
        }
    }
}

/// One channel in the JSON report.
#[derive(Debug, Serialize)]
struct ChannelReport<'a> {
    name: &'static str,
    passes: bool,
    #[serde(flatten)]
    stats: &'a ChannelStats,
}

/// The heat map files.
#[derive(Debug, Serialize)]
struct HeatMapFiles {
    exr: PathBuf,
    png: PathBuf,
}

/// The JSON report.
#[derive(Debug, Serialize)]
struct DiffReport<'a> {
    schema_version: u32,
    a: FileReport<'a>,
    b: FileReport<'a>,
    shape_mismatch: Option<String>,
    within_tolerance: bool,
    channels: Vec<ChannelReport<'a>>,
    heatmap: Option<HeatMapFiles>,
}

/// The chosen channels (all when none), each once, in the order given.
fn chosen_channels(given: &[Channel]) -> Vec<Channel> {
    let mut out: Vec<Channel> = Vec::new();
    for &c in if given.is_empty() {
        &Channel::ALL[..]
    } else {
        given
    } {
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

/// The tolerances of `--tolerance` over the defaults.
fn tolerances(args: &DiffArgs) -> Result<Tolerances, Error> {
    let mut t = Tolerances::default();
    for arg in &args.tolerances {
        for &c in &arg.channels {
            t.set(c, arg.value)
                .map_err(|e| Error::Request(e.to_string()))?;
        }
    }
    Ok(t)
}

/// A number in a short scientific form (`0` for zero, `inf` for infinity).
fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_infinite() {
        "inf".into()
    } else {
        format!("{v:.3e}")
    }
}

/// The text line of one channel.
fn channel_line(c: &ChannelDiff) -> String {
    let name = c.channel.name();
    let verdict = if c.passes() { "ok" } else { "DIFFERS" };
    match &c.stats {
        ChannelStats::Float(f) => {
            let at = f
                .max_at
                .map_or("-".into(), |p| format!("({}, {})", p.x, p.y));
            let psnr = f.psnr_db.map_or("-".into(), |p| format!("{p:.1}"));
            let mut line = format!(
                "{name:<9} {:<10} {:>10} {:>12} {:>10} {:>10} {:>8} {:>9} ({:.3}%) {verdict}",
                sci(f.tolerance),
                sci(f.max_abs),
                at,
                sci(f.mean_abs),
                sci(f.rmse),
                psnr,
                f.over_tolerance,
                f.over_share * 100.0,
            );
            if f.non_finite_mismatches > 0 {
                line.push_str(&format!(
                    "; {} non-finite mismatches",
                    f.non_finite_mismatches
                ));
            }
            line
        }
        ChannelStats::Uint(u) => match u.first {
            None => format!("{name:<9} {:<10} identical {verdict}", "exact"),
            Some(first) => format!(
                "{name:<9} {:<10} {} pixels differ ({:.3}%); first at ({}, {}): {} vs {} {verdict}",
                "exact",
                u.differing,
                u.differing_share * 100.0,
                first.at.x,
                first.at.y,
                first.a,
                first.b
            ),
        },
    }
}

/// A file's one-line description.
fn describe(label: &str, path: &Path, image: &ExrImage) -> String {
    let fb = &image.framebuffer;
    let attr = |k: &str| image.attributes.get(k).map_or("?", String::as_str);
    format!(
        "{label}: {} ({}x{}; device {}; scene {})",
        path.display(),
        fb.width,
        fb.height,
        attr(ATTR_DEVICE),
        attr(ATTR_SCENE_HASH)
    )
}

/// The text report.
fn text_report(args: &DiffArgs, a: &ExrImage, b: &ExrImage, diff: Result<&Diff, String>) {
    println!("{}", describe("A", &args.a, a));
    println!("{}", describe("B", &args.b, b));
    let diff = match diff {
        Ok(d) => d,
        Err(mismatch) => {
            println!("result: {mismatch}");
            return;
        }
    };
    println!(
        "{:<9} {:<10} {:>10} {:>12} {:>10} {:>10} {:>8} {:>9}",
        "channel", "tolerance", "max |d|", "at (x, y)", "mean |d|", "RMSE", "PSNR dB", "over tol"
    );
    for c in &diff.channels {
        println!("{}", channel_line(c));
    }
    let failed: Vec<&str> = diff
        .channels
        .iter()
        .filter(|c| !c.passes())
        .map(|c| c.channel.name())
        .collect();
    if failed.is_empty() {
        println!("result: within tolerance");
    } else {
        println!(
            "result: {} of {} channels differ ({})",
            failed.len(),
            diff.channels.len(),
            failed.join(", ")
        );
    }
}

/// Writes the heat maps of `--heatmap` (the EXR and the PNG beside it).
fn write_heat_maps(
    out: &Path,
    a: &ExrImage,
    b: &ExrImage,
    channels: &[Channel],
    t: &Tolerances,
) -> Result<HeatMapFiles, Error> {
    let heat = heat_map(&a.framebuffer, &b.framebuffer, channels, t)
        .map_err(|e| Error::Internal(e.to_string()))?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(imsynth_scene::FileError::on("create the folder", dir))?;
    }
    let png = out.with_extension("png");
    write_heat_map_exr(out, &heat)?;
    write_heat_map_png(&png, &heat)?;
    Ok(HeatMapFiles {
        exr: out.to_path_buf(),
        png,
    })
}

/// Runs `imsynth diff`; the status is 0 within tolerance, else 1.
///
/// # Errors
/// A bad option (2), a file that is not an imsynth EXR (65), a file that cannot be read or a
/// heat map that cannot be written (74).
pub fn diff(args: &DiffArgs) -> Result<ExitStatus, Error> {
    let channels = chosen_channels(&args.channels);
    let t = tolerances(args)?;
    if let Some(h) = &args.heatmap {
        if !h.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
            return Err(Error::Request(format!(
                "--heatmap must name an .exr file, got '{}'",
                h.display()
            )));
        }
    }
    let a = read_exr(&args.a)?;
    let b = read_exr(&args.b)?;
    let compared = compare(&a.framebuffer, &b.framebuffer, &channels, &t);
    let heatmap = match (&compared, &args.heatmap) {
        (Ok(_), Some(out)) => Some(write_heat_maps(out, &a, &b, &channels, &t)?),
        _ => None,
    };
    let passed = compared.as_ref().is_ok_and(Diff::within_tolerance);
    if args.json {
        let report = DiffReport {
            schema_version: DIFF_SCHEMA_VERSION,
            a: FileReport::new(&args.a, &a),
            b: FileReport::new(&args.b, &b),
            shape_mismatch: compared.as_ref().err().map(ToString::to_string),
            within_tolerance: passed,
            channels: compared.as_ref().map_or(Vec::new(), |d| {
                d.channels
                    .iter()
                    .map(|c| ChannelReport {
                        name: c.channel.name(),
                        passes: c.passes(),
                        stats: &c.stats,
                    })
                    .collect()
            }),
            heatmap,
        };
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::Internal(format!("cannot serialise the report: {e}")))?;
        println!("{text}");
    } else {
        text_report(args, &a, &b, compared.as_ref().map_err(ToString::to_string));
        if let Some(h) = &heatmap {
            println!("wrote {} and {}", h.exr.display(), h.png.display());
        }
    }
    Ok(if passed {
        ExitStatus::Ok
    } else {
        ExitStatus::ComparisonFailed
    })
}
