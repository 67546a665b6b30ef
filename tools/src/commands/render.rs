//! `imsynth render`: parse the scene, render it with the compute z-buffer or the ray tracer,
//! on the GPU (Vulkan) or the CPU reference (with `--style`, line-drawn: the sketches of the
//! objects' virtual lights over the style's z-buffer image), write the EXR (and the PNG
//! preview, the SVG chains) atomically, with a progress spinner on stderr (hidden when stderr
//! is not a terminal).

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::line_drawing::raster::{Hidden, LineStyle, Mode};
use imsynth_kernel::line_drawing::DrawOptions;
use imsynth_scene::format::{default_scene, load_scene, Overrides};
use imsynth_scene::io::atomic_write::FileSet;
use imsynth_scene::io::exr::{encode_exr, ExrMetadata};
use imsynth_scene::io::png::encode_png;
use imsynth_scene::line_drawing::LineRenderer;
use imsynth_scene::memory::check_render_memory;
use imsynth_scene::render::{Backend, Renderer, Renderers};
use imsynth_scene::{Error, FileError};

use crate::cli::{HiddenArg, RenderArgs};
use crate::run::{check_validation, gpu_context, Progress};

/// Checks the options clap cannot: `--out` names an `.exr` file; `--device` only with the GPU;
/// ray-tracer options only with the ray tracer.
fn check_args(args: &RenderArgs) -> Result<(), Error> {
    let (renderer, backend) = (Renderer::from(args.renderer), Backend::from(args.backend));
    let is_exr = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if !is_exr || args.out.file_name().is_none() {
        return Err(Error::Request(format!(
            "--out must name an .exr file, got '{}'",
            args.out.display()
        )));
    }
    if args.device.is_some() && backend == Backend::Cpu {
        return Err(Error::Request(
            "--device only applies to --backend gpu".into(),
        ));
    }
    if let Some(text) = &args.frames {
        parse_frames(text)?;
    }
    if args.gpu_from.is_some() && (renderer != Renderer::Zbuffer || backend != Backend::Gpu) {
        return Err(Error::Request(
            "--gpu-from only applies to --renderer zbuffer on --backend gpu".into(),
        ));
    }
    if args.trace.given() && renderer != Renderer::Raytrace {
        return Err(Error::Request(
            "--max-depth and --no-shadows only apply to --renderer raytrace".into(),
        ));
    }
    if args.style.is_none()
        && (args.lines_mode.is_some() || args.hidden.is_some() || args.svg.is_some())
    {
        return Err(Error::Request(
            "--lines-mode, --hidden and --svg only apply with --style".into(),
        ));
    }
    if args.style.is_some() && renderer != Renderer::Zbuffer {
        return Err(Error::Request(
            "--style draws over the z-buffer: it needs --renderer zbuffer".into(),
        ));
    }
    if args.hidden.is_some() && args.lines_mode.is_some_and(|m| m != 1) {
        return Err(Error::Request(
            "--hidden only applies to --lines-mode 1".into(),
        ));
    }
    if let Some(svg) = &args.svg {
        let is_svg = svg
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
        if !is_svg || svg.file_name().is_none() {
            return Err(Error::Request(format!(
                "--svg must name an .svg file, got '{}'",
                svg.display()
            )));
        }
    }
    Ok(())
}

/// The line-drawing options of `--style`, `--lines-mode` and `--hidden` (`None` without
/// `--style`).
fn draw_options(args: &RenderArgs) -> Option<DrawOptions> {
    let style = args.style?.into();
    let mode = match args.lines_mode.unwrap_or(1) {
        2 => Mode::DepthTest,
        3 => Mode::Edges,
        _ => Mode::Quantitative,
    };
    let defaults = LineStyle::default();
    let hidden = match args.hidden {
        Some(HiddenArg::Omit) => Hidden::Omit,
        Some(HiddenArg::Dashed) | None => defaults.hidden,
    };
    Some(DrawOptions {
        mode,
        style,
        line: LineStyle { hidden, ..defaults },
        ..DrawOptions::default()
    })
}

