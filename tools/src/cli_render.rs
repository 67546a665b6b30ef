//! `imsynth render`: parse the scene, render it with the compute z-buffer or the ray tracer,
//! on the GPU (Vulkan) or the CPU reference, write the EXR (and the PNG preview) atomically,
//! with a progress spinner on stderr (hidden when stderr is not a terminal). Also the pieces
//! `profile` and `reference` share: the spinner, the Vulkan context and [`Renderers`].

use std::borrow::Cow;
use std::cell::OnceCell;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::raytrace::TraceOptions;
use imsynth_kernel::scene::Scene;
use imsynth_vk::deform::DeformStage;
use imsynth_vk::raytrace::RayTracer;
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::{Context, ContextOptions, VkError};
use indicatif::{ProgressBar, ProgressStyle};

use crate::animate::{frame_scene, parse_frames, Animation, Deformer};
use crate::cli::{Backend, RenderArgs, Renderer};
use crate::error::{Error, FileError};
use crate::exr_io::{write_exr, ExrMetadata};
use crate::image_io::write_png;
use crate::scene::{default_scene, load_scene, Overrides};

/// Device name recorded for the CPU z-buffer.
pub const CPU_DEVICE: &str = "CPU reference (imsynth-kernel raster)";
/// Device name recorded for the CPU ray tracer.
pub const CPU_TRACE_DEVICE: &str = "CPU reference (imsynth-kernel trace)";

/// The stage spinner on stderr.
pub struct Progress(ProgressBar);

impl Progress {
    /// A spinner ticking every 100 ms (drawn only when stderr is a terminal).
    #[must_use]
    pub fn new() -> Self {
        let bar = ProgressBar::new_spinner();
        if let Ok(style) = ProgressStyle::with_template("{spinner} [{elapsed}] {msg}") {
            bar.set_style(style);
        }
        bar.enable_steady_tick(Duration::from_millis(100));
        Self(bar)
    }

    /// Shows what is being done.
    pub fn stage(&self, message: String) {
        self.0.set_message(message);
    }

    /// Prints a line on stderr without garbling the spinner.
    pub fn note(&self, line: &str) {
        self.0.suspend(|| eprintln!("imsynth: {line}"));
    }

    /// Prints a line on stdout without garbling the spinner.
    pub fn println(&self, line: &str) {
        self.0.suspend(|| println!("{line}"));
    }
}

impl Default for Progress {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

/// A Vulkan context on `device` (index or name substring), else `IMSYNTH_DEVICE`, else the
/// best device; validation as `IMSYNTH_VALIDATION` says.
///
/// # Errors
/// A bad environment variable, no loader or device (69), a failed Vulkan call.
pub fn gpu_context(device: Option<&str>) -> Result<Context, Error> {
    let mut options = ContextOptions::from_env()?;
    if let Some(d) = device {
        options.device = Some(d.to_string());
    }
    Ok(Context::new(&options)?)
}

/// Fails (70) when the validation layer reported an error on `ctx`; reports warnings.
///
/// # Errors
/// A validation error.
pub fn check_validation(ctx: &Context, progress: &Progress) -> Result<(), Error> {
    let counters = ctx.validation();
    let first = || counters.first_message().unwrap_or_default();
    if counters.errors() > 0 {
        return Err(Error::Internal(format!(
            "the Vulkan validation layer reported {} error(s); first: {}",
            counters.errors(),
            first()
        )));
    }
    if counters.warnings() > 0 {
        progress.note(&format!(
            "warning: the Vulkan validation layer reported {} warning(s); first: {}",
            counters.warnings(),
            first()
        ));
    }
    Ok(())
}

/// The renderers of every (renderer, backend) pair; GPU pipelines are built on first use and
/// reused.
pub struct Renderers<'c> {
    ctx: Option<&'c Context>,
    zbuffer: OnceCell<ZBuffer<'c>>,
    raytracer: OnceCell<RayTracer<'c>>,
    deform: OnceCell<DeformStage<'c>>,
}

/// `cell`'s value, built by `make` on first use.
fn get_or_build<T>(
    cell: &OnceCell<T>,
    make: impl FnOnce() -> Result<T, VkError>,
) -> Result<&T, VkError> {
    if let Some(value) = cell.get() {
        return Ok(value);
    }
    let value = make()?;
    Ok(cell.get_or_init(|| value))
}

impl<'c> Renderers<'c> {
    /// Renderers using `ctx` for the GPU backend (`None`: CPU only).
    #[must_use]
    pub fn new(ctx: Option<&'c Context>) -> Self {
        Self {
            ctx,
            zbuffer: OnceCell::new(),
            raytracer: OnceCell::new(),
            deform: OnceCell::new(),
        }
    }

