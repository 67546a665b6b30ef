//! Render orchestration (DESIGN §1): which renderer (the compute z-buffer or the Whitted ray
//! tracer) on which backend (the Vulkan kernels or their CPU references), with GPU pipelines
//! built once and reused, and the scene of an animation frame deformed on the same backend;
//! a frame sequence ([`Sequence`]) on the GPU z-buffer records each frame's deformation into
//! the frame's render batch.

use std::borrow::Cow;
use std::cell::OnceCell;

use imsynth_kernel::deform::gpu::GpuStack;
use imsynth_kernel::deform::stack::check_mesh;
use imsynth_kernel::deform::ResolvedStack;
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::place::place_object;
use imsynth_kernel::raytrace::TraceOptions;
use imsynth_kernel::scene::Scene;
use imsynth_kernel::zbuffer::{cpu_before, Stage};
use imsynth_vk::deform::{DeformInputs, DeformStage};
use imsynth_vk::output::DeviceImage;
use imsynth_vk::place::{DeformedObjects, PlaceStage};
use imsynth_vk::raytrace::RayTracer;
use imsynth_vk::zbuffer::ZBuffer;
use imsynth_vk::{Context, DispatchTime, SceneBuffers, VkError};
use serde::{Deserialize, Serialize};

use crate::animate::{
    deform_error, frame_scene, frame_stacks, placement_error, Animation, Deformer,
};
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
    place: OnceCell<PlaceStage<'c>>,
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
            place: OnceCell::new(),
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

    /// The frames of `scene` animated by `animation`, to render one after another.
    #[must_use]
    pub fn sequence<'r, 's>(
        &'r self,
        scene: &'s Scene,
        animation: &'s Animation,
    ) -> Sequence<'r, 'c, 's> {
        Sequence {
            renderers: self,
            scene,
            animation,
            uploaded: None,
        }
    }

    /// `scene` at `frame` of `animation`, its objects deformed on `backend`: the GPU
    /// deformation kernel (its vertices read back), or the CPU reference (see
    /// [`crate::animate::frame_scene`]). [`Sequence::render`] uses it for every renderer but
    /// the GPU z-buffer; the GPU ray tracer reads the deformed positions back this way to
    /// rebuild its BVH on the CPU.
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
    /// As [`Renderers::render_timed`].
    pub fn render(
        &self,
        scene: &Scene,
        renderer: Renderer,
        backend: Backend,
        options: &TraceOptions,
    ) -> Result<Framebuffer, Error> {
        Ok(self.render_timed(scene, renderer, backend, options)?.0)
    }

    /// As [`Renderers::render`], with the GPU time of every dispatch (none on the CPU).
    ///
    /// # Errors
    /// An invalid scene or ray-tracing option (65), a Vulkan failure, or the GPU backend
    /// without a context (70).
    pub fn render_timed(
        &self,
        scene: &Scene,
        renderer: Renderer,
        backend: Backend,
        options: &TraceOptions,
    ) -> Result<(Framebuffer, Vec<DispatchTime>), Error> {
        if backend == Backend::Cpu {
            let framebuffer = match renderer {
                Renderer::Zbuffer => imsynth_kernel::zbuffer::render(scene)?,
                Renderer::Raytrace => {
                    imsynth_kernel::raytrace::render(scene, options).map_err(VkError::Trace)?
                }
            };
            return Ok((framebuffer, Vec::new()));
        }
        let image = self.render_to_device(scene, renderer, options)?;
        Ok((image.read()?, image.timings))
    }

    /// As [`Renderers::render_timed`] on the GPU, leaving the image in the renderer's output
    /// buffers (no read-back: `imsynth view` presents it from there).
    ///
    /// # Errors
    /// As [`Renderers::render_timed`].
    pub fn render_to_device(
        &self,
        scene: &Scene,
        renderer: Renderer,
        options: &TraceOptions,
    ) -> Result<DeviceImage<'c>, Error> {
        let ctx = self
            .ctx
            .ok_or_else(|| Error::Internal("the GPU backend needs a Vulkan context".into()))?;
        Ok(match renderer {
            Renderer::Zbuffer => {
                let zbuffer = get_or_build(&self.zbuffer, || ZBuffer::new(ctx))?;
                let prepared = prepare(scene)?;
                let handoff = cpu_before(&prepared, self.gpu_from);
                let mut buffers = SceneBuffers::upload(ctx, &prepared)?;
                zbuffer.render_to_device(&mut buffers, self.gpu_from, &handoff)?
            }
            Renderer::Raytrace => get_or_build(&self.raytracer, || RayTracer::new(ctx))?
                .render_to_device(scene, options)?,
        })
    }
}