/// Runs `imsynth render`.
///
/// # Errors
/// Bad options (usage), an invalid scene (65), Vulkan unavailable (69), a render or write
/// failure.
pub fn render(args: &RenderArgs) -> Result<(), Error> {
    check_args(args)?;
    let (renderer, backend) = (Renderer::from(args.renderer), Backend::from(args.backend));
    let progress = Progress::new();
    let source = args
        .scene
        .as_ref()
        .map_or("the default scene".into(), |p| format!("'{}'", p.display()));
    progress.stage(format!("parsing {source}"));
    let overrides = Overrides {
        width: args.width,
        height: args.height,
        shading: args.shading.map(Into::into),
    };
    let loaded = match &args.scene {
        Some(path) => load_scene(path, &overrides)?,
        None => default_scene(&overrides)?,
    };
    for w in &loaded.warnings {
        progress.note(&format!("warning: {w}"));
    }
    let frames = match &args.frames {
        Some(text) => Some(parse_frames(text)?),
        None => None,
    };
    check_render_memory(loaded.scene.width, loaded.scene.height, args.png)?;
    let range = frames.clone().unwrap_or(0..1);
    // Every frame is checked against the clock before Vulkan starts or a frame is rendered.
    loaded.animation.time(range.end - 1)?;
    let ctx = match backend {
        Backend::Gpu => {
            progress.stage("starting Vulkan".into());
            Some(gpu_context(args.device.as_deref())?)
        }
        Backend::Cpu => None,
    };
    let mut renderers = Renderers::new(ctx.as_ref());
    if let Some(stage) = args.gpu_from {
        renderers = renderers.with_gpu_from(stage.into());
    }
    let (device, driver) = renderers.device(renderer, backend);
    progress.println(&format!("device: {device} (driver: {driver})"));
    let meta = ExrMetadata {
        device: device.clone(),
        driver,
        scene_hash: loaded.source_hash,
        version: env!("CARGO_PKG_VERSION").into(),
    };
    let count = range.len();
    // Built once from the rest meshes: every frame of a sequence has their topology.
    let draw = match draw_options(args) {
        Some(options) => Some((options, LineRenderer::new(&loaded.scene, &loaded.lines)?)),
        None => None,
    };
    let mut sequence = renderers.sequence(&loaded.scene, &loaded.animation);
    let mut lines = Vec::new();
    for (n, frame) in range.enumerate() {
        let what = if frames.is_some() {
            format!(" frame {frame} ({}/{count})", n + 1)
        } else {
            String::new()
        };
        progress.stage(format!(
            "deforming and rendering{what} {}x{} with the {} on {device}",
            loaded.scene.width,
            loaded.scene.height,
            renderer.name()
        ));
        let started = Instant::now();
        let (framebuffer, svg) = match &draw {
            Some((options, drawer)) => {
                let scene =
                    renderers.frame_scene(&loaded.scene, &loaded.animation, frame, backend)?;
                let drawn = drawer.draw(&renderers, &scene, backend, options)?;
                if drawn.sketch_edges == 0 {
                    let at = match frames {
                        Some(_) => format!("frame {frame}: "),
                        None => String::new(),
                    };
                    progress.note(&format!(
                        "warning: {at}no edge is a sketch: the drawing has no lines"
                    ));
                }
                (drawn.framebuffer, Some(drawn.svg))
            }
            None => (
                sequence.render(frame, renderer, backend, &args.trace.options())?,
                None,
            ),
        };
        let elapsed = started.elapsed();
        if let Some(ctx) = &ctx {
            check_validation(ctx, &progress)?;
        }
        let out = match frames {
            Some(_) => frame_path(&args.out, frame),
            None => args.out.clone(),
        };
        progress.stage(format!("writing {}", out.display()));
        let svg_path = args.svg.as_ref().map(|path| match frames {
            Some(_) => frame_path(path, frame),
            None => path.clone(),
        });
        let svg = svg_path.as_deref().zip(svg.as_deref());
        let written = write_outputs(&out, args.png, svg, &framebuffer, &meta)?;
        let (w, h) = (framebuffer.width, framebuffer.height);
        let line = format!(
            "rendered{what} {w}x{h} in {:.1} ms",
            elapsed.as_secs_f64() * 1e3
        );
        progress.println(&line);
        lines.extend(written.iter().map(|p| format!("wrote {}", p.display())));
    }
    drop(progress);
    for line in lines {
        println!("{line}");
    }
    Ok(())
}

