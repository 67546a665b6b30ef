//! The `imsynth` command line's arguments (clap derive): the subcommands and their options,
//! with the command line's own value types (`BackendArg`, `RendererArg`, `ShadingArg`) mapped
//! into the library's. Running and error reporting are in [`crate::app`].

use std::path::PathBuf;

use clap::{ArgGroup, Args, Parser, Subcommand, ValueEnum};
use imsynth_kernel::line_drawing::style::Style;
use imsynth_kernel::raytrace::{TraceOptions, MAX_TRACE_DEPTH};
use imsynth_kernel::scene::ShadingMode;
use imsynth_kernel::scene::MAX_IMAGE_SIDE;
use imsynth_kernel::zbuffer::Stage;
use imsynth_scene::diff::{tolerance_channels, Channel};
use imsynth_scene::render::{Backend, Renderer};
use imsynth_vk::present::PresentMode;

/// Renders scenes with the compute z-buffer or ray tracer (GPU, Vulkan) or their CPU
/// references; profiles, compares and checks the results.
#[derive(Debug, Parser)]
#[command(name = "imsynth", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The clap command of [`Cli`], with the help text built at run time: `imsynth mesh --help`
/// lists every object kind with its fields.
#[must_use]
pub fn command() -> clap::Command {
    use clap::CommandFactory;
    Cli::command().mut_subcommand("mesh", |mesh| {
        mesh.after_help(format!(
            "Kinds and their parameters (as in a scene file's [[objects]]; every kind also \
             takes transforms):\n{}",
            imsynth_scene::format::object_kinds_help()
        ))
    })
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene file (or the built-in default scene) to an EXR file.
    Render(RenderArgs),
    /// List the Vulkan devices, their drivers and the limits imsynth depends on.
    Devices,
    /// Time a GPU kernel per stage (GPU timestamps, warm-up, N runs, median/min/max/spread).
    Profile(ProfileArgs),
    /// Compare two imsynth EXR files channel by channel (exit 0 within tolerance, 1 not).
    Diff(DiffArgs),
    /// Check (or update) the reference images of a reference set (tests/reference).
    Reference(ReferenceArgs),
    /// Write any primitive, surface or terrain of the scene format as an OBJ file.
    Mesh(MeshArgs),
    /// Deform an OBJ mesh with a deformation spec (TOML) and write the result as OBJ.
    Deform(DeformArgs),
    /// Show a scene live in a window (X11), rendered by the GPU kernels (docs/viewer.md).
    View(ViewArgs),
    /// Data Matrix codes on curved surfaces: render one to an image, or read one.
    Dmc(DmcArgs),
    /// Run a chain of image operations (course chapter I) on a PNG or EXR image.
    Image(ImageArgs),
}

/// `imsynth view`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// Scene file (TOML); the built-in default scene when omitted.
    pub scene: Option<PathBuf>,
    /// The renderer to start with (a key switches).
    #[arg(long, value_enum, default_value_t = RendererArg::Zbuffer)]
    pub renderer: RendererArg,
    /// Vulkan device: index or name substring (default: IMSYNTH_DEVICE, else the best one).
    #[arg(long)]
    pub device: Option<String>,
    /// Present mode; FIFO (vsync) by default, the others where the surface supports them.
    #[arg(long, value_enum, default_value_t = PresentArg::Fifo)]
    pub present: PresentArg,
    /// Draw N frames, then exit 0.
    #[arg(long, value_name = "N")]
    pub exit_after: Option<u64>,
    /// Replay timed actions from FILE (format in docs/viewer.md).
    #[arg(long, value_name = "FILE")]
    pub script: Option<PathBuf>,
    /// Write every drawn frame's wall time and GPU stage times to FILE (JSON) on exit.
    #[arg(long, value_name = "FILE")]
    pub json_timings: Option<PathBuf>,
    /// Ray tracer options.
    #[command(flatten)]
    pub trace: TraceArgs,
}

/// A swapchain present mode (`--present`; the Vulkan layer's [`PresentMode`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PresentArg {
    /// Vertical-blank synchronised, every frame queued (always supported).
    Fifo,
    /// Vertical-blank synchronised, the newest frame replaces the queued one.
    Mailbox,
    /// Not synchronised (may tear).
    Immediate,
}

impl From<PresentArg> for PresentMode {
    fn from(p: PresentArg) -> Self {
        match p {
            PresentArg::Fifo => Self::Fifo,
            PresentArg::Mailbox => Self::Mailbox,
            PresentArg::Immediate => Self::Immediate,
        }
    }
}