    /// `scene` at `frame` of `animation`, its objects deformed on `backend`: the GPU
    /// deformation kernel, or the CPU reference (see [`crate::animate::frame_scene`]).
    ///
    /// # Errors
    /// A frame past the clock (2), a deformation that fails (65), a Vulkan failure.
    pub fn frame_scene<'s>(
        &self,
        scene: &'s Scene,
        animation: &Animation,
        frame: u32,
        backend: Backend,
    ) -> Result<Cow<'s, Scene>, Error> {
        match (backend, self.ctx) {
            // The pipelines are built only for a scene that has deformations.
            (Backend::Gpu, Some(ctx)) if animation.is_animated() => {
                let stage = get_or_build(&self.deform, || DeformStage::new(ctx))?;
                frame_scene(scene, animation, frame, &Deformer::Gpu(stage))
            }
            _ => frame_scene(scene, animation, frame, &Deformer::Cpu),
        }
    }

    /// The device and driver names recorded for `backend` and `renderer`.
    #[must_use]
    pub fn device(&self, renderer: Renderer, backend: Backend) -> (String, String) {
        match (backend, self.ctx) {
            (Backend::Gpu, Some(ctx)) => (ctx.info().name.clone(), ctx.info().driver.clone()),
            _ => {
                let device = match renderer {
                    Renderer::Zbuffer => CPU_DEVICE,
                    Renderer::Raytrace => CPU_TRACE_DEVICE,
                };
                (
                    device.into(),
                    format!("imsynth-kernel {}", env!("CARGO_PKG_VERSION")),
                )
            }
        }
    }

    /// Renders `scene` with `renderer` on `backend` (`options` for the ray tracer).
    ///
    /// # Errors
    /// An invalid scene or ray-tracing option (65), a Vulkan failure, or the GPU backend
    /// without a context (70).
    pub fn render(
        &self,
        scene: &Scene,
        renderer: Renderer,
        backend: Backend,
        options: &TraceOptions,
    ) -> Result<Framebuffer, Error> {
        if backend == Backend::Cpu {
            return match renderer {
                Renderer::Zbuffer => Ok(imsynth_kernel::zbuffer::render(scene)?),
                Renderer::Raytrace => imsynth_kernel::raytrace::render(scene, options)
                    .map_err(|e| VkError::Trace(e).into()),
            };
        }
        let ctx = self
            .ctx
            .ok_or_else(|| Error::Internal("the GPU backend needs a Vulkan context".into()))?;
        Ok(match renderer {
            Renderer::Zbuffer => {
                get_or_build(&self.zbuffer, || ZBuffer::new(ctx))?
                    .render(scene)?
                    .framebuffer
            }
            Renderer::Raytrace => {
                get_or_build(&self.raytracer, || RayTracer::new(ctx))?
                    .render(scene, options)?
                    .framebuffer
            }
        })
    }
}

/// Checks the options clap cannot: `--out` names an `.exr` file; `--device` only with the GPU;
/// ray-tracer options only with the ray tracer.
fn check_args(args: &RenderArgs) -> Result<(), Error> {
    let is_exr = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if !is_exr || args.out.file_name().is_none() {
        return Err(Error::Usage(format!(
            "--out must name an .exr file, got '{}'",
            args.out.display()
        )));
    }
    if args.device.is_some() && args.backend == Backend::Cpu {
        return Err(Error::Usage(
            "--device only applies to --backend gpu".into(),
        ));
    }
    if let Some(text) = &args.frames {
        parse_frames(text)?;
    }
    if args.trace.given() && args.renderer != Renderer::Raytrace {
        return Err(Error::Usage(
            "--max-depth and --no-shadows only apply to --renderer raytrace".into(),
        ));
    }
    Ok(())
}

/// Runs `imsynth render`.
///
/// # Errors
/// Bad options (usage), an invalid scene (65), Vulkan unavailable (69), a render or write
/// failure.
pub fn render(args: &RenderArgs) -> Result<(), Error> {
    check_args(args)?;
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
    let range = frames.clone().unwrap_or(0..1);
    // Every frame is checked against the clock before Vulkan starts or a frame is rendered.
    loaded.animation.time(range.end - 1)?;
    let ctx = match args.backend {
        Backend::Gpu => {
            progress.stage("starting Vulkan".into());
            Some(gpu_context(args.device.as_deref())?)
        }
        Backend::Cpu => None,
    };
    let renderers = Renderers::new(ctx.as_ref());
    let (device, driver) = renderers.device(args.renderer, args.backend);
    progress.println(&format!("device: {device} (driver: {driver})"));
    let meta = ExrMetadata {
        device: device.clone(),
        driver,
        scene_hash: loaded.source_hash,
        version: env!("CARGO_PKG_VERSION").into(),
    };
    let count = range.len();
    let mut lines = Vec::new();
    for (n, frame) in range.enumerate() {
        let what = if frames.is_some() {
            format!(" frame {frame} ({}/{count})", n + 1)
        } else {
            String::new()
        };
        progress.stage(format!("deforming{what}"));
        let started = Instant::now();
        let scene = renderers.frame_scene(&loaded.scene, &loaded.animation, frame, args.backend)?;
        progress.stage(format!(
            "rendering{what} {}x{} with the {} on {device}",
            scene.width,
            scene.height,
            args.renderer.name()
        ));
        let framebuffer =
            renderers.render(&scene, args.renderer, args.backend, &args.trace.options())?;
        let elapsed = started.elapsed();
        if let Some(ctx) = &ctx {
            check_validation(ctx, &progress)?;
        }
        let out = match frames {
            Some(_) => frame_path(&args.out, frame),
            None => args.out.clone(),
        };
        progress.stage(format!("writing {}", out.display()));
        let written = write_outputs(&out, args.png, &framebuffer, &meta)?;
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

/// Writes the EXR and, when asked, the PNG beside it (creating the folder); returns the paths.
fn write_outputs(
    out: &Path,
    png: bool,
    framebuffer: &Framebuffer,
    meta: &ExrMetadata,
) -> Result<Vec<PathBuf>, Error> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(FileError::on("create the folder", dir))?;
    }
    write_exr(out, framebuffer, meta)?;
    let mut written = vec![out.to_path_buf()];
    if png {
        let png: PathBuf = out.with_extension("png");
        write_png(&png, framebuffer)?;
        written.push(png);
    }
    Ok(written)
}
