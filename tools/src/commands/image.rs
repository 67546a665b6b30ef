//! `imsynth image IN.(png|exr) --op OP [k=v ...] [--op ...] --out OUT.(png|exr) [--histogram
//! PLOT.png]`: a chain of
//! the image operations of course chapter I (`imsynth_kernel::image::Op`) on the GPU kernels
//! (`imsynth_vk::image`, one submission) or the CPU reference. Files through
//! `imsynth_scene::io::image_file`. Bad ops or parameters exit 2, unreadable files 74,
//! undecodable or unsupported images and missing channels 65.

use std::time::Instant;

use imsynth_kernel::image::histogram::plot_data;
use imsynth_kernel::image::{run_chain, Component, ImageError, Op, SampleType};
use imsynth_scene::io::atomic_write::FileSet;
use imsynth_scene::io::histogram_plot::encode_histogram_plot;
use imsynth_scene::io::image_file::{read_image, stage_image};
use imsynth_scene::render::Backend;
use imsynth_scene::{Error, FileError};
use imsynth_vk::image::{GpuImageError, ImageGpu};
use serde_json::json;

use crate::cli::ImageArgs;
use crate::run::{check_validation, gpu_context, Progress};

/// A chain's error: an image over the host memory budget is too large a request (65); any other
/// is a bad op or parameter (2).
fn chain_error(e: ImageError) -> Error {
    match e {
        ImageError::Memory(m) => Error::Memory(m),
        other => Error::Request(other.to_string()),
    }
}

/// Device name printed for the CPU reference.
pub const CPU_IMAGE_DEVICE: &str = "CPU reference (imsynth-kernel image)";

/// The ops of the command line: the words of every `--op`, where a word without `=` (an op
/// name) starts an op and `key=value` words are its parameters.
fn parse_ops(words: &[String]) -> Result<Vec<Op>, Error> {
    let mut groups: Vec<(&str, Vec<&str>)> = Vec::new();
    for w in words {
        match groups.last_mut() {
            Some((_, params)) if w.contains('=') => params.push(w),
            _ if w.contains('=') => {
                return Err(Error::Request(format!(
                    "--op {w}: an op name comes before its key=value parameters"
                )))
            }
            _ => groups.push((w, Vec::new())),
        }
    }
    groups
        .iter()
        .map(|(name, params)| Op::parse(name, params).map_err(|e| Error::Request(e.to_string())))
        .collect()
}

fn component_json(c: &Component) -> serde_json::Value {
    json!({
        "label": c.label,
        "area": c.area,
        "left": c.left,
        "top": c.top,
        "width": c.width,
        "height": c.height,
        "centroid": c.centroid,
    })
}

/// Runs `imsynth image`.
///
/// # Errors
/// Bad options, ops or parameters (2), an unreadable (74) or invalid (65) image, an image over
/// a device limit (65), Vulkan unavailable (69), a write failure (74).
pub fn image(args: &ImageArgs) -> Result<(), Error> {
    let backend = Backend::from(args.backend);
    if args.device.is_some() && backend == Backend::Cpu {
        return Err(Error::Request(
            "--device only applies to --backend gpu".into(),
        ));
    }
    let ops = parse_ops(&args.ops)?;
    if let Some(plot) = &args.histogram {
        if !plot
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        {
            return Err(Error::Request(format!(
                "--histogram {}: the plot is a PNG (give OUT.png)",
                plot.display()
            )));
        }
        if *plot == args.out {
            return Err(Error::Request(format!(
                "--histogram {}: the same path as --out",
                plot.display()
            )));
        }
    }
    let progress = Progress::new();
    progress.stage(format!("reading {}", args.input.display()));
    let input = read_image(&args.input, args.channel.as_deref())?;
    let started = Instant::now();
    let (output, threshold, components, timings, device) = match backend {
        Backend::Cpu => {
            progress.stage(format!("running on {CPU_IMAGE_DEVICE}"));
            let out = run_chain(&ops, &input).map_err(chain_error)?;
            (
                out.image,
                out.threshold,
                out.components,
                Vec::new(),
                CPU_IMAGE_DEVICE.to_string(),
            )
        }
        Backend::Gpu => {
            progress.stage("starting Vulkan".into());
            let ctx = gpu_context(args.device.as_deref())?;
            let device = ctx.info().name.clone();
            progress.stage(format!("running on {device}"));
            let out = ImageGpu::new(&ctx)
                .run_chain(&ops, &input)
                .map_err(|e| match e {
                    GpuImageError::Image(i) => chain_error(i),
                    GpuImageError::Vk(v) => Error::Vk(v),
                })?;
            check_validation(&ctx, &progress)?;
            (
                out.image,
                out.threshold,
                out.components,
                out.timings,
                device,
            )
        }
    };
    let elapsed = started.elapsed();
    let exr_out = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    let is_u8 = output.sample_type() == SampleType::U8;
    if exr_out == is_u8 {
        return Err(Error::Request(format!(
            "--out {}: the chain ends with {}; 8-bit results are written as .png, f32 and \
             label results as .exr (or end the chain with --op normalize depth=u8)",
            args.out.display(),
            output.shape()
        )));
    }
    let names: Vec<&str> = ops.iter().map(Op::name).collect();
    let mut files = FileSet::new();
    for path in std::iter::once(&args.out).chain(&args.histogram) {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(FileError::on("create the folder", dir))?;
        }
    }
    progress.stage(format!("writing {}", args.out.display()));
    stage_image(&mut files, &args.out, &output)?;
    if let Some(plot) = &args.histogram {
        let (before, after) = plot_data(&input, &output);
        let png = encode_histogram_plot(plot, &before, &after, &names.join(" -> "))?;
        files.write_bytes(plot, &png)?;
    }
    files.commit()?;
    drop(progress);
    if args.json {
        let report = json!({
            "input": args.input.display().to_string(),
            "output": args.out.display().to_string(),
            "device": device,
            "ops": names,
            "shape": output.shape(),
            "milliseconds": elapsed.as_secs_f64() * 1e3,
            "timings": timings
                .iter()
                .map(|t| json!({"label": t.label, "ms": t.duration_ns * 1e-6}))
                .collect::<Vec<_>>(),
            "otsu_threshold": threshold,
            "components": components.as_ref().map(Vec::len),
            "component_table": components
                .as_ref()
                .map(|c| c.iter().map(component_json).collect::<Vec<_>>()),
        });
        println!("{report:#}");
    } else {
        println!(
            "ran {} op(s) on {} on {device} in {:.1} ms",
            ops.len(),
            input.shape(),
            elapsed.as_secs_f64() * 1e3
        );
        if let Some(t) = threshold {
            println!("otsu threshold {t}");
        }
        if let Some(c) = &components {
            println!("{} components", c.len());
        }
        println!("wrote {} ({})", args.out.display(), output.shape());
        if let Some(plot) = &args.histogram {
            println!("wrote {} (histograms before and after)", plot.display());
        }
    }
    Ok(())
}
