//! `imsynth dmc generate` and `imsynth dmc read` (issue 17): a Data Matrix marked on a plane,
//! cylinder or sphere rendered by the CPU z-buffer into a grey PNG with its ground truth
//! (`IMAGE.json`), and the paper's reader (`kernel::dmc::read_with`) on a PNG, its image steps
//! on the GPU kernels (`imsynth_vk::image::ImageGpu`) or the CPU reference (`kernel::dmc::Cpu`).
//! Every file is written whole or not at all.

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder, ImageError};
use imsynth_kernel::dmc::study::{self, StudyRow};
use imsynth_kernel::dmc::{
    generate, overlay::overlay, read_with, Cpu, Degradations, FrontEnd, GenerateOptions, GreyImage,
    ReadOptions, Style, SurfaceKind,
};
use imsynth_scene::io::atomic_write::{write_atomically, FileSet};
use imsynth_scene::io::input::{read_input, InputKind};
use imsynth_scene::io::plot::{encode_line_plot, LinePlot, Series};
use imsynth_scene::io::png::decode_image;
use imsynth_scene::render::Backend;
use imsynth_scene::{Error, FileError, ImageIoError};
use imsynth_vk::image::ImageGpu;

use crate::cli::{
    BackendArg, DmcArgs, DmcCommand, DmcGenerateArgs, DmcReadArgs, DmcStudyArgs, DmcStyleArg,
};
use crate::run::{check_validation, gpu_context, Progress};

/// Runs `imsynth dmc ...`.
///
/// # Errors
/// Bad options (2), a code that is not found or does not decode (65), files (74).
pub fn dmc(args: &DmcArgs) -> Result<(), Error> {
    match &args.command {
        DmcCommand::Generate(a) => generate_command(a),
        DmcCommand::Read(a) => read_command(a),
        DmcCommand::Study(a) => study_command(a),
    }
}

/// `OUT.json` beside `OUT.png`.
fn truth_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".json");
    PathBuf::from(name)
}

fn generate_command(a: &DmcGenerateArgs) -> Result<(), Error> {
    let opts = GenerateOptions {
        text: a.text.clone(),
        modules: a.modules,
        surface: a.surface.into(),
        arc: a.arc,
        symbol_size: a.symbol_size,
        style: match a.style {
            DmcStyleArg::Square => Style::Square,
            DmcStyleArg::Dot => Style::Dot,
        },
        view_angle_deg: a.view_angle,
        width: a.size,
        height: a.size,
        degrade: Degradations {
            noise: a.noise,
            blur: a.blur,
            ..Degradations::default()
        },
        seed: a.seed,
        ..GenerateOptions::default()
    };
    let (img, truth) = generate(&opts)?;
    let json = serde_json::to_string_pretty(&truth)
        .map_err(|e| Error::Internal(format!("ground truth as JSON: {e}")))?;
    write_png(
        &a.out,
        img.width,
        img.height,
        &img.pixels,
        ExtendedColorType::L8,
    )?;
    let path = truth_path(&a.out);
    write_atomically(&path, |w| {
        w.write_all(json.as_bytes())
            .map_err(FileError::on("write", &path))
    })?;
    println!(
        "wrote {} and {} ({}x{} modules, {:.1} px per module)",
        a.out.display(),
        path.display(),
        truth.modules.rows,
        truth.modules.cols,
        truth.pitch_px
    );
    Ok(())
}

fn read_command(a: &DmcReadArgs) -> Result<(), Error> {
    let image = read_grey(&a.image)?;
    let opts = ReadOptions::new(a.radius, a.symbol_size, a.surface.into());
    let reading = with_front_end(a.backend, a.device.as_deref(), |front, _| {
        Ok(read_with(&image, &opts, front)?)
    })?;
    if let Some(path) = &a.debug {
        let rgb = overlay(&image, &reading);
        write_png(
            path,
            rgb.width,
            rgb.height,
            &rgb.rgb,
            ExtendedColorType::Rgb8,
        )?;
    }
    if a.json {
        let json = serde_json::to_string_pretty(&reading)
            .map_err(|e| Error::Internal(format!("reading as JSON: {e}")))?;
        println!("{json}");
    } else {
        println!("{}", reading.text);
    }
    Ok(())
}

/// Runs `f` with the reader's front end of `backend` (the GPU kernels on `device`, or the CPU
/// reference) and the progress line; the GPU's validation messages are checked after it.
fn with_front_end<T>(
    backend: BackendArg,
    device: Option<&str>,
    f: impl FnOnce(&dyn FrontEnd, &Progress) -> Result<T, Error>,
) -> Result<T, Error> {
    let progress = Progress::new();
    match Backend::from(backend) {
        Backend::Cpu if device.is_some() => Err(Error::Request(
            "--device only applies to --backend gpu".into(),
        )),
        Backend::Cpu => f(&Cpu, &progress),
        Backend::Gpu => {
            progress.stage("starting Vulkan".into());
            let ctx = gpu_context(device)?;
            progress.stage(format!("reading on {}", ctx.info().name));
            let result = f(&ImageGpu::new(&ctx), &progress);
            check_validation(&ctx, &progress)?;
            result
        }
    }
}

