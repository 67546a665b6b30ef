//! The compute z-buffer on the GPU (DESIGN §3): vertex, clip with setup, raster (small triangles
//! and 32x32 tiles) and resolve, each its own labelled, timed dispatch. Every stage mirrors a
//! module of `imsynth_kernel::zbuffer`, and the visibility buffer is bit-identical to the CPU
//! reference's.

pub mod vertex;

use crate::output::{DeviceImage, Outputs};
use crate::{
    Batch, Buffer, ComputePipeline, Context, DispatchTime, MemoryLocation, Result, SceneBuffers,
    VkError,
};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::scene::Scene;
use imsynth_kernel::zbuffer::setup::kind;
use imsynth_kernel::zbuffer::{Handoff, Stage};
use vertex::VertexStage;

/// `counters` slots (`shaders/zbuffer/zbuffer.glsl`): large triangles, triangles left to the
/// clip stage's slow pass.
const COUNTER_LARGE: u32 = 1;
const COUNTER_SLOW_CLIP: u32 = 2;

/// Workgroup size of the per-triangle stages.
const TRIANGLE_GROUP: u32 = 64;
/// Tile side of the large-triangle pass.
const TILE: u32 = 32;
/// Workgroup side of the resolve pass.
const RESOLVE_GROUP: u32 = 8;

/// A finished GPU render: the image and the GPU time of every dispatch.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// The image.
    pub framebuffer: Framebuffer,
    /// Per-dispatch GPU times, in submission order (the last attempt's, if the sub-triangle
    /// buffer had to grow).
    pub timings: Vec<DispatchTime>,
    /// Sub-triangles after clipping.
    pub sub_triangles: u32,
    /// Triangles sent to the tile pass.
    pub large_triangles: u32,
    /// The visibility buffer, when asked for with [`ZBuffer::keep_visibility`].
    pub visibility: Option<Vec<u64>>,
    /// Clip-space vertices, when asked for with [`ZBuffer::keep_visibility`].
    pub clip: Option<Vec<[f32; 4]>>,
}

/// Commands recorded into a render's batch ahead of its vertex stage, on the scene's buffers
/// ([`ZBuffer::render_after`]).
pub type Before<'a> = dyn Fn(&mut Batch<'_>, &SceneBuffers<'_>) -> Result<()> + 'a;

/// The compute z-buffer renderer: all its pipelines, built once and reused across renders.
pub struct ZBuffer<'c> {
    ctx: &'c Context,
    vertex: VertexStage<'c>,
    clip: ComputePipeline<'c>,
    clip_slow: ComputePipeline<'c>,
    dispatch_args: ComputePipeline<'c>,
    raster_small: ComputePipeline<'c>,
    raster_tiles: ComputePipeline<'c>,
    resolve: ComputePipeline<'c>,
    keep: bool,
}

impl<'c> ZBuffer<'c> {
    /// Builds every pipeline.
    ///
    /// # Errors
    /// A failed Vulkan call.
    pub fn new(ctx: &'c Context) -> Result<Self> {
        use crate::shaders as s;
        Ok(Self {
            ctx,
            vertex: VertexStage::new(ctx)?,
            clip: ComputePipeline::new(ctx, "zbuffer.clip", s::ZBUFFER_CLIP, 7, 0)?,
            clip_slow: ComputePipeline::new(ctx, "zbuffer.clip_slow", s::ZBUFFER_CLIP_SLOW, 7, 0)?,
            dispatch_args: ComputePipeline::new(
                ctx,
                "zbuffer.dispatch_args",
                s::ZBUFFER_DISPATCH_ARGS,
                2,
                16,
            )?,
            raster_small: ComputePipeline::new(
                ctx,
                "zbuffer.raster_small",
                s::ZBUFFER_RASTER_SMALL,
                4,
                0,
            )?,
            raster_tiles: ComputePipeline::new(
                ctx,
                "zbuffer.raster_tiles",
                s::ZBUFFER_RASTER_TILES,
                5,
                0,
            )?,
            resolve: ComputePipeline::new(ctx, "zbuffer.resolve", s::ZBUFFER_RESOLVE, 14, 0)?,
            keep: false,
        })
    }

