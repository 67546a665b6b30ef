//! Deformations on the GPU (DESIGN §5): `shaders/deform/apply.comp` deforms vertex positions
//! and normals in place with a stack of records, twin of
//! `imsynth_kernel::deform::gpu::deform_vertices`.
//!
//! [`DeformStage::record`] adds the stage to a larger [`Batch`] (e.g. before the z-buffer's
//! vertex stage, on a range of a packed position buffer); [`deform_mesh_gpu`] deforms one mesh
//! with a stack at a time and reads it back.

use std::ops::Range;

use glam::Vec3;
use imsynth_kernel::deform::gpu::{group, kind_group, GpuRecord, GpuStack, WORKGROUP};
use imsynth_kernel::deform::stack::check_mesh;
use imsynth_kernel::deform::{DeformError, ResolvedStack, Stack};
use imsynth_kernel::mesh::Mesh;

use crate::batch::row_grid;
use crate::{Batch, Buffer, ComputePipeline, Context, DispatchTime, MemoryLocation, VkError};

/// Push constants of `apply.comp` (32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DeformPush {
    /// First vertex of the range deformed.
    pub first_vertex: u32,
    /// Number of vertices.
    pub vertex_count: u32,
    /// First record of the stack.
    pub first_record: u32,
    /// Number of records.
    pub record_count: u32,
    /// Invocations per dispatch row (workgroups along x times 64).
    pub row_width: u32,
    /// 1 to deform normals, 0 for positions only.
    pub has_normals: u32,
    /// Padding.
    pub pad: [u32; 2],
}

/// Failure of a GPU deformation: the stack or mesh, or the Vulkan layer.
#[derive(Debug, thiserror::Error)]
pub enum GpuDeformError {
    /// A bad stack, a bad mesh or a stack the record format cannot hold.
    #[error(transparent)]
    Deform(#[from] DeformError),
    /// A Vulkan failure or a device limit.
    #[error(transparent)]
    Vk(#[from] VkError),
}

/// The uploaded records and data of one or more stacks.
pub struct DeformInputs<'c> {
    records: Buffer<'c>,
    data: Buffer<'c>,
    /// Bound as the normal buffer when only positions are deformed.
    placeholder: Buffer<'c>,
    /// The kind group of each record (to pick the shader variant).
    groups: Vec<u32>,
}

/// The vertices a dispatch deforms: a range of packed `xyz` position (and normal) buffers.
pub struct DeformTarget<'a, 'c> {
    /// Positions, three floats per vertex, deformed in place.
    pub positions: &'a Buffer<'c>,
    /// Normals in the same layout, deformed in place; `None` for positions only.
    pub normals: Option<&'a Buffer<'c>>,
    /// The vertex indices deformed.
    pub vertices: Range<u32>,
}

impl<'c> DeformInputs<'c> {
    /// Uploads `stack` (host-visible buffers; an empty stack gets placeholder buffers).
    ///
    /// # Errors
    /// Allocation or a size over the device limits.
    pub fn new(ctx: &'c Context, stack: &GpuStack) -> crate::Result<Self> {
        let records: &[GpuRecord] = if stack.records.is_empty() {
            &[bytemuck::Zeroable::zeroed()]
        } else {
            &stack.records
        };
        let data: &[f32] = if stack.data.is_empty() {
            &[0.0]
        } else {
            &stack.data
        };
        Ok(Self {
            records: Buffer::from_slice(ctx, "deform.records", records)?,
            data: Buffer::from_slice(ctx, "deform.data", data)?,
            placeholder: Buffer::new(ctx, "deform.no_normals", 4, MemoryLocation::GpuOnly)?,
            groups: stack.records.iter().map(|r| kind_group(r.kind)).collect(),
        })
    }
}

/// The compiled deformation pipelines: the kernel with every record kind, and one variant per
/// kind group (`imsynth_kernel::deform::gpu::group`), used when a stack's records all fall in
/// that group.
pub struct DeformStage<'c> {
    ctx: &'c Context,
    /// `(group, pipeline)` for each kind group.
    variants: Vec<(u32, ComputePipeline<'c>)>,
    /// The kernel with every kind.
    all: ComputePipeline<'c>,
    /// Most workgroups in one row of a dispatch (a 2D grid beyond).
    row_limit: u32,
}

/// A `u32` count, or the limit error.
fn count_u32(what: &str, n: usize) -> crate::Result<u32> {
    u32::try_from(n).map_err(|_| VkError::Limit {
        what: what.into(),
        value: n as u64,
        limit: u64::from(u32::MAX),
        limit_name: "u32 index",
    })
}

impl<'c> DeformStage<'c> {
    /// Creates the pipeline.
    ///
    /// # Errors
    /// A failed Vulkan call.
    pub fn new(ctx: &'c Context) -> crate::Result<Self> {
        let push = u32::try_from(std::mem::size_of::<DeformPush>()).unwrap_or(u32::MAX);
        let variant = |g: u32, name: &str, spirv: &[u8]| {
            ComputePipeline::new(ctx, name, spirv, 4, push).map(|p| (g, p))
        };
        let variants = vec![
            variant(
                group::SELECTION,
                "deform.apply_selection",
                spirv!("deform_apply_selection"),
            )?,
            variant(
                group::DRAG,
                "deform.apply_drag",
                spirv!("deform_apply_drag"),
            )?,
            variant(group::FFD, "deform.apply_ffd", spirv!("deform_apply_ffd"))?,
            variant(
                group::CYLINDRICAL,
                "deform.apply_cylindrical",
                spirv!("deform_apply_cylindrical"),
            )?,
        ];
        let row_limit = ctx.info().max_compute_work_group_count[0].max(1);
        Ok(Self {
            ctx,
            variants,
            all: variant(group::ALL, "deform.apply", spirv!("deform_apply"))?.1,
            row_limit,
        })
    }

