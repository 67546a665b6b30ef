//! The compute z-buffer on the GPU (DESIGN §3): vertex, clip with setup, raster (small triangles
//! and 32x32 tiles) and resolve, each its own labelled, timed dispatch. Every stage mirrors a
//! module of `imsynth_kernel::zbuffer`, and the visibility buffer is bit-identical to the CPU
//! reference's.

pub mod vertex;

use crate::output::Outputs;
use crate::{Batch, Buffer, ComputePipeline, Context, DispatchTime, MemoryLocation, Result};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::gpu_scene::layout::{GpuLight, SceneParams};
use imsynth_kernel::gpu_scene::prepare::{prepare, Prepared};
use imsynth_kernel::scene::Scene;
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

/// Input buffers of one render.
struct Inputs<'c> {
    frame: Buffer<'c>,
    positions: Buffer<'c>,
    normals: Buffer<'c>,
    uvs: Buffer<'c>,
    indices: Buffer<'c>,
    tris: Buffer<'c>,
    materials: Buffer<'c>,
    lights: Buffer<'c>,
    texels: Buffer<'c>,
}

impl<'c> Inputs<'c> {
    fn upload(ctx: &'c Context, p: &Prepared, frame: &SceneParams) -> Result<Self> {
        let lights: &[GpuLight] = if p.lights.is_empty() {
            &[GpuLight {
                kind: 0,
                ..bytemuck::Zeroable::zeroed()
            }]
        } else {
            &p.lights
        };
        Ok(Self {
            frame: Buffer::from_slice(ctx, "zbuffer.frame", std::slice::from_ref(frame))?,
            positions: Buffer::from_slice(ctx, "zbuffer.positions", &p.positions)?,
            normals: Buffer::from_slice(ctx, "zbuffer.normals", &p.normals)?,
            uvs: Buffer::from_slice(ctx, "zbuffer.uvs", &p.uvs)?,
            indices: Buffer::from_slice(ctx, "zbuffer.indices", &p.indices)?,
            tris: Buffer::from_slice(ctx, "zbuffer.tris", &p.tris)?,
            materials: Buffer::from_slice(ctx, "zbuffer.materials", &p.materials)?,
            lights: Buffer::from_slice(ctx, "zbuffer.lights", lights)?,
            texels: Buffer::from_slice(ctx, "zbuffer.texels", &p.texels)?,
        })
    }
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
        let mut frame = prepared.params;
        loop {
            let rendered = self.render_prepared(&prepared, &frame)?;
            if rendered.sub_triangles <= frame.sub_capacity {
                return Ok(rendered);
            }
            // Clipping produced more sub-triangles than the buffer held: the counter says how
            // many, so one more pass with that capacity is exact.
            frame.sub_capacity = rendered.sub_triangles;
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

    fn render_prepared(&self, p: &Prepared, frame: &SceneParams) -> Result<Rendered> {
        let ctx = self.ctx;
        let pixels = u64::from(frame.width) * u64::from(frame.height);
        let verts = u64::from(frame.vertex_count);
        let cap = u64::from(frame.sub_capacity);
        // Every binding is checked before anything is allocated, so an image or mesh too large
        // for the device is refused at once with the limit it exceeds.
        for (what, bytes) in [
            ("visibility buffer (8 bytes per pixel)", pixels * 8),
            ("colour output (16 bytes per pixel)", pixels * 16),
            ("normal and depth output (16 bytes per pixel)", pixels * 16),
            ("clip-space vertices (16 bytes per vertex)", verts * 16),
            (
                "triangles to clip (4 bytes per triangle)",
                u64::from(frame.triangle_count) * 4,
            ),
            ("set-up triangles (64 bytes each)", cap * 64),
            ("vertex positions", p.positions.len() as u64 * 4),
            (
                "triangle data (32 bytes per triangle)",
                p.tris.len() as u64 * 32,
            ),
            ("texels", p.texels.len() as u64 * 16),
        ] {
            ctx.check_storage_range(what, bytes)?;
            ctx.check_allocation(what, bytes)?;
        }
        let inputs = Inputs::upload(ctx, p, frame)?;
        let scratch = if self.keep {
            MemoryLocation::GpuToCpu
        } else {
            MemoryLocation::GpuOnly
        };
        let clip = Buffer::new(ctx, "zbuffer.clip", verts * 16, scratch)?;
        let setup = Buffer::new(ctx, "zbuffer.setup", cap * 64, MemoryLocation::GpuOnly)?;
        let large = Buffer::new(ctx, "zbuffer.large", cap * 4, MemoryLocation::GpuOnly)?;
        let counters = Buffer::new(ctx, "zbuffer.counters", 16, MemoryLocation::GpuToCpu)?;
        let slow = Buffer::new(
            ctx,
            "zbuffer.slow_clip",
            u64::from(frame.triangle_count) * 4,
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
        let vis = Buffer::new(ctx, "zbuffer.vis", pixels * 8, scratch)?;
        let out = Outputs::new(ctx, "zbuffer", pixels)?;

        let mut batch = Batch::new(ctx, "zbuffer")?;
        batch.fill(&counters, 0);
        batch.fill(&vis, u32::MAX);
        self.vertex.record(
            &mut batch,
            &frame.view_proj,
            &inputs.positions,
            &clip,
            frame.vertex_count,
        )?;
        let tri_groups = frame.triangle_count.div_ceil(TRIANGLE_GROUP);
        let clip_bindings = [
            &inputs.frame,
            &clip,
            &inputs.indices,
            &counters,
            &slow,
            &setup,
            &large,
        ];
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
        let sub_groups = frame.sub_capacity.div_ceil(TRIANGLE_GROUP);
        batch.dispatch(
            &self.raster_small,
            &[&inputs.frame, &counters, &setup, &vis],
            &[],
            [sub_groups, 1, 1],
            "zbuffer.raster_small",
        )?;
        let tiles = [frame.width.div_ceil(TILE), frame.height.div_ceil(TILE), 1];
        self.indirect_args(
            &mut batch,
            &counters,
            &tile_args,
            COUNTER_LARGE,
            [tiles[0], tiles[1]],
        )?;
        batch.dispatch_indirect(
            &self.raster_tiles,
            &[&inputs.frame, &counters, &setup, &large, &vis],
            &tile_args,
            tiles,
            "zbuffer.raster_tiles",
        )?;
        let groups = [
            frame.width.div_ceil(RESOLVE_GROUP),
            frame.height.div_ceil(RESOLVE_GROUP),
            1,
        ];
        let i = &inputs;
        batch.dispatch(
            &self.resolve,
            &[
                &i.frame,
                &vis,
                &clip,
                &i.positions,
                &i.normals,
                &i.uvs,
                &i.indices,
                &i.tris,
                &i.materials,
                &i.lights,
                &i.texels,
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
        let framebuffer = out.read(frame.width, frame.height)?;
        let (visibility, clip_out) = if self.keep {
            (Some(vis.read(n)?), Some(clip.read(verts as usize)?))
        } else {
            (None, None)
        };
        Ok(Rendered {
            framebuffer,
            timings,
            sub_triangles,
            large_triangles,
            visibility,
            clip: clip_out,
        })
    }
}
