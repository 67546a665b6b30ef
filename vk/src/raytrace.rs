//! The compute ray tracer on the GPU (DESIGN §4): `shaders/raytrace/render.comp` traces one
//! Whitted ray tree per pixel (primary ray, a shadow ray per light, reflection and refraction)
//! through a BVH built on the CPU by `imsynth_kernel::bvh`; `closest.comp` and `occluded.comp`
//! answer batches of closest-hit and any-hit ray queries. Each kernel's CPU twin is in
//! `imsynth_kernel::raytrace`, and results agree with it (hit triangles exactly, colours within
//! float rounding).

use crate::output::{DeviceImage, Outputs};
use crate::{
    Batch, Buffer, ComputePipeline, Context, DispatchTime, MemoryLocation, Result, SceneBuffers,
    VkError,
};
use imsynth_kernel::bvh::BvhStats;
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::raytrace::{
    prepare, Accel, Hit, Ray, TraceError, TraceOptions, TraceScene, MAX_TRACE_DEPTH,
};

/// Workgroup side of `render.comp` (8 x 8 pixels).
const PIXEL_GROUP: u32 = 8;
/// Workgroup size of the ray-query kernels.
const RAY_GROUP: u32 = 64;

/// Push constants of `closest.comp` and `occluded.comp`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct QueryPush {
    ray_count: u32,
    cull: u32,
}

/// A finished GPU ray-traced render.
#[derive(Clone, Debug)]
pub struct Traced {
    /// The image (the z-buffer's channels).
    pub framebuffer: Framebuffer,
    /// Per-dispatch GPU times.
    pub timings: Vec<DispatchTime>,
    /// Statistics of the BVH that was traced (build time included).
    pub bvh: BvhStats,
}

/// Results of a batch of ray queries and the GPU time of its dispatch.
#[derive(Clone, Debug)]
pub struct RayQuery<T> {
    /// One result per ray, in order.
    pub results: Vec<T>,
    /// GPU time of the query dispatch.
    pub timings: Vec<DispatchTime>,
}

/// The GPU ray tracer: its pipelines, built once and reused.
pub struct RayTracer<'c> {
    ctx: &'c Context,
    render: ComputePipeline<'c>,
    closest: ComputePipeline<'c>,
    occluded: ComputePipeline<'c>,
}

impl<'c> RayTracer<'c> {
    /// Builds the pipelines.
    ///
    /// # Errors
    /// A failed Vulkan call.
    pub fn new(ctx: &'c Context) -> Result<Self> {
        let push = std::mem::size_of::<QueryPush>() as u32;
        Ok(Self {
            ctx,
            render: ComputePipeline::new(ctx, "raytrace.render", spirv!("raytrace_render"), 16, 0)?,
            closest: ComputePipeline::new(
                ctx,
                "raytrace.closest",
                spirv!("raytrace_closest"),
                4,
                push,
            )?,
            occluded: ComputePipeline::new(
                ctx,
                "raytrace.occluded",
                spirv!("raytrace_occluded"),
                4,
                push,
            )?,
        })
    }

    /// Builds the BVH of `scene` on the CPU and ray traces it.
    ///
    /// # Errors
    /// An invalid scene, material or option, a device limit, a timeout or a failed Vulkan call.
    pub fn render(
        &self,
        scene: &imsynth_kernel::scene::Scene,
        options: &TraceOptions,
    ) -> Result<Traced> {
        let prepared = prepare(scene, options)?;
        self.render_prepared(&prepared)
    }

    /// Ray traces an already prepared scene.
    ///
    /// # Errors
    /// A depth over the shader's stack, a device limit, a timeout or a failed Vulkan call.
    pub fn render_prepared(&self, ts: &TraceScene) -> Result<Traced> {
        let scene = SceneBuffers::upload(self.ctx, &ts.prepared)?;
        self.render_uploaded(ts, &scene)
    }

    /// Ray traces a prepared scene whose scene arrays are already uploaded (`scene` must be
    /// the upload of `ts.prepared`).
    ///
    /// # Errors
    /// A depth over the shader's stack, a device limit, a timeout or a failed Vulkan call.
    pub fn render_uploaded(&self, ts: &TraceScene, scene: &SceneBuffers<'_>) -> Result<Traced> {
        let image = self.trace(ts, scene)?;
        Ok(Traced {
            framebuffer: image.read()?,
            timings: image.timings,
            bvh: ts.bvh.stats,
        })
    }