    /// This stage with at most `workgroups` workgroups per dispatch row (at least 1, at most
    /// `maxComputeWorkGroupCount[0]`, the default); larger vertex ranges use a 2D grid.
    #[must_use]
    pub fn with_row_limit(mut self, workgroups: u32) -> Self {
        self.row_limit =
            workgroups.clamp(1, self.ctx.info().max_compute_work_group_count[0].max(1));
        self
    }

    /// The pipeline for records whose groups are `groups`: the smallest variant holding them.
    fn pipeline(&self, groups: u32) -> &ComputePipeline<'c> {
        self.variants
            .iter()
            .find(|(g, _)| groups & !g == 0)
            .map_or(&self.all, |(_, p)| p)
    }

    /// Records the stage: the vertices of `target` deformed in place by records `records` of
    /// `inputs`, one invocation per vertex (a 2D grid of workgroups when one row would exceed
    /// `maxComputeWorkGroupCount[0]`).
    ///
    /// # Errors
    /// Records or vertices out of the buffers' range, a dispatch or binding over the device
    /// limits.
    pub fn record(
        &self,
        batch: &mut Batch<'_>,
        inputs: &DeformInputs<'_>,
        records: Range<u32>,
        target: &DeformTarget<'_, '_>,
    ) -> crate::Result<()> {
        let DeformTarget {
            positions,
            normals,
            vertices,
        } = target;
        let (normals, vertices) = (*normals, vertices.clone());
        let misuse = |reason: String| VkError::BufferUse {
            name: "deform.apply".into(),
            reason,
        };
        let Some(record_groups) = inputs
            .groups
            .get(records.start as usize..records.end as usize)
        else {
            return Err(misuse(format!(
                "records {records:?} of {}",
                inputs.groups.len()
            )));
        };
        let pipeline = self.pipeline(record_groups.iter().fold(0, |g, r| g | r));
        let vertex_count = vertices.end.saturating_sub(vertices.start);
        let needed = 12 * u64::from(vertices.end);
        if vertices.start > vertices.end
            || needed > positions.size()
            || normals.is_some_and(|n| needed > n.size())
        {
            return Err(misuse(format!(
                "vertices {vertices:?} exceed the position or normal buffer"
            )));
        }
        let grid = row_grid(vertex_count, WORKGROUP, self.row_limit);
        let push = DeformPush {
            first_vertex: vertices.start,
            vertex_count,
            first_record: records.start,
            record_count: records.end - records.start,
            row_width: grid[0].saturating_mul(WORKGROUP),
            has_normals: u32::from(normals.is_some()),
            pad: [0; 2],
        };
        let normal_buffer = normals.unwrap_or(&inputs.placeholder);
        batch.dispatch(
            pipeline,
            &[&inputs.records, &inputs.data, positions, normal_buffer],
            bytemuck::bytes_of(&push),
            grid,
            pipeline.name(),
        )
    }

