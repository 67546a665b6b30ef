//! Deformation inside the z-buffer's render batch (DESIGN §5): the deformed objects of an
//! uploaded scene are deformed and placed in the world by commands recorded into the render's
//! own command buffer, ahead of the vertex stage, so a frame of an animation costs no vertex
//! read-back and no second upload.
//!
//! [`DeformedObjects`] holds, for a [`SceneBuffers`] uploaded once for a whole frame sequence,
//! the undeformed object-space vertices of its deformed objects (uploaded once) and where each
//! lies in the scene's arrays. Per frame, [`DeformedObjects::record`] copies each object's
//! vertices into its range of the scene's position and normal buffers, deforms them there with
//! the frame's stack (`crate::deform::DeformStage::record`), places them in the world
//! (`shaders/place/vertices.comp`) and recomputes the face normals of its triangles
//! (`shaders/place/faces.comp`); [`DeformedObjects::non_finite`] then reports any vertex whose
//! deformed position is not finite. CPU twin of the placement: `imsynth_kernel::place`.

use std::ops::Range;

use ash::vk;
use imsynth_kernel::mesh::Mesh;
use imsynth_kernel::place::{PlaceObject, WORKGROUP};

use crate::batch::row_grid;
use crate::deform::{DeformInputs, DeformStage, DeformTarget};
use crate::{
    Batch, Buffer, ComputePipeline, Context, MemoryLocation, Result, SceneBuffers, VkError,
};

/// Push constants of both placement kernels (12 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PlacePush {
    /// Index of the object in the `PlaceObject` buffer (and its non-finite slot).
    pub object: u32,
    /// Invocations per dispatch row (workgroups along x times 64).
    pub row_width: u32,
    /// [`imsynth_kernel::scene::MAX_COORDINATE`] (exact in f32): a vertex placed beyond it is
    /// flagged with the non-finite ones.
    pub max_coordinate: f32,
}

/// The placement pipelines.
pub struct PlaceStage<'c> {
    ctx: &'c Context,
    vertices: ComputePipeline<'c>,
    faces: ComputePipeline<'c>,
}

impl<'c> PlaceStage<'c> {
    /// Creates the pipelines.
    ///
    /// # Errors
    /// A failed Vulkan call.
    pub fn new(ctx: &'c Context) -> Result<Self> {
        let push = std::mem::size_of::<PlacePush>() as u32;
        Ok(Self {
            ctx,
            vertices: ComputePipeline::new(
                ctx,
                "place.vertices",
                spirv!("place_vertices"),
                4,
                push,
            )?,
            faces: ComputePipeline::new(ctx, "place.faces", spirv!("place_faces"), 4, push)?,
        })
    }

    fn dispatch(
        &self,
        batch: &mut Batch<'_>,
        pipeline: &ComputePipeline<'_>,
        buffers: &[&Buffer<'_>],
        object: u32,
        invocations: u32,
    ) -> Result<()> {
        let row_limit = self.ctx.info().max_compute_work_group_count[0].max(1);
        let grid = row_grid(invocations, WORKGROUP, row_limit);
        let push = PlacePush {
            object,
            row_width: grid[0].saturating_mul(WORKGROUP),
            max_coordinate: imsynth_kernel::scene::MAX_COORDINATE as f32,
        };
        batch.dispatch(
            pipeline,
            buffers,
            bytemuck::bytes_of(&push),
            grid,
            pipeline.name(),
        )
    }
}

/// The deformed objects of one uploaded scene (see the module documentation).
pub struct DeformedObjects<'c> {
    /// Undeformed object-space positions of every deformed object, packed in order.
    base_positions: Buffer<'c>,
    /// Their normals.
    base_normals: Buffer<'c>,
    /// One `PlaceObject` per deformed object.
    records: Buffer<'c>,
    /// One `u32` per deformed object: the first vertex whose deformed position is not finite,
    /// `u32::MAX` for none (host-visible, read after the batch).
    non_finite: Buffer<'c>,
    /// The records, on the host.
    objects: Vec<PlaceObject>,
    /// The first vertex of each object in the base buffers.
    base_first: Vec<u32>,
}