    /// Also return the visibility buffer and clip-space vertices (host-visible intermediates;
    /// slower on discrete GPUs, for tests and debugging).
    #[must_use]
    pub fn keep_visibility(mut self, keep: bool) -> Self {
        self.keep = keep;
        self
    }

    /// Renders `scene`.
    ///
    /// # Errors
    /// An invalid scene, a device limit, a timeout or a failed Vulkan call.
    pub fn render(&self, scene: &Scene) -> Result<Rendered> {
        let prepared = prepare(scene)?;
        let mut buffers = SceneBuffers::upload(self.ctx, &prepared)?;
        self.render_uploaded(&mut buffers)
    }

    /// Renders an uploaded scene. When clipping produces more sub-triangles than the
    /// capacity in its constants, the capacity is raised to the count the first pass
    /// returned (so the second pass is exact) and kept for the next render.
    ///
    /// # Errors
    /// A device limit, a timeout or a failed Vulkan call.
    pub fn render_uploaded(&self, scene: &mut SceneBuffers<'_>) -> Result<Rendered> {
        self.render_stages(scene, Stage::Vertex, &Handoff::default(), None)?
            .read()
    }

    /// As [`ZBuffer::render_uploaded`], with `before` recording commands on the scene's
    /// buffers into the render's own batch ahead of the vertex stage: the deformation and
    /// placement of deformed objects (`crate::place::DeformedObjects::record`), so that a frame
    /// of an animation needs no read-back and no second upload. When the pass is repeated for
    /// a larger sub-triangle buffer, `before` is recorded again.
    ///
    /// # Errors
    /// What `before` returns, a device limit, a timeout or a failed Vulkan call.
    pub fn render_after(
        &self,
        scene: &mut SceneBuffers<'_>,
        before: &Before<'_>,
    ) -> Result<Rendered> {
        self.render_stages(scene, Stage::Vertex, &Handoff::default(), Some(before))?
            .read()
    }

    /// Renders an uploaded scene from stage `start` on, reading what the earlier stages would
    /// have written from `handoff` (the CPU reference's outputs,
    /// `imsynth_kernel::zbuffer::cpu_before`): stage bisection.
    ///
    /// # Errors
    /// `handoff` lacks what `start` needs, a device limit, a timeout or a failed Vulkan call.
    pub fn render_from(
        &self,
        scene: &mut SceneBuffers<'_>,
        start: Stage,
        handoff: &Handoff,
    ) -> Result<Rendered> {
        self.render_stages(scene, start, handoff, None)?.read()
    }