/// `imsynth dmc`.
#[derive(Debug, Args)]
pub struct DmcArgs {
    /// Generate or read.
    #[command(subcommand)]
    pub command: DmcCommand,
}

/// `imsynth dmc generate|read`.
#[derive(Debug, Subcommand)]
pub enum DmcCommand {
    /// Mark a code on a plane, cylinder or sphere, render it (CPU z-buffer) and write the grey
    /// PNG and its ground truth as IMAGE.json.
    Generate(DmcGenerateArgs),
    /// Read a code from a grey (or colour) PNG and print its text.
    Read(DmcReadArgs),
    /// The accuracy study: generate and read a grid of cases, print the table and write
    /// study.md, study.json and read_rate.png into --out.
    Study(DmcStudyArgs),
}

/// A surface on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DmcSurfaceArg {
    /// Flat.
    Plane,
    /// A cylinder (axis along the symbol's columns).
    Cylinder,
    /// A sphere.
    Sphere,
}

impl From<DmcSurfaceArg> for imsynth_kernel::dmc::SurfaceKind {
    fn from(s: DmcSurfaceArg) -> Self {
        match s {
            DmcSurfaceArg::Plane => Self::Plane,
            DmcSurfaceArg::Cylinder => Self::Cylinder,
            DmcSurfaceArg::Sphere => Self::Sphere,
        }
    }
}

/// The surface model the reader uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DmcReadSurfaceArg {
    /// The classification's, the others tried after it.
    Auto,
    /// Flat.
    Plane,
    /// A cylinder of radius `--radius`.
    Cylinder,
    /// A sphere of radius `--radius`.
    Sphere,
}

impl From<DmcReadSurfaceArg> for imsynth_kernel::dmc::SurfaceChoice {
    fn from(s: DmcReadSurfaceArg) -> Self {
        match s {
            DmcReadSurfaceArg::Auto => Self::Auto,
            DmcReadSurfaceArg::Plane => Self::Plane,
            DmcReadSurfaceArg::Cylinder => Self::Cylinder,
            DmcReadSurfaceArg::Sphere => Self::Sphere,
        }
    }
}

/// How modules are marked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DmcStyleArg {
    /// Printed squares.
    Square,
    /// Dot-peened round dots.
    Dot,
}

/// `imsynth dmc generate`.
#[derive(Debug, Args)]
pub struct DmcGenerateArgs {
    /// Text to encode.
    #[arg(long)]
    pub text: String,
    /// The surface the code is marked on.
    #[arg(long, value_enum, default_value_t = DmcSurfaceArg::Sphere)]
    pub surface: DmcSurfaceArg,
    /// Symbol width over the surface radius (ignored on a plane).
    #[arg(long, default_value_t = 0.8)]
    pub arc: f64,
    /// Square symbol of N x N modules (default: the smallest that holds the text).
    #[arg(long, value_name = "N")]
    pub modules: Option<usize>,
    /// Printed squares or dots.
    #[arg(long, value_enum, default_value_t = DmcStyleArg::Square)]
    pub style: DmcStyleArg,
    /// Angle between the view and the surface normal, degrees.
    #[arg(long, default_value_t = 20.0)]
    pub view_angle: f64,
    /// Gaussian noise sigma, grey levels.
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Gaussian blur sigma, pixels.
    #[arg(long, default_value_t = 0.0)]
    pub blur: f64,
    /// Real symbol width (the radius is `symbol-size / arc`).
    #[arg(long, default_value_t = 10.0)]
    pub symbol_size: f64,
    /// Image width and height in pixels.
    #[arg(long, default_value_t = 480)]
    pub size: u32,
    /// Seed of the degradations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output PNG (the ground truth goes to OUT.json).
    #[arg(long)]
    pub out: PathBuf,
}

