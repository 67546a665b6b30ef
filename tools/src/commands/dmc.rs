//! `imsynth dmc generate` and `imsynth dmc read` (issue 17): a Data Matrix marked on a plane,
//! cylinder or sphere rendered by the CPU z-buffer into a grey PNG with its ground truth
//! (`IMAGE.json`), and the paper's reader (`kernel::dmc::read_with`, CPU front end) on a PNG.
//! Every file is written whole or not at all.

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder, ImageError};
use imsynth_kernel::dmc::{
    generate, overlay::overlay, read_with, Cpu, Degradations, GenerateOptions, GreyImage,
    ReadOptions, Style,
};
use imsynth_scene::io::atomic_write::write_atomically;
use imsynth_scene::io::input::{read_input, InputKind};
use imsynth_scene::io::png::decode_image;
use imsynth_scene::{Error, FileError, ImageIoError};

use crate::cli::{DmcArgs, DmcCommand, DmcGenerateArgs, DmcReadArgs, DmcStyleArg};

/// Runs `imsynth dmc ...`.
///
/// # Errors
/// Bad options (2), a code that is not found or does not decode (65), files (74).
pub fn dmc(args: &DmcArgs) -> Result<(), Error> {
    match &args.command {
        DmcCommand::Generate(a) => generate_command(a),
        DmcCommand::Read(a) => read_command(a),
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
    let reading = read_with(&image, &opts, &Cpu)?;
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