    /// As [`RayTracer::render`], leaving the image in its output buffers (no read-back; the
    /// viewer presents it from there).
    ///
    /// # Errors
    /// As [`RayTracer::render`].
    pub fn render_to_device(
        &self,
        scene: &imsynth_kernel::scene::Scene,
        options: &TraceOptions,
    ) -> Result<DeviceImage<'c>> {
        let prepared = prepare(scene, options)?;
        let buffers = SceneBuffers::upload(self.ctx, &prepared.prepared)?;
        self.trace(&prepared, &buffers)
    }

    fn trace(&self, ts: &TraceScene, scene: &SceneBuffers<'_>) -> Result<DeviceImage<'c>> {
        let ctx = self.ctx;
        if ts.params.max_depth > MAX_TRACE_DEPTH {
            return Err(VkError::Trace(TraceError::Depth {
                depth: ts.params.max_depth,
                limit: MAX_TRACE_DEPTH,
            }));
        }
        let f = scene.params();
        let params = Buffer::from_slice(ctx, "raytrace.params", std::slice::from_ref(&ts.params))?;
        let nodes = Buffer::from_slice(ctx, "raytrace.nodes", &ts.bvh.nodes)?;
        let tris_rt = Buffer::from_slice(ctx, "raytrace.rt_tris", &ts.triangles)?;
        let rt_materials = Buffer::from_slice(ctx, "raytrace.rt_materials", &ts.materials)?;
        let pixels = u64::from(f.width) * u64::from(f.height);
        let out = Outputs::new(ctx, "raytrace", pixels)?;

        let mut batch = Batch::new(ctx, "raytrace")?;
        let groups = [
            f.width.div_ceil(PIXEL_GROUP),
            f.height.div_ceil(PIXEL_GROUP),
            1,
        ];
        batch.dispatch(
            &self.render,
            &[
                &scene.params_buffer,
                &params,
                &nodes,
                &tris_rt,
                &scene.positions,
                &scene.normals,
                &scene.uvs,
                &scene.indices,
                &scene.tris,
                &scene.materials,
                &rt_materials,
                &scene.lights,
                &scene.texels,
                &out.color,
                &out.normal_depth,
                &out.ids,
            ],
            &[],
            groups,
            "raytrace.render",
        )?;
        let timings = batch.submit()?;
        Ok(DeviceImage {
            outputs: out,
            width: f.width,
            height: f.height,
            timings,
        })
    }

    /// Runs one ray-query kernel over `rays` and reads back `T` results.
    fn query<T: bytemuck::Pod>(
        &self,
        pipeline: &ComputePipeline<'_>,
        accel: &Accel<'_>,
        rays: &[Ray],
        cull: bool,
        label: &str,
    ) -> Result<RayQuery<T>> {
        let ctx = self.ctx;
        let ray_count = u32::try_from(rays.len()).map_err(|_| VkError::Limit {
            what: format!("{label} rays"),
            value: rays.len() as u64,
            limit: u64::from(u32::MAX),
            limit_name: "u32 ray index",
        })?;
        let nodes = Buffer::from_slice(ctx, "raytrace.nodes", accel.nodes)?;
        let tris = Buffer::from_slice(ctx, "raytrace.rt_tris", accel.triangles)?;
        let ray_buf = Buffer::from_slice(ctx, "raytrace.rays", rays)?;
        let out = Buffer::new(
            ctx,
            "raytrace.results",
            (rays.len() * std::mem::size_of::<T>()) as u64,
            MemoryLocation::GpuToCpu,
        )?;
        let push = QueryPush {
            ray_count,
            cull: u32::from(cull),
        };
        let mut batch = Batch::new(ctx, label)?;
        batch.dispatch(
            pipeline,
            &[&nodes, &tris, &ray_buf, &out],
            bytemuck::bytes_of(&push),
            [ray_count.div_ceil(RAY_GROUP), 1, 1],
            label,
        )?;
        let timings = batch.submit()?;
        Ok(RayQuery {
            results: out.read(rays.len())?,
            timings,
        })
    }

    /// Closest hits of `rays` (twin of `imsynth_kernel::raytrace::closest_hit`); back faces are
    /// skipped when `cull`. `accel.nodes` must not be empty.
    ///
    /// # Errors
    /// An empty BVH, a device limit, a timeout or a failed Vulkan call.
    pub fn closest_hits(
        &self,
        accel: &Accel<'_>,
        rays: &[Ray],
        cull: bool,
    ) -> Result<RayQuery<Hit>> {
        check_accel(accel)?;
        self.query(&self.closest, accel, rays, cull, "raytrace.closest")
    }

    /// Whether anything cuts each of `rays` (twin of `imsynth_kernel::raytrace::occluded`): 1 or 0.
    ///
    /// # Errors
    /// As [`RayTracer::closest_hits`].
    pub fn occluded(&self, accel: &Accel<'_>, rays: &[Ray]) -> Result<RayQuery<u32>> {
        check_accel(accel)?;
        self.query(&self.occluded, accel, rays, false, "raytrace.occluded")
    }
}

fn check_accel(accel: &Accel<'_>) -> Result<()> {
    if accel.nodes.is_empty() {
        return Err(VkError::BufferUse {
            name: "raytrace.nodes".into(),
            reason: "a BVH has at least its root node".into(),
        });
    }
    Ok(())
}
