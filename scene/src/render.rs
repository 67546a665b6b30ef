//! Render orchestration (DESIGN §1): which renderer (the compute z-buffer or the Whitted ray
//! tracer) on which backend (the Vulkan kernels or their CPU references), with GPU pipelines
//! built once and reused, and the scene of an animation frame deformed on the same backend.

use std::borrow::Cow;
use std::cell::OnceCell;

use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::raytrace::TraceOptions;
use imsynth_kernel::scene::Scene;
use imsynth_kernel::zbuffer::{cpu_before, Stage};
use imsynth_vk::deform::DeformStage;
use imsynth_vk::raytrace::RayTracer;
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::{Context, SceneBuffers, VkError};
use serde::{Deserialize, Serialize};

use crate::animate::{frame_scene, Animation, Deformer};
use crate::error::Error;

/// Device name recorded for the CPU z-buffer.
pub const CPU_DEVICE: &str = "CPU reference (imsynth-kernel zbuffer)";
/// Device name recorded for the CPU ray tracer.
pub const CPU_TRACE_DEVICE: &str = "CPU reference (imsynth-kernel raytrace)";

/// Where a renderer runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Vulkan compute on the chosen device.
    Gpu,
    /// The CPU reference (imsynth-kernel).
    Cpu,
}

/// Which rendering algorithm runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Renderer {
    /// The compute z-buffer (DESIGN §3).
    Zbuffer,
    /// The Whitted ray tracer (DESIGN §4).
    Raytrace,
}

impl Renderer {
    /// The name on the command line and in files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Zbuffer => "zbuffer",
            Self::Raytrace => "raytrace",
        }
    }
}

impl Backend {
    /// The name on the command line and in files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Gpu => "gpu",
            Self::Cpu => "cpu",
        }
    }
}

/// The renderers of every (renderer, backend) pair; GPU pipelines are built on first use and
/// reused.
pub struct Renderers<'c> {
    ctx: Option<&'c Context>,
    zbuffer: OnceCell<ZBuffer<'c>>,
    raytracer: OnceCell<RayTracer<'c>>,
    deform: OnceCell<DeformStage<'c>>,
    gpu_from: Stage,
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
            gpu_from: Stage::Vertex,
        }
    }

    /// These renderers with the GPU z-buffer starting at `stage`: the CPU reference runs the
    /// stages before it and hands their outputs over (stage bisection, `--gpu-from`).
    #[must_use]
    pub fn with_gpu_from(mut self, stage: Stage) -> Self {
        self.gpu_from = stage;
        self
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
                let zbuffer = get_or_build(&self.zbuffer, || ZBuffer::new(ctx))?;
                if self.gpu_from == Stage::Vertex {
                    zbuffer.render(scene)?.framebuffer
                } else {
                    let prepared = prepare(scene)?;
                    let handoff = cpu_before(&prepared, self.gpu_from);
                    let mut buffers = SceneBuffers::upload(ctx, &prepared)?;
                    zbuffer
                        .render_from(&mut buffers, self.gpu_from, &handoff)?
                        .framebuffer
                }
            }
            Renderer::Raytrace => {
                get_or_build(&self.raytracer, || RayTracer::new(ctx))?
                    .render(scene, options)?
                    .framebuffer
            }
        })
    }
}