/// `imsynth dmc read`.
#[derive(Debug, Args)]
pub struct DmcReadArgs {
    /// The image (PNG).
    pub image: PathBuf,
    /// Radius of the surface (needed for cylinders and spheres).
    #[arg(long)]
    pub radius: Option<f64>,
    /// Real symbol width, same unit as the radius.
    #[arg(long)]
    pub symbol_size: f64,
    /// Surface model.
    #[arg(long, value_enum, default_value_t = DmcReadSurfaceArg::Auto)]
    pub surface: DmcReadSurfaceArg,
    /// Print everything the reader found as JSON instead of the text.
    #[arg(long)]
    pub json: bool,
    /// Write the predicted grid and the detected modules over the image to this PNG.
    #[arg(long, value_name = "OUT.png")]
    pub debug: Option<PathBuf>,
    /// Where the image steps (threshold, closing, labelling) run: the GPU kernels of
    /// `imsynth image` or the CPU reference; the geometry runs on the CPU in f64 either way.
    #[arg(long, value_enum, default_value_t = BackendArg::Gpu)]
    pub backend: BackendArg,
    /// Vulkan device: index or name substring (default: IMSYNTH_DEVICE, else the best one).
    #[arg(long)]
    pub device: Option<String>,
}

/// `imsynth dmc study`.
#[derive(Debug, Args)]
pub struct DmcStudyArgs {
    /// Surfaces of the grid.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [DmcSurfaceArg::Plane, DmcSurfaceArg::Cylinder, DmcSurfaceArg::Sphere])]
    pub surfaces: Vec<DmcSurfaceArg>,
    /// Symbol width over radius (cylinders and spheres; a plane has one case per view and
    /// noise).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, default_values_t = [0.2, 0.4, 0.6, 0.8, 1.0, 1.3, 1.6])]
    pub arcs: Vec<f64>,
    /// Camera angles from the surface normal, degrees.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, default_values_t = [20.0, 40.0])]
    pub views: Vec<f64>,
    /// Gaussian noise levels, grey levels.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, default_values_t = [0.0, 8.0])]
    pub noises: Vec<f64>,
    /// Output folder (created) for study.md, study.json and read_rate.png, written as one set.
    #[arg(long)]
    pub out: PathBuf,
    /// Where the reader's image steps run.
    #[arg(long, value_enum, default_value_t = BackendArg::Gpu)]
    pub backend: BackendArg,
    /// Vulkan device: index or name substring (default: IMSYNTH_DEVICE, else the best one).
    #[arg(long)]
    pub device: Option<String>,
}

/// `imsynth image`.
#[derive(Debug, Args)]
pub struct ImageArgs {
    /// Input image: PNG (8- or 16-bit grey, grey+alpha, RGB, RGBA) or EXR.
    pub input: PathBuf,
    /// EXR channels to read, e.g. `R,G,B`, `Z`, `normal.x,normal.y,normal.z` (default `R,G,B`).
    #[arg(long, value_delimiter = ',')]
    pub channel: Option<Vec<String>>,
    /// An operation and its `key=value` parameters, e.g. `--op gaussian sigma=2`; repeat for a
    /// chain (run in order, in one GPU submission). Ops: see docs/image.md. A word without
    /// `=` starts the next op.
    #[arg(long = "op", required = true, num_args = 1.., value_names = ["OP", "K=V"],
          action = clap::ArgAction::Append)]
    pub ops: Vec<String>,
    /// Output: PNG for an 8-bit result, EXR for f32 and label results (written whole or not
    /// at all; its folder is created).
    #[arg(long)]
    pub out: PathBuf,
    /// Where the chain runs: the GPU kernels or the CPU reference.
    #[arg(long, value_enum, default_value_t = BackendArg::Gpu)]
    pub backend: BackendArg,
    /// Vulkan device: index or name substring (default: IMSYNTH_DEVICE, else the best one).
    #[arg(long)]
    pub device: Option<String>,
    /// Also write a PNG plot of the histograms of the input and of the result (before above
    /// after), written with `--out` as one set.
    #[arg(long, value_name = "OUT.png")]
    pub histogram: Option<PathBuf>,
    /// Print a JSON report (per-op GPU timings, Otsu's threshold, the component table).
    #[arg(long)]
    pub json: bool,
}

/// `imsynth deform`.
#[derive(Debug, Args)]
pub struct DeformArgs {
    /// Input OBJ file.
    pub input: PathBuf,
    /// Deformation spec: `deform = [...]`, optional `[[functions]]` and `[animation]`, as in
    /// a scene file.
    #[arg(long)]
    pub spec: PathBuf,
    /// Output OBJ file (written whole or not at all; its folder is created).
    #[arg(long)]
    pub out: PathBuf,
    /// The frame of the spec's `[animation]` clock.
    #[arg(long, default_value_t = 0)]
    pub frame: u32,
    /// Where the deformation runs: the GPU kernel or the CPU reference (f64).
    #[arg(long, value_enum, default_value_t = BackendArg::Gpu)]
    pub backend: BackendArg,
    /// Vulkan device: index or name substring (default: IMSYNTH_DEVICE, else the best one).
    #[arg(long)]
    pub device: Option<String>,
}

