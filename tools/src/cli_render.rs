//! `imsynth render`: parse the scene, render it with the compute z-buffer or the ray tracer,
//! on the GPU (Vulkan) or the CPU reference, write the EXR (and the PNG preview) atomically,
//! with a progress spinner on stderr (hidden when stderr is not a terminal). Also the pieces
//! `profile` and `reference` share: the spinner, the Vulkan context and [`Renderers`].

use std::cell::OnceCell;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use imsynth_kernel::image::Framebuffer;
use imsynth_kernel::scene::Scene;
use imsynth_kernel::trace::TraceOptions;
use imsynth_vk::raytrace::RayTracer;
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::{Context, ContextOptions, VkError};
use indicatif::{ProgressBar, ProgressStyle};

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
                Renderer::Zbuffer => Ok(imsynth_kernel::raster::render(scene)?),
                Renderer::Raytrace => imsynth_kernel::trace::render(scene, options)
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
    let s = &loaded.scene;
    progress.stage(format!(
        "rendering {}x{} with the {} on {device}",
        s.width,
        s.height,
        args.renderer.name()
    ));
    let started = Instant::now();
    let framebuffer = renderers.render(s, args.renderer, args.backend, &args.trace.options())?;
    let elapsed = started.elapsed();
    if let Some(ctx) = &ctx {
        check_validation(ctx, &progress)?;
    }
    progress.stage(format!("writing {}", args.out.display()));
    let meta = ExrMetadata {
        device,
        driver,
        scene_hash: loaded.source_hash,
        version: env!("CARGO_PKG_VERSION").into(),
    };
    let written = write_outputs(args, &framebuffer, &meta)?;
    drop(progress);
    let (w, h) = (framebuffer.width, framebuffer.height);
    println!("rendered {w}x{h} in {:.1} ms", elapsed.as_secs_f64() * 1e3);
    for path in written {
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Writes the EXR and, when asked, the PNG beside it (creating the folder); returns the paths.
fn write_outputs(
    args: &RenderArgs,
    framebuffer: &Framebuffer,
    meta: &ExrMetadata,
) -> Result<Vec<PathBuf>, Error> {
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(FileError::on("create the folder", dir))?;
    }
    write_exr(&args.out, framebuffer, meta)?;
    let mut written = vec![args.out.clone()];
    if args.png {
        let png: PathBuf = Path::new(&args.out).with_extension("png");
        write_png(&png, framebuffer)?;
        written.push(png);
    }
    Ok(written)
}
