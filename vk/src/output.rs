//! The output buffers both renderers' last stage writes (colour, normal + view depth, object
//! and primitive ids; `shaders/zbuffer/resolve.comp`, `shaders/raytrace/render.comp`), their
//! read-back into a [`Framebuffer`], and a finished image left on the device
//! ([`DeviceImage`], what the viewer presents without a read-back).

use crate::{Buffer, Context, DispatchTime, MemoryLocation, Result};
use imsynth_kernel::framebuffer::Framebuffer;

/// `out_color` (vec4), `out_normal_depth` (vec4: normal xyz, depth w), `out_ids` (uvec2: id,
/// prim), one element per pixel, host-visible.
pub struct Outputs<'c> {
    /// Linear RGBA.
    pub color: Buffer<'c>,
    /// World normal and view depth.
    pub normal_depth: Buffer<'c>,
    /// Object id + 1 and triangle + 1.
    pub ids: Buffer<'c>,
}

impl<'c> Outputs<'c> {
    /// Allocates the three buffers for `pixels` pixels, named `<prefix>.out_*`.
    ///
    /// # Errors
    /// A size over the device limits or a failed allocation.
    pub fn new(ctx: &'c Context, prefix: &str, pixels: u64) -> Result<Self> {
        let buffer = |name: &str, bytes| {
            Buffer::new(
                ctx,
                &format!("{prefix}.{name}"),
                bytes,
                MemoryLocation::GpuToCpu,
            )
        };
        Ok(Self {
            color: buffer("out_color", pixels * 16)?,
            normal_depth: buffer("out_normal_depth", pixels * 16)?,
            ids: buffer("out_ids", pixels * 8)?,
        })
    }

    /// Reads the finished image back.
    ///
    /// # Errors
    /// A buffer smaller than the image.
    pub fn read(&self, width: u32, height: u32) -> Result<Framebuffer> {
        let n = width as usize * height as usize;
        let color: Vec<[f32; 4]> = self.color.read(n)?;
        let nd: Vec<[f32; 4]> = self.normal_depth.read(n)?;
        let ids: Vec<[u32; 2]> = self.ids.read(n)?;
        Ok(Framebuffer {
            width,
            height,
            color,
            depth: nd.iter().map(|v| v[3]).collect(),
            normal: nd.iter().map(|v| [v[0], v[1], v[2]]).collect(),
            id: ids.iter().map(|v| v[0]).collect(),
            prim: ids.iter().map(|v| v[1]).collect(),
        })
    }
}

/// A finished render left in its output buffers, with the GPU time of each of its dispatches
/// ([`crate::zbuffer::ZBuffer::render_to_device`],
/// [`crate::raytrace::RayTracer::render_to_device`]). The
/// render's batch was waited for and ends with a barrier to host reads, so [`Self::read`] and
/// later GPU commands both see the whole image.
pub struct DeviceImage<'c> {
    /// The output buffers.
    pub outputs: Outputs<'c>,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Per-dispatch GPU times of the render, in submission order.
    pub timings: Vec<DispatchTime>,
}

impl DeviceImage<'_> {
    /// Reads the image back.
    ///
    /// # Errors
    /// As [`Outputs::read`].
    pub fn read(&self) -> Result<Framebuffer> {
        self.outputs.read(self.width, self.height)
    }
}