/// `imsynth mesh`.
#[derive(Debug, Args)]
pub struct MeshArgs {
    /// Object kind, as in a scene file's `[[objects]] kind` (sphere, bspline_surface, terrain, ...).
    pub kind: String,
    /// The kind's parameters as `KEY=VALUE` with TOML values, e.g. `radius=2` `npv=9`
    /// `points=[[0,0,0],[1,0,0]]`; `transforms=[...]` is applied to the mesh.
    pub params: Vec<String>,
    /// Output OBJ file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Where a kernel runs (`--backend`; the library's [`Backend`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// Vulkan compute on the chosen device.
    Gpu,
    /// The CPU reference (imsynth-kernel).
    Cpu,
}

impl From<BackendArg> for Backend {
    fn from(b: BackendArg) -> Self {
        match b {
            BackendArg::Gpu => Self::Gpu,
            BackendArg::Cpu => Self::Cpu,
        }
    }
}

/// Which rendering algorithm runs (`--renderer`; the library's [`Renderer`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RendererArg {
    /// The compute z-buffer (DESIGN §3).
    Zbuffer,
    /// The Whitted ray tracer (DESIGN §4).
    Raytrace,
}

impl From<RendererArg> for Renderer {
    fn from(r: RendererArg) -> Self {
        match r {
            RendererArg::Zbuffer => Self::Zbuffer,
            RendererArg::Raytrace => Self::Raytrace,
        }
    }
}

/// A shading mode on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ShadingArg {
    /// One intensity per face.
    Flat,
    /// Intensities interpolated from the vertices.
    Gouraud,
    /// Normals interpolated, intensity per pixel.
    Phong,
}

impl From<ShadingArg> for ShadingMode {
    fn from(s: ShadingArg) -> Self {
        match s {
            ShadingArg::Flat => Self::Flat,
            ShadingArg::Gouraud => Self::Gouraud,
            ShadingArg::Phong => Self::Phong,
        }
    }
}

/// The ray tracer's options (`--renderer raytrace`, `profile raytrace`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Args)]
pub struct TraceArgs {
    /// Ray tracer: reflection/refraction bounces after the primary hit (default 4).
    #[arg(long, value_name = "N",
          value_parser = clap::value_parser!(u32).range(0..=i64::from(MAX_TRACE_DEPTH)))]
    pub max_depth: Option<u32>,
    /// Ray tracer: cast no shadow rays (every light reaches every point).
    #[arg(long)]
    pub no_shadows: bool,
}

impl TraceArgs {
    /// Whether any ray-tracer option was given.
    #[must_use]
    pub fn given(&self) -> bool {
        self.max_depth.is_some() || self.no_shadows
    }

    /// `TraceOptions::default()` with these options applied.
    #[must_use]
    pub fn options(&self) -> TraceOptions {
        let d = TraceOptions::default();
        TraceOptions {
            max_depth: self.max_depth.unwrap_or(d.max_depth),
            shadows: !self.no_shadows,
            ..d
        }
    }
}