    /// As [`ZBuffer::render_from`], leaving the image in its output buffers (no read-back; the
    /// viewer presents it from there).
    ///
    /// # Errors
    /// As [`ZBuffer::render_from`].
    pub fn render_to_device(
        &self,
        scene: &mut SceneBuffers<'_>,
        start: Stage,
        handoff: &Handoff,
    ) -> Result<DeviceImage<'c>> {
        Ok(self.render_stages(scene, start, handoff, None)?.image)
    }

    fn render_stages(
        &self,
        scene: &mut SceneBuffers<'_>,
        start: Stage,
        handoff: &Handoff,
        before: Option<&Before<'_>>,
    ) -> Result<Pass<'c>> {
        let missing = |what: &str| VkError::BufferUse {
            name: "zbuffer".into(),
            reason: format!(
                "starting at the {} stage needs the CPU's {what}",
                start.name()
            ),
        };
        if start > Stage::Vertex && handoff.clip.is_none() {
            return Err(missing("clip-space vertices"));
        }
        if start == Stage::Raster {
            let setup = handoff
                .setup
                .as_ref()
                .ok_or_else(|| missing("set-up triangles"))?;
            let count = u32::try_from(setup.len()).map_err(|_| VkError::Limit {
                what: "set-up triangles".into(),
                value: setup.len() as u64,
                limit: u64::from(u32::MAX),
                limit_name: "u32 index",
            })?;
            let mut params = *scene.params();
            params.sub_capacity = params.sub_capacity.max(count);
            scene.set_params(&params)?;
        }
        if start == Stage::Resolve && handoff.vis.is_none() {
            return Err(missing("visibility buffer"));
        }
        loop {
            let rendered = self.render_pass(scene, start, handoff, before)?;
            let mut params = *scene.params();
            if rendered.sub_triangles <= params.sub_capacity {
                return Ok(rendered);
            }
            params.sub_capacity = rendered.sub_triangles;
            scene.set_params(&params)?;
        }
    }

    /// Records `dispatch_args.comp`, labelled with the name of `args`: `args` gets the
    /// workgroup counts for counter `counter` of `counters`, `ceil(count / 64)` in a row when
    /// `tiles` is zero, else `tiles` when the count is not zero.
    fn indirect_args(
        &self,
        batch: &mut Batch<'_>,
        counters: &Buffer<'_>,
        args: &Buffer<'_>,
        counter: u32,
        tiles: [u32; 2],
    ) -> Result<()> {
        let push = [counter, TRIANGLE_GROUP, tiles[0], tiles[1]];
        batch.dispatch(
            &self.dispatch_args,
            &[counters, args],
            bytemuck::cast_slice(&push),
            [1, 1, 1],
            args.name(),
        )
    }

    fn render_pass(
        &self,
        scene: &SceneBuffers<'_>,
        start: Stage,
        handoff: &Handoff,
        before: Option<&Before<'_>>,
    ) -> Result<Pass<'c>> {
        let ctx = self.ctx;
        let params = scene.params();
        let pixels = u64::from(params.width) * u64::from(params.height);
        let verts = u64::from(params.vertex_count);
        let cap = u64::from(params.sub_capacity);
        // Every binding is checked before anything is allocated, so an image or mesh too large
        // for the device is refused at once with the limit it exceeds.
        for (what, bytes) in [
            ("visibility buffer (8 bytes per pixel)", pixels * 8),
            ("colour output (16 bytes per pixel)", pixels * 16),
            ("normal and depth output (16 bytes per pixel)", pixels * 16),
            ("clip-space vertices (16 bytes per vertex)", verts * 16),
            (
                "triangles to clip (4 bytes per triangle)",
                u64::from(params.triangle_count) * 4,
            ),
            ("set-up triangles (64 bytes each)", cap * 64),
        ] {
            ctx.check_storage_range(what, bytes)?;
            ctx.check_allocation(what, bytes)?;
        }
        let scratch = if self.keep {
            MemoryLocation::GpuToCpu
        } else {
            MemoryLocation::GpuOnly
        };
        // A stage the CPU ran hands its output over in host-visible buffers.
        let clip = match &handoff.clip {
            Some(c) if start > Stage::Vertex => Buffer::from_slice(ctx, "zbuffer.clip", c)?,
            _ => Buffer::new(ctx, "zbuffer.clip", verts * 16, scratch)?,
        };
        let (setup, large, counters) = match &handoff.setup {
            Some(tris) if start == Stage::Raster => {
                let large: Vec<u32> = (0..tris.len() as u32)
                    .filter(|&i| tris[i as usize].kind == kind::LARGE)
                    .collect();
                let counts = [tris.len() as u32, large.len() as u32, 0, 0];
                (
                    Buffer::from_slice(ctx, "zbuffer.setup", tris)?,
                    Buffer::from_slice(ctx, "zbuffer.large", &large)?,
                    Buffer::from_slice(ctx, "zbuffer.counters", &counts)?,
                )
            }
            _ => (
                Buffer::new(ctx, "zbuffer.setup", cap * 64, MemoryLocation::GpuOnly)?,
                Buffer::new(ctx, "zbuffer.large", cap * 4, MemoryLocation::GpuOnly)?,
                Buffer::new(ctx, "zbuffer.counters", 16, MemoryLocation::GpuToCpu)?,
            ),
        };
        let slow = Buffer::new(
            ctx,
            "zbuffer.slow_clip",
            u64::from(params.triangle_count) * 4,
            MemoryLocation::GpuOnly,
        )?;
        let args = |name| {
            Buffer::with_usage(
                ctx,
                name,
                12,
                MemoryLocation::GpuOnly,
                ash::vk::BufferUsageFlags::INDIRECT_BUFFER,
            )
        };
        let (clip_args, tile_args) = (args("zbuffer.clip_args")?, args("zbuffer.tile_args")?);
        let vis = match &handoff.vis {
            Some(v) if start == Stage::Resolve => Buffer::from_slice(ctx, "zbuffer.vis", v)?,
            _ => Buffer::new(ctx, "zbuffer.vis", pixels * 8, scratch)?,
        };
        let out = Outputs::new(ctx, "zbuffer", pixels)?;

        let mut batch = Batch::new(ctx, "zbuffer")?;
        if start <= Stage::Clip {
            batch.fill(&counters, 0);
        }
        if start <= Stage::Raster {
            batch.fill(&vis, u32::MAX);
        }
        if let Some(before) = before.filter(|_| start <= Stage::Vertex) {
            before(&mut batch, scene)?;
        }
        if start <= Stage::Vertex {
            self.vertex.record(
                &mut batch,
                &params.view_proj,
                &scene.positions,
                &clip,
                params.vertex_count,
            )?;
        }
        let tri_groups = params.triangle_count.div_ceil(TRIANGLE_GROUP);
        let clip_bindings = [
            &scene.params_buffer,
            &clip,
            &scene.indices,
            &counters,
            &slow,
            &setup,
            &large,
        ];
        if start <= Stage::Clip {
            batch.dispatch(
                &self.clip,
                &clip_bindings,
                &[],
                [tri_groups, 1, 1],
                "zbuffer.clip",
            )?;
            self.indirect_args(&mut batch, &counters, &clip_args, COUNTER_SLOW_CLIP, [0, 0])?;
            batch.dispatch_indirect(
                &self.clip_slow,
                &clip_bindings,
                &clip_args,
                [tri_groups, 1, 1],
                "zbuffer.clip_slow",
            )?;
        }
        if start <= Stage::Raster {
            let sub_groups = params.sub_capacity.div_ceil(TRIANGLE_GROUP);
            batch.dispatch(
                &self.raster_small,
                &[&scene.params_buffer, &counters, &setup, &vis],
                &[],
                [sub_groups, 1, 1],
                "zbuffer.raster_small",
            )?;
            let tiles = [params.width.div_ceil(TILE), params.height.div_ceil(TILE), 1];
            self.indirect_args(
                &mut batch,
                &counters,
                &tile_args,
                COUNTER_LARGE,
                [tiles[0], tiles[1]],
            )?;
            batch.dispatch_indirect(
                &self.raster_tiles,
                &[&scene.params_buffer, &counters, &setup, &large, &vis],
                &tile_args,
                tiles,
                "zbuffer.raster_tiles",
            )?;
        }
        let groups = [
            params.width.div_ceil(RESOLVE_GROUP),
            params.height.div_ceil(RESOLVE_GROUP),
            1,
        ];
        batch.dispatch(
            &self.resolve,
            &[
                &scene.params_buffer,
                &vis,
                &clip,
                &scene.positions,
                &scene.normals,
                &scene.uvs,
                &scene.indices,
                &scene.tris,
                &scene.materials,
                &scene.lights,
                &scene.texels,
                &out.color,
                &out.normal_depth,
                &out.ids,
            ],
            &[],
            groups,
            "zbuffer.resolve",
        )?;
        let timings = batch.submit()?;

        let [sub_triangles, large_triangles] = {
            let c: Vec<u32> = counters.read(2)?;
            [c[0], c[1]]
        };
        let n = pixels as usize;
        let (visibility, clip_out) = if self.keep {
            (Some(vis.read(n)?), Some(clip.read(verts as usize)?))
        } else {
            (None, None)
        };
        Ok(Pass {
            image: DeviceImage {
                outputs: out,
                width: params.width,
                height: params.height,
                timings,
            },
            sub_triangles,
            large_triangles,
            visibility,
            clip: clip_out,
        })
    }
}

/// One pass of the z-buffer: the image still in its output buffers, and what
/// [`Rendered`] reports besides.
struct Pass<'c> {
    image: DeviceImage<'c>,
    sub_triangles: u32,
    large_triangles: u32,
    visibility: Option<Vec<u64>>,
    clip: Option<Vec<[f32; 4]>>,
}

impl Pass<'_> {
    /// Reads the image back.
    fn read(self) -> Result<Rendered> {
        Ok(Rendered {
            framebuffer: self.image.read()?,
            timings: self.image.timings,
            sub_triangles: self.sub_triangles,
            large_triangles: self.large_triangles,
            visibility: self.visibility,
            clip: self.clip,
        })
    }
}