    /// Deforms packed `xyz` `positions` and `normals` (empty: none) with records `records` of
    /// `stack` and reads them back, with the dispatch's GPU time.
    ///
    /// # Errors
    /// Allocation, limits, timeout or a failed Vulkan call.
    pub fn run(
        &self,
        stack: &GpuStack,
        records: Range<u32>,
        positions: &[f32],
        normals: &[f32],
    ) -> crate::Result<(Vec<f32>, Vec<f32>, Vec<DispatchTime>)> {
        let ctx = self.ctx;
        let count = positions.len() / 3;
        let vertex_count = count_u32("deformed vertex count", count)?;
        let has_normals = !normals.is_empty() && normals.len() == positions.len();
        let inputs = DeformInputs::new(ctx, stack)?;
        let bytes = (12 * count) as u64;
        let mut position_buffer =
            Buffer::new(ctx, "deform.positions", bytes, MemoryLocation::GpuToCpu)?;
        position_buffer.write(bytemuck::cast_slice(&positions[..3 * count]))?;
        let normal_buffer = if has_normals {
            let mut b = Buffer::new(ctx, "deform.normals", bytes, MemoryLocation::GpuToCpu)?;
            b.write(bytemuck::cast_slice(&normals[..3 * count]))?;
            Some(b)
        } else {
            None
        };
        let mut batch = Batch::new(ctx, "deform")?;
        let target = DeformTarget {
            positions: &position_buffer,
            normals: normal_buffer.as_ref(),
            vertices: 0..vertex_count,
        };
        self.record(&mut batch, &inputs, records, &target)?;
        let timings = batch.submit()?;
        let out_positions = position_buffer.read(3 * count)?;
        let out_normals = match &normal_buffer {
            Some(b) => b.read(3 * count)?,
            None => Vec::new(),
        };
        Ok((out_positions, out_normals, timings))
    }
}

/// The GPU equivalent of `imsynth_kernel::deform::deform_mesh`: `mesh` deformed by `stack`
/// at master-clock `time` (positions, and normals `normalize(det(J) J^-T n)` when the mesh
/// has them), with the GPU time of the dispatch. The numbers are rounded to `f32` once and the
/// result matches `imsynth_kernel::deform::gpu::deform_vertices` to about `1e-6` relative.
///
/// # Errors
/// A bad stack or mesh, a stack the records cannot hold, or a Vulkan failure.
pub fn deform_mesh_gpu(
    ctx: &Context,
    mesh: &Mesh,
    stack: &Stack,
    time: f64,
) -> Result<(Mesh, Vec<DispatchTime>), GpuDeformError> {
    let resolved = stack.at(time)?;
    let (mut meshes, timings) = DeformStage::new(ctx)?.deform_meshes(&[(mesh, &resolved)])?;
    let deformed = meshes.pop().ok_or_else(|| VkError::BufferUse {
        name: "deform.apply".into(),
        reason: "no mesh came back".into(),
    })?;
    Ok((deformed, timings))
}