/// `imsynth render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file (TOML); the built-in default scene when omitted.
    pub scene: Option<PathBuf>,
    /// Output EXR file (its folder is created).
    #[arg(long, default_value = "out/render.exr")]
    pub out: PathBuf,
    /// Also write an sRGB PNG preview next to the EXR (same name, .png).
    #[arg(long)]
    pub png: bool,
    /// Image width in pixels, replacing the scene's.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_IMAGE_SIDE)))]
    pub width: Option<u32>,
    /// Image height in pixels, replacing the scene's.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_IMAGE_SIDE)))]
    pub height: Option<u32>,
    /// Rendering algorithm.
    #[arg(long, value_enum, default_value_t = RendererArg::Zbuffer)]
    pub renderer: RendererArg,
    /// Where it runs.
    #[arg(long, value_enum, default_value_t = BackendArg::Gpu)]
    pub backend: BackendArg,
    /// Vulkan device: index or name substring (default: IMSYNTH_DEVICE, else the best one).
    #[arg(long)]
    pub device: Option<String>,
    /// Shading mode for every object, replacing the scene's.
    #[arg(long, value_enum)]
    pub shading: Option<ShadingArg>,
    /// Render these frames of the scene's `[animation]` clock (`N`, `A..B` with B excluded, or
    /// `A..=B`), one EXR each named `<out>_NNNN.exr`; without it, frame 0 to `--out`.
    #[arg(long, value_name = "RANGE")]
    pub frames: Option<String>,
    /// Ray-tracer options.
    #[command(flatten)]
    pub trace: TraceArgs,
    /// Stage bisection (z-buffer on the GPU): run the CPU reference up to STAGE and the GPU
    /// kernels from it on, to find the first stage where the two disagree.
    #[arg(long, value_enum, value_name = "STAGE")]
    pub gpu_from: Option<StageArg>,
    /// Line drawing (thesis 3.5): draw the sketches of every object's virtual lights in this
    /// result style (z-buffer only).
    #[arg(long, value_enum)]
    pub style: Option<StyleArg>,
    /// Line drawing: 1 chains by quantitative visibility, 2 chains depth-tested against the
    /// z-buffer, 3 single edges depth-tested (default 1).
    #[arg(long, value_name = "1|2|3", value_parser = clap::value_parser!(u8).range(1..=3))]
    pub lines_mode: Option<u8>,
    /// Line drawing, mode 1: what hidden pieces become (default dashed).
    #[arg(long, value_enum)]
    pub hidden: Option<HiddenArg>,
    /// Line drawing: also write the chains as SVG polylines (with --frames, one file per
    /// frame, `<name>_NNNN.svg`).
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
}

/// A z-buffer stage (`--gpu-from`; the kernel's `imsynth_kernel::zbuffer::Stage`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StageArg {
    /// World to clip space (the whole frame on the GPU).
    Vertex,
    /// Culling, clipping and setup.
    Clip,
    /// Coverage into the visibility buffer.
    Raster,
    /// Shading.
    Resolve,
}

impl From<StageArg> for Stage {
    fn from(s: StageArg) -> Self {
        match s {
            StageArg::Vertex => Self::Vertex,
            StageArg::Clip => Self::Clip,
            StageArg::Raster => Self::Raster,
            StageArg::Resolve => Self::Resolve,
        }
    }
}

/// A line-drawing result style (`--style`; the kernel's [`Style`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StyleArg {
    /// Every edge of every mesh, on paper.
    Wireframe,
    /// The sketches alone, on paper.
    Sketches,
    /// Flat colour with sketches.
    Flat,
    /// Two tones (lit and shadowed) with sketches.
    #[value(name = "two_tone")]
    TwoTone,
    /// Gouraud shading with sketches.
    Gouraud,
    /// Shading with specular highlights, with sketches.
    Specular,
}

impl From<StyleArg> for Style {
    fn from(s: StyleArg) -> Self {
        match s {
            StyleArg::Wireframe => Self::Wireframe,
            StyleArg::Sketches => Self::Sketches,
            StyleArg::Flat => Self::Flat,
            StyleArg::TwoTone => Self::TwoTone,
            StyleArg::Gouraud => Self::Gouraud,
            StyleArg::Specular => Self::Specular,
        }
    }
}

/// What mode 1 does with hidden pieces (`--hidden`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HiddenArg {
    /// Drawn dashed, thinner and lighter.
    Dashed,
    /// Not drawn.
    Omit,
}

/// A kernel `imsynth profile` times.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Kernel {
    /// The compute z-buffer, against the device's own rasterizer.
    Zbuffer,
    /// The ray tracer: full render, then primary and shadow rays alone.
    Raytrace,
    /// The deformation stage (a built-in twist and taper) on the scene's vertices.
    Deform,
}

impl Kernel {
    /// The name on the command line and in the JSON report.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Zbuffer => "zbuffer",
            Self::Raytrace => "raytrace",
            Self::Deform => "deform",
        }
    }
}

/// `imsynth profile`.
#[derive(Debug, Args)]
pub struct ProfileArgs {
    /// The kernel to time.
    #[arg(value_enum)]
    pub kernel: Kernel,
    /// A scene file, or a built-in benchmark scene (`small`: about 1 M small triangles at
    /// 1920x1080; `large`: 300 large triangles); both built-in scenes when omitted.
    pub scene: Option<String>,
    /// Timed runs.
    #[arg(short = 'n', long = "runs", default_value_t = 10,
          value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub runs: u32,
    /// Untimed warm-up runs before them.
    #[arg(long, default_value_t = 2,
          value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub warmup: u32,
    /// Print the report as JSON (schema: `imsynth::profile_report`) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write a Chrome trace-event JSON file (chrome://tracing, Perfetto).
    #[arg(long, value_name = "FILE.json")]
    pub trace: Option<PathBuf>,
    /// Vulkan device: index or name substring (default: IMSYNTH_DEVICE, else the best one).
    #[arg(long)]
    pub device: Option<String>,
    /// Ray-tracer options (`raytrace` only).
    #[command(flatten)]
    pub trace_options: TraceArgs,
}