fn study_command(a: &DmcStudyArgs) -> Result<(), Error> {
    let bad = |what: &str, v: f64, range: &str| {
        Err(Error::Request(format!(
            "dmc study: --{what} {v}: must be {range}"
        )))
    };
    for &arc in &a.arcs {
        if !(arc > 0.0 && arc <= 3.0) {
            return bad("arcs", arc, "in (0, 3]");
        }
    }
    for &v in &a.views {
        if !(0.0..80.0).contains(&v) {
            return bad("views", v, "in [0, 80) degrees");
        }
    }
    for &n in &a.noises {
        if !(0.0..=128.0).contains(&n) {
            return bad("noises", n, "in [0, 128] grey levels");
        }
    }
    let surfaces: Vec<SurfaceKind> = a.surfaces.iter().map(|&s| s.into()).collect();
    let cases = study::cases(&surfaces, &a.arcs, &a.views, &a.noises);
    let rows = with_front_end(a.backend, a.device.as_deref(), |front, progress| {
        Ok(cases
            .iter()
            .enumerate()
            .map(|(i, &case)| {
                progress.stage(format!(
                    "case {}/{}: {} arc/R {} view {} noise {}",
                    i + 1,
                    cases.len(),
                    surface_name(case.surface),
                    case.arc,
                    case.view_angle_deg,
                    case.noise
                ));
                study::run_case(case, front)
            })
            .collect::<Vec<_>>())
    })?;
    let table = study_table(&rows);
    let json = serde_json::to_string_pretty(&rows)
        .map_err(|e| Error::Internal(format!("study as JSON: {e}")))?;
    let plot_path = a.out.join("read_rate.png");
    let plot = encode_line_plot(&plot_path, &read_rate_plot(&rows))?;
    std::fs::create_dir_all(&a.out).map_err(FileError::on("create the folder", &a.out))?;
    let mut files = FileSet::new();
    files.write_bytes(&a.out.join("study.md"), table.as_bytes())?;
    files.write_bytes(&a.out.join("study.json"), json.as_bytes())?;
    files.write_bytes(&plot_path, &plot)?;
    files.commit()?;
    print!("{table}");
    let read = rows.iter().filter(|r| r.decoded).count();
    println!(
        "decoded {read} of {} cases; wrote {}/study.md, study.json, read_rate.png",
        rows.len(),
        a.out.display()
    );
    Ok(())
}

fn surface_name(s: SurfaceKind) -> &'static str {
    match s {
        SurfaceKind::Plane => "plane",
        SurfaceKind::Cylinder => "cylinder",
        SurfaceKind::Sphere => "sphere",
    }
}

/// The study as a Markdown table, one row per case.
fn study_table(rows: &[StudyRow]) -> String {
    let mut t = String::from(
        "| surface | arc/R | view | noise | decoded | module errors | grid RMS px (pitch) | classified | failure |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let or_dash = |v: Option<String>| v.unwrap_or_else(|| "-".into());
    for r in rows {
        let c = r.case;
        t.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            surface_name(c.surface),
            c.arc,
            c.view_angle_deg,
            c.noise,
            if r.decoded { "yes" } else { "no" },
            or_dash(r.module_errors.map(|n| n.to_string())),
            or_dash(
                r.reprojection_rms_px
                    .map(|e| format!("{e:.2} ({:.1})", r.pitch_px))
            ),
            or_dash(
                r.classified_right
                    .map(|k| if k { "right" } else { "wrong" }.to_string())
            ),
            or_dash(r.failure.as_ref().map(|f| f.replace('|', "/"))),
        ));
    }
    t
}

/// The share of decoded cases against arc/R, one line per surface and noise level (over the
/// view angles).
fn read_rate_plot(rows: &[StudyRow]) -> LinePlot {
    let mut keys: Vec<(SurfaceKind, u64)> = Vec::new();
    for r in rows {
        let key = (r.case.surface, r.case.noise.to_bits());
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    let series = keys
        .iter()
        .map(|&(surface, noise)| {
            let mut arcs: Vec<f64> = Vec::new();
            for r in rows {
                if (r.case.surface, r.case.noise.to_bits()) == (surface, noise)
                    && !arcs.contains(&r.case.arc)
                {
                    arcs.push(r.case.arc);
                }
            }
            arcs.sort_by(f64::total_cmp);
            let points = arcs
                .iter()
                .map(|&arc| {
                    let of: Vec<&StudyRow> = rows
                        .iter()
                        .filter(|r| {
                            (r.case.surface, r.case.noise.to_bits(), r.case.arc)
                                == (surface, noise, arc)
                        })
                        .collect();
                    let read = of.iter().filter(|r| r.decoded).count();
                    (arc, read as f64 / of.len() as f64)
                })
                .collect();
            Series {
                name: format!("{} noise {}", surface_name(surface), f64::from_bits(noise)),
                points,
            }
        })
        .collect();
    LinePlot {
        title: format!("Data Matrix read rate ({})", study::STUDY_TEXT),
        x_label: "symbol width / radius (plane: 1)".into(),
        y_label: "share decoded".into(),
        y_range: (-0.05, 1.05),
        series,
    }
}

/// Reads an image file as 8-bit grey (luma of a colour image).
fn read_grey(path: &Path) -> Result<GreyImage, Error> {
    let bytes = read_input(path, InputKind::Image, "read").map_err(ImageIoError::from)?;
    let decoded = decode_image(Cursor::new(bytes), path)?;
    let grey = decoded.to_luma8();
    Ok(GreyImage {
        width: grey.width(),
        height: grey.height(),
        pixels: grey.into_raw(),
    })
}

/// Writes 8-bit pixels as a PNG, atomically.
fn write_png(
    path: &Path,
    w: u32,
    h: u32,
    bytes: &[u8],
    kind: ExtendedColorType,
) -> Result<(), Error> {
    let encode = |reason: String| ImageIoError::Encode {
        path: path.to_path_buf(),
        reason,
    };
    write_atomically(path, |writer| {
        PngEncoder::new(writer)
            .write_image(bytes, w, h, kind)
            .map_err(|e| match e {
                ImageError::IoError(source) => FileError::on("write", path)(source).into(),
                other => encode(other.to_string()),
            })
    })
    .map_err(Error::Image)
}