impl<'c> DeformedObjects<'c> {
    /// Uploads the undeformed vertices and placement of each `(placement, mesh)`: the mesh in
    /// object space, the placement from `imsynth_kernel::place::place_object` on the scene the
    /// [`SceneBuffers`] were prepared from.
    ///
    /// The meshes are taken as they are: the caller checks them for the deformation kernel
    /// first (`imsynth_kernel::deform::stack::check_mesh`, which names the fault).
    ///
    /// # Errors
    /// A mesh whose vertex or normal count is not the placement's, a size over the device
    /// limits, or a failed allocation.
    pub fn upload(ctx: &'c Context, objects: &[(PlaceObject, &Mesh)]) -> Result<Self> {
        let (mut positions, mut normals) = (Vec::<f32>::new(), Vec::<f32>::new());
        let mut base_first = Vec::with_capacity(objects.len());
        for (place, mesh) in objects {
            let misuse = |reason: String| VkError::BufferUse {
                name: "place".into(),
                reason,
            };
            if mesh.positions.len() != place.vertex_count as usize
                || mesh.normals.len() != mesh.positions.len()
            {
                return Err(misuse(format!(
                    "a mesh of {} positions and {} normals placed as {} vertices",
                    mesh.positions.len(),
                    mesh.normals.len(),
                    place.vertex_count
                )));
            }
            let first = u32::try_from(positions.len() / 3).map_err(|_| VkError::Limit {
                what: "deformed vertices".into(),
                value: positions.len() as u64 / 3,
                limit: u64::from(u32::MAX),
                limit_name: "u32 index",
            })?;
            base_first.push(first);
            positions.extend(mesh.positions.iter().flat_map(|p| p.to_array()));
            normals.extend(mesh.normals.iter().flat_map(|n| n.to_array()));
        }
        let bytes = 4 * positions.len() as u64;
        for what in ["deformed positions", "deformed normals"] {
            ctx.check_storage_range(what, bytes)?;
            ctx.check_allocation(what, bytes)?;
        }
        let records: Vec<PlaceObject> = objects.iter().map(|(p, _)| *p).collect();
        let upload = |name: &str, data: &[f32]| -> Result<Buffer<'c>> {
            if data.is_empty() {
                Buffer::new(ctx, name, 4, MemoryLocation::GpuOnly)
            } else {
                Buffer::from_slice(ctx, name, data)
            }
        };
        Ok(Self {
            base_positions: upload("place.base_positions", &positions)?,
            base_normals: upload("place.base_normals", &normals)?,
            records: if records.is_empty() {
                Buffer::new(ctx, "place.objects", 4, MemoryLocation::GpuOnly)?
            } else {
                Buffer::from_slice(ctx, "place.objects", &records)?
            },
            non_finite: Buffer::new(
                ctx,
                "place.non_finite",
                4 * records.len().max(1) as u64,
                MemoryLocation::GpuToCpu,
            )?,
            objects: records,
            base_first,
        })
    }

    /// Records one frame into `batch`: every object's undeformed vertices copied into its
    /// range of `scene`'s positions and normals, deformed there by its records `records[i]` of
    /// `inputs` (none deforms nothing), placed in the world and its face normals recomputed.
    ///
    /// # Errors
    /// A `records` list of another length than the objects, records or vertices out of the
    /// buffers' range, a dispatch over the device limits or too many dispatches for a batch.
    pub fn record(
        &self,
        batch: &mut Batch<'_>,
        stages: (&DeformStage<'_>, &PlaceStage<'_>),
        inputs: &DeformInputs<'_>,
        records: &[Range<u32>],
        scene: &SceneBuffers<'_>,
    ) -> Result<()> {
        let (deform, place) = stages;
        if records.len() != self.objects.len() {
            return Err(VkError::BufferUse {
                name: "place".into(),
                reason: format!(
                    "{} stacks for {} deformed objects",
                    records.len(),
                    self.objects.len()
                ),
            });
        }
        if self.objects.is_empty() {
            return Ok(());
        }
        let regions: Vec<vk::BufferCopy> = self
            .objects
            .iter()
            .zip(&self.base_first)
            .map(|(o, &first)| vk::BufferCopy {
                src_offset: 12 * u64::from(first),
                dst_offset: 12 * u64::from(o.first_vertex),
                size: 12 * u64::from(o.vertex_count),
            })
            .collect();
        batch.fill(&self.non_finite, u32::MAX);
        batch.copy(&self.base_positions, &scene.positions, &regions)?;
        batch.copy(&self.base_normals, &scene.normals, &regions)?;
        for (slot, (o, records)) in self.objects.iter().zip(records).enumerate() {
            let slot = slot as u32;
            if !records.is_empty() {
                let target = DeformTarget {
                    positions: &scene.positions,
                    normals: Some(&scene.normals),
                    vertices: o.first_vertex..o.first_vertex + o.vertex_count,
                };
                deform.record(batch, inputs, records.clone(), &target)?;
            }
            place.dispatch(
                batch,
                &place.vertices,
                &[
                    &self.records,
                    &scene.positions,
                    &scene.normals,
                    &self.non_finite,
                ],
                slot,
                o.vertex_count,
            )?;
        }
        // Face normals read the placed positions of the whole object, so they follow every
        // vertex pass (each dispatch ends with a barrier).
        for (slot, o) in self.objects.iter().enumerate() {
            place.dispatch(
                batch,
                &place.faces,
                &[&self.records, &scene.positions, &scene.indices, &scene.tris],
                slot as u32,
                o.triangle_count,
            )?;
        }
        Ok(())
    }

    /// After the batch that [`DeformedObjects::record`] recorded into has finished: for each
    /// object, the first vertex (from the object's first) whose deformed position is not
    /// finite.
    ///
    /// # Errors
    /// The flags cannot be read.
    pub fn non_finite(&self) -> Result<Vec<Option<u32>>> {
        let flags: Vec<u32> = self.non_finite.read(self.objects.len())?;
        Ok(flags
            .into_iter()
            .map(|f| (f != u32::MAX).then_some(f))
            .collect())
    }
}