/// Parses `--channels` items.
fn parse_channel(s: &str) -> Result<Channel, String> {
    Channel::parse(s.trim()).ok_or_else(|| {
        let names: Vec<&str> = Channel::ALL.iter().map(|c| c.name()).collect();
        format!("unknown channel '{s}' (channels: {})", names.join(" "))
    })
}

/// One `--tolerance` item: `CH=VALUE`, where `CH` is a float channel, `color` (R G B A),
/// `normal` (the three normal components) or `all` (every float channel).
#[derive(Clone, Debug, PartialEq)]
pub struct ToleranceArg {
    /// The channels it sets.
    pub channels: Vec<Channel>,
    /// The tolerance.
    pub value: f64,
}

/// Parses a `--tolerance` item.
fn parse_tolerance(s: &str) -> Result<ToleranceArg, String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not CH=VALUE"))?;
    let value: f64 = value
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite() && *v >= 0.0)
        .ok_or_else(|| format!("'{value}' is not a finite number >= 0"))?;
    let channels = match tolerance_channels(name) {
        Some(c) => c,
        None => {
            let c = parse_channel(name)?;
            return Err(format!("{c} is compared exactly and takes no tolerance"));
        }
    };
    Ok(ToleranceArg { channels, value })
}

/// `imsynth diff`.
#[derive(Debug, Args)]
pub struct DiffArgs {
    /// The first image (imsynth EXR).
    pub a: PathBuf,
    /// The second image, the reference (relative tolerances are relative to its values).
    pub b: PathBuf,
    /// Channels to compare, comma separated (default: all ten).
    #[arg(long, value_delimiter = ',', value_parser = parse_channel)]
    pub channels: Vec<Channel>,
    /// Tolerance of float channels, CH=VALUE (CH: R G B A Z normal.X normal.Y normal.Z, or
    /// color, normal, all); repeatable; default 1e-5 each.
    #[arg(long = "tolerance", value_name = "CH=VALUE", value_parser = parse_tolerance)]
    pub tolerances: Vec<ToleranceArg>,
    /// Write a heat map EXR (R: largest error, differs: mask) and a PNG beside it.
    #[arg(long, value_name = "OUT.exr")]
    pub heatmap: Option<PathBuf>,
    /// Print the report as JSON (schema: `imsynth::commands::diff`) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Count NaN against NaN as equal (by default it is a non-finite mismatch: a renderer
    /// never writes NaN, so both images holding one at a pixel is a difference from a clean
    /// image, not agreement).
    #[arg(long)]
    pub nan_equal: bool,
}

/// `imsynth reference`.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("mode").required(true).args(["check", "update"])))]
pub struct ReferenceArgs {
    /// The reference set: a folder with index.toml, the scenes and their EXRs.
    #[arg(long, default_value = "tests/reference")]
    pub dir: PathBuf,
    /// Re-render every scene and compare it with its reference (exit 1 on any failure).
    #[arg(long)]
    pub check: bool,
    /// Re-render every scene and rewrite its reference (GPU backend only).
    #[arg(long)]
    pub update: bool,
    /// Only these scenes (by name; repeatable).
    #[arg(long = "only", value_name = "NAME")]
    pub only: Vec<String>,
    /// Render with this backend instead of each scene's (checking only).
    #[arg(long, value_enum)]
    pub backend: Option<BackendArg>,
    /// Where a failed check writes the current image and its heat maps.
    #[arg(long, default_value = "target/reference-failures")]
    pub failures: PathBuf,
    /// Vulkan device: index or name substring (default: IMSYNTH_DEVICE, else the best one).
    #[arg(long)]
    pub device: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_size_options_reject_zero_and_oversize() {
        for bad in ["0", "16385", "-3", "x"] {
            let e = Cli::try_parse_from(["imsynth", "render", "--width", bad]).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad}");
        }
        assert!(Cli::try_parse_from(["imsynth", "render", "--height", "16384"]).is_ok());
    }
}