/// The file of `frame` in a sequence: `out` with `_NNNN` (four digits at least) before the
/// extension, e.g. `out/render_0007.exr`.
#[must_use]
pub fn frame_path(out: &Path, frame: u32) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or_else(Default::default, |s| s.to_string_lossy());
    let ext = out
        .extension()
        .map_or_else(Default::default, |e| e.to_string_lossy());
    out.with_file_name(format!("{stem}_{frame:04}.{ext}"))
}

/// Writes the EXR and, when asked, the PNG beside it and the line drawing's SVG text to its
/// path (creating the folders) as one set: all are complete in their temporary files before
/// any replaces an old one (so a failed PNG leaves the old EXR, and of concurrent runs to one
/// `--out` the last to finish wins all); returns the paths.
fn write_outputs(
    out: &Path,
    png: bool,
    svg: Option<(&Path, &str)>,
    framebuffer: &Framebuffer,
    meta: &ExrMetadata,
) -> Result<Vec<PathBuf>, Error> {
    let svg_dir = svg.and_then(|(path, _)| path.parent());
    for dir in [out.parent(), svg_dir].into_iter().flatten() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(FileError::on("create the folder", dir))?;
        }
    }
    let mut set = FileSet::new();
    set.write_bytes(out, &encode_exr(out, framebuffer, meta)?)?;
    let mut written = vec![out.to_path_buf()];
    if png {
        let png: PathBuf = out.with_extension("png");
        set.write_bytes(&png, &encode_png(&png, framebuffer)?)?;
        written.push(png);
    }
    if let Some((path, text)) = svg {
        set.write_bytes(path, text.as_bytes())?;
        written.push(path.to_path_buf());
    }
    set.commit()?;
    Ok(written)
}

/// Parses a frame range: `N`, `A..B` (B excluded) or `A..=B`.
///
/// # Errors
/// Text that is not a range, or an empty range ([`Error::Request`]).
pub fn parse_frames(text: &str) -> Result<Range<u32>, Error> {
    let bad = || {
        Error::Request(format!(
            "--frames must be N, A..B (B excluded) or A..=B, got '{text}'"
        ))
    };
    let num = |s: &str| s.trim().parse::<u32>().map_err(|_| bad());
    let past = |n: u32| {
        n.checked_add(1).ok_or_else(|| {
            Error::Request(format!(
                "--frames: frame {n} is past every master clock (at most {} frames)",
                imsynth_scene::format::deform::MAX_FRAMES
            ))
        })
    };
    let range = if let Some((a, b)) = text.split_once("..=") {
        num(a)?..past(num(b)?)?
    } else if let Some((a, b)) = text.split_once("..") {
        num(a)?..num(b)?
    } else {
        let n = num(text)?;
        n..past(n)?
    };
    if range.is_empty() {
        return Err(Error::Request(format!(
            "--frames '{text}' is an empty range"
        )));
    }
    Ok(range)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges_parse_like_rust_ranges() {
        assert_eq!(parse_frames("0..50").unwrap(), 0..50);
        assert_eq!(parse_frames("3..=5").unwrap(), 3..6);
        assert_eq!(parse_frames("7").unwrap(), 7..8);
        for bad in [
            "",
            "a..b",
            "5..5",
            "9..2",
            "-1..3",
            "1..2..3",
            "4294967295..=4294967295",
        ] {
            assert!(
                matches!(parse_frames(bad), Err(Error::Request(_))),
                "'{bad}' accepted"
            );
        }
    }
}