impl DeformStage<'_> {
    /// Deforms every `(mesh, stack)` pair in one submission (one upload of all vertices, one
    /// dispatch per mesh, one read-back) and returns the deformed meshes in order with the GPU
    /// time of each dispatch (labelled `<pipeline>[<mesh index>]` when there are several
    /// meshes). Meshes without normals get positions only.
    ///
    /// # Errors
    /// A bad mesh or a stack the records cannot hold (before anything is uploaded), a size
    /// over the device limits, or a Vulkan failure.
    pub fn deform_meshes(
        &self,
        jobs: &[(&Mesh, &ResolvedStack)],
    ) -> Result<(Vec<Mesh>, Vec<DispatchTime>), GpuDeformError> {
        let ctx = self.ctx;
        let mut gpu = GpuStack::default();
        let mut ranges = Vec::with_capacity(jobs.len());
        let (mut positions, mut normals) = (Vec::new(), Vec::new());
        for (mesh, stack) in jobs {
            check_mesh(mesh)?;
            let records = gpu.push(stack)?;
            let first = count_u32("deformed vertex count", positions.len() / 3)?;
            positions.extend(mesh.positions.iter().flat_map(|p| p.to_array()));
            if mesh.normals.len() == mesh.positions.len() {
                normals.extend(mesh.normals.iter().flat_map(|n| n.to_array()));
            } else {
                normals.resize(positions.len(), 0.0);
            }
            let end = count_u32("deformed vertex count", positions.len() / 3)?;
            ranges.push((records, first..end));
        }
        let bytes = (4 * positions.len().max(3)) as u64;
        for what in ["deformed positions", "deformed normals"] {
            ctx.check_storage_range(what, bytes)?;
            ctx.check_allocation(what, bytes)?;
        }
        let inputs = DeformInputs::new(ctx, &gpu)?;
        let mut position_buffer =
            Buffer::new(ctx, "deform.positions", bytes, MemoryLocation::GpuToCpu)?;
        let mut normal_buffer =
            Buffer::new(ctx, "deform.normals", bytes, MemoryLocation::GpuToCpu)?;
        if !positions.is_empty() {
            position_buffer.write(bytemuck::cast_slice(&positions))?;
            normal_buffer.write(bytemuck::cast_slice(&normals))?;
        }
        let mut batch = Batch::new(ctx, "deform")?;
        let mut dispatched = Vec::with_capacity(ranges.len());
        for (mesh, (records, vertices)) in ranges.iter().enumerate() {
            if vertices.is_empty() || records.is_empty() {
                continue;
            }
            let target = DeformTarget {
                positions: &position_buffer,
                normals: Some(&normal_buffer),
                vertices: vertices.clone(),
            };
            self.record(&mut batch, &inputs, records.clone(), &target)?;
            dispatched.push(mesh);
        }
        let mut timings = batch.submit()?;
        // With several meshes each dispatch is told apart by its mesh: `deform.apply_ffd[2]`.
        if jobs.len() > 1 {
            for (t, mesh) in timings.iter_mut().zip(dispatched) {
                t.label = format!("{}[{mesh}]", t.label);
            }
        }
        let out_positions: Vec<f32> = position_buffer.read(positions.len())?;
        let out_normals: Vec<f32> = normal_buffer.read(normals.len())?;
        let meshes = jobs
            .iter()
            .zip(&ranges)
            .map(|((mesh, _), (_, vertices))| {
                let span = 3 * vertices.start as usize..3 * vertices.end as usize;
                let mut deformed = (*mesh).clone();
                let unpack = |v: &[f32]| -> Vec<Vec3> {
                    v.chunks_exact(3)
                        .map(|c| Vec3::new(c[0], c[1], c[2]))
                        .collect()
                };
                deformed.positions = unpack(&out_positions[span.clone()]);
                if mesh.normals.len() == mesh.positions.len() {
                    deformed.normals = unpack(&out_normals[span]);
                }
                deformed
            })
            .collect();
        Ok((meshes, timings))
    }
}
