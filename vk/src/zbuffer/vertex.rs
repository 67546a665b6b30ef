//! Vertex stage on the GPU: `shaders/zbuffer/vertex.comp`, twin of
//! `imsynth_kernel::zbuffer::vertex::transform_vertices`.

use crate::{Batch, Buffer, ComputePipeline, Context, MemoryLocation, Result};
use imsynth_kernel::zbuffer::vertex::Mat4Columns;

/// Workgroup size of `vertex.comp`.
pub const WORKGROUP: u32 = 64;

/// Push constants of `vertex.comp` (std430 layout: mat4 then uint, padded to 80 bytes).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VertexPush {
    /// Column-major model-view-projection matrix.
    pub model_view_projection: Mat4Columns,
    /// Number of vertices.
    pub vertex_count: u32,
    /// Padding to a 16-byte multiple.
    pub pad: [u32; 3],
}

/// The compiled vertex-stage pipeline.
pub struct VertexStage<'c> {
    pipeline: ComputePipeline<'c>,
}

impl<'c> VertexStage<'c> {
    /// Creates the pipeline.
    ///
    /// # Errors
    /// A failed Vulkan call.
    pub fn new(ctx: &'c Context) -> Result<Self> {
        let push = u32::try_from(std::mem::size_of::<VertexPush>()).unwrap_or(u32::MAX);
        Ok(Self {
            pipeline: ComputePipeline::new(
                ctx,
                "zbuffer.vertex",
                crate::shaders::ZBUFFER_VERTEX,
                2,
                push,
            )?,
        })
    }

    /// Records the stage: `clip[i] = mvp * (positions[i], 1)`.
    ///
    /// # Errors
    /// Dispatch or binding over the device limits.
    pub fn record(
        &self,
        batch: &mut Batch<'_>,
        mvp: &Mat4Columns,
        positions: &Buffer<'_>,
        clip: &Buffer<'_>,
        vertex_count: u32,
    ) -> Result<()> {
        let push = VertexPush {
            model_view_projection: *mvp,
            vertex_count,
            pad: [0; 3],
        };
        batch.dispatch(
            &self.pipeline,
            &[positions, clip],
            bytemuck::bytes_of(&push),
            [vertex_count.div_ceil(WORKGROUP), 1, 1],
            "zbuffer.vertex",
        )
    }

    /// Runs the stage alone on `positions` (packed xyz) and reads the clip-space result back.
    ///
    /// # Errors
    /// Allocation, limits, timeout or a failed Vulkan call.
    pub fn run(
        &self,
        ctx: &Context,
        mvp: &Mat4Columns,
        positions: &[f32],
    ) -> Result<Vec<[f32; 4]>> {
        let count = positions.len() / 3;
        let vertex_count = u32::try_from(count).map_err(|_| crate::VkError::Limit {
            what: "vertex count".into(),
            value: count as u64,
            limit: u64::from(u32::MAX),
            limit_name: "u32 vertex index",
        })?;
        let input = Buffer::from_slice(ctx, "zbuffer.positions", &positions[..3 * count])?;
        let output = Buffer::new(
            ctx,
            "zbuffer.clip",
            (count * 16) as u64,
            MemoryLocation::GpuToCpu,
        )?;
        let mut batch = Batch::new(ctx, "zbuffer.vertex")?;
        self.record(&mut batch, mvp, &input, &output, vertex_count)?;
        batch.submit()?;
        output.read(count)
    }
}
