//! The GPU scene both renderers bind (DESIGN §3, §4): one upload of an
//! `imsynth_kernel::gpu_scene::prepare::Prepared`, its buffers in the order of the kernel's
//! `SceneView` (the per-image constants, positions, normals, uvs, indices, triangle records,
//! materials, lights, texels). The z-buffer and the ray tracer take a [`SceneBuffers`]; a
//! caller that renders one scene twice (both renderers, or several z-buffer passes) uploads it
//! once.

use imsynth_kernel::gpu_scene::layout::{GpuLight, SceneParams};
use imsynth_kernel::gpu_scene::prepare::Prepared;

use crate::{Buffer, Context, Result};

/// The uploaded scene. `params` is kept on the host too, so a renderer can change what is per
/// pass (the z-buffer's sub-triangle capacity) with [`SceneBuffers::set_params`].
pub struct SceneBuffers<'c> {
    params: SceneParams,
    /// `SceneParams`, one.
    pub params_buffer: Buffer<'c>,
    /// World positions, xyz packed.
    pub positions: Buffer<'c>,
    /// World normals, xyz packed.
    pub normals: Buffer<'c>,
    /// Texture coordinates, uv packed.
    pub uvs: Buffer<'c>,
    /// Three vertex indices per triangle.
    pub indices: Buffer<'c>,
    /// Per-triangle records (`TriInfo`).
    pub tris: Buffer<'c>,
    /// Materials (`GpuMaterial`).
    pub materials: Buffer<'c>,
    /// Lights (`GpuLight`; one unused light when the scene has none, so the binding exists).
    pub lights: Buffer<'c>,
    /// Texels of every texture (vec4).
    pub texels: Buffer<'c>,
}

impl<'c> SceneBuffers<'c> {
    /// Uploads `p`, checking every binding against the device's limits first.
    ///
    /// # Errors
    /// A binding over `maxStorageBufferRange` or the allocation limit (named, with the size
    /// needed), or a failed allocation.
    pub fn upload(ctx: &'c Context, p: &Prepared) -> Result<Self> {
        let bytes = |len: usize, size: usize| len as u64 * size as u64;
        for (what, size) in [
            (
                "vertex positions (12 bytes per vertex)",
                bytes(p.positions.len(), 4),
            ),
            (
                "vertex normals (12 bytes per vertex)",
                bytes(p.normals.len(), 4),
            ),
            (
                "texture coordinates (8 bytes per vertex)",
                bytes(p.uvs.len(), 4),
            ),
            (
                "triangle indices (12 bytes per triangle)",
                bytes(p.indices.len(), 4),
            ),
            (
                "triangle data (32 bytes per triangle)",
                bytes(p.tris.len(), 32),
            ),
            ("texels (16 bytes each)", bytes(p.texels.len(), 16)),
        ] {
            ctx.check_storage_range(what, size)?;
            ctx.check_allocation(what, size)?;
        }
        let lights: &[GpuLight] = if p.lights.is_empty() {
            &[GpuLight {
                kind: 0,
                ..bytemuck::Zeroable::zeroed()
            }]
        } else {
            &p.lights
        };
        Ok(Self {
            params: p.params,
            params_buffer: Buffer::from_slice(
                ctx,
                "scene.params",
                std::slice::from_ref(&p.params),
            )?,
            positions: Buffer::from_slice(ctx, "scene.positions", &p.positions)?,
            normals: Buffer::from_slice(ctx, "scene.normals", &p.normals)?,
            uvs: Buffer::from_slice(ctx, "scene.uvs", &p.uvs)?,
            indices: Buffer::from_slice(ctx, "scene.indices", &p.indices)?,
            tris: Buffer::from_slice(ctx, "scene.tris", &p.tris)?,
            materials: Buffer::from_slice(ctx, "scene.materials", &p.materials)?,
            lights: Buffer::from_slice(ctx, "scene.lights", lights)?,
            texels: Buffer::from_slice(ctx, "scene.texels", &p.texels)?,
        })
    }

    /// The per-image constants as uploaded.
    #[must_use]
    pub fn params(&self) -> &SceneParams {
        &self.params
    }

    /// Replaces the per-image constants (host and device copies).
    ///
    /// # Errors
    /// The buffer cannot be written.
    pub fn set_params(&mut self, params: &SceneParams) -> Result<()> {
        self.params_buffer.write(bytemuck::bytes_of(params))?;
        self.params = *params;
        Ok(())
    }
}