/// The frames of one animated scene, rendered one after another ([`Renderers::sequence`]).
///
/// On the GPU z-buffer from its vertex stage (no `--gpu-from`), the undeformed scene is
/// prepared and uploaded once with its deformed objects' object-space vertices
/// ([`DeformedObjects`]), and each frame's deformation and placement in the world are recorded
/// into the frame's render batch ahead of the vertex stage: no vertex read-back and no second
/// upload per frame (only the frame's stack records, a few hundred bytes). Every other
/// renderer and backend, and the z-buffer with `--gpu-from`, deforms the frame's scene first
/// ([`Renderers::frame_scene`]: on the GPU with a read-back) and renders that.
pub struct Sequence<'r, 'c, 's> {
    renderers: &'r Renderers<'c>,
    scene: &'s Scene,
    animation: &'s Animation,
    uploaded: Option<InBatch<'c>>,
}

/// The GPU z-buffer's uploaded scene and deformed objects for a [`Sequence`].
struct InBatch<'c> {
    buffers: SceneBuffers<'c>,
    deformed: DeformedObjects<'c>,
    /// The scene index of each of `deformed`'s objects, in order.
    objects: Vec<usize>,
}

impl Sequence<'_, '_, '_> {
    /// Renders `frame` with `renderer` on `backend` (`options` for the ray tracer).
    ///
    /// # Errors
    /// A frame past the clock (2), a deformation that fails or a deformed position that is not
    /// finite (65, naming the object and frame), an invalid scene (65), a Vulkan failure.
    pub fn render(
        &mut self,
        frame: u32,
        renderer: Renderer,
        backend: Backend,
        options: &TraceOptions,
    ) -> Result<Framebuffer, Error> {
        let r = self.renderers;
        let in_batch = renderer == Renderer::Zbuffer
            && backend == Backend::Gpu
            && r.gpu_from == Stage::Vertex
            && self.animation.is_animated();
        let (Some(ctx), true) = (r.ctx, in_batch) else {
            let scene = r.frame_scene(self.scene, self.animation, frame, backend)?;
            return r.render(&scene, renderer, backend, options);
        };
        let scene = self.scene;
        let zbuffer = get_or_build(&r.zbuffer, || ZBuffer::new(ctx))?;
        let deform = get_or_build(&r.deform, || DeformStage::new(ctx))?;
        let place = get_or_build(&r.place, || PlaceStage::new(ctx))?;
        let stacks = frame_stacks(scene, self.animation, frame)?;
        if self.uploaded.is_none() {
            self.uploaded = Some(upload_in_batch(ctx, scene, &stacks, frame)?);
        }
        let Some(InBatch {
            buffers,
            deformed,
            objects,
        }) = self.uploaded.as_mut()
        else {
            return Err(Error::Internal(
                "the sequence's scene is not uploaded".into(),
            ));
        };
        let mut gpu = GpuStack::default();
        let mut records = Vec::with_capacity(objects.len());
        for &i in objects.iter() {
            let stack = stacks.get(i).and_then(Option::as_ref).ok_or_else(|| {
                Error::Internal(format!("object {i} has no stack at frame {frame}"))
            })?;
            records.push(
                gpu.push(stack)
                    .map_err(|e| deform_error(scene, i, frame, e))?,
            );
        }
        let inputs = DeformInputs::new(ctx, &gpu)?;
        let deformed = &*deformed;
        let rendered = zbuffer.render_after(buffers, &|batch, buffers| {
            deformed.record(batch, (deform, place), &inputs, &records, buffers)
        })?;
        for (&i, bad) in objects.iter().zip(deformed.non_finite()?) {
            if let Some(index) = bad {
                return Err(placement_error(scene, i, frame, index as usize));
            }
        }
        Ok(rendered.framebuffer)
    }
}

/// Prepares and uploads the undeformed `scene` and the object-space vertices of its objects
/// that have a stack in `stacks` (those of `frame`).
///
/// # Errors
/// A deformed mesh the kernel cannot take (65, naming the object and frame), an invalid scene
/// (65), a size over the device limits or a failed allocation.
fn upload_in_batch<'c>(
    ctx: &'c Context,
    scene: &Scene,
    stacks: &[Option<ResolvedStack>],
    frame: u32,
) -> Result<InBatch<'c>, Error> {
    let objects: Vec<usize> = stacks
        .iter()
        .enumerate()
        .filter(|(i, s)| s.is_some() && *i < scene.objects.len())
        .map(|(i, _)| i)
        .collect();
    let mut placed = Vec::with_capacity(objects.len());
    for &i in &objects {
        let mesh = &scene.objects[i].mesh;
        check_mesh(mesh).map_err(|e| deform_error(scene, i, frame, e))?;
        let placement = place_object(scene, i).ok_or_else(|| {
            Error::Internal(format!("object {i} lies past 2^32 vertices or triangles"))
        })?;
        placed.push((placement, mesh));
    }
    let prepared = prepare(scene)?;
    Ok(InBatch {
        buffers: SceneBuffers::upload(ctx, &prepared)?,
        deformed: DeformedObjects::upload(ctx, &placed)?,
        objects,
    })
}
