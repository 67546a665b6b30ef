//! Benchmark-only reference: the device's own graphics pipeline draws the same world-space
//! triangles as the compute z-buffer (depth test LESS, D32 depth, R32_UINT triangle id + 1), so
//! `imsynth profile zbuffer` can print the ratio of the two and how many pixels agree. Not
//! used by any render path (DESIGN §1: no graphics pipeline in the product path).

use crate::buffer::Buffer;
use crate::context::Context;
use crate::error::{Result, VkError, VkResultExt};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use imsynth_kernel::gpu_scene::layout::Mat4Columns;

const VERT: &[u8] = spirv!("bench_driver_vert");
const FRAG: &[u8] = spirv!("bench_driver_frag");
const ID_FORMAT: vk::Format = vk::Format::R32_UINT;
const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// Result of [`DriverRaster::run`].
#[derive(Clone, Debug)]
pub struct DriverRun {
    /// Triangle index + 1 per pixel (0 = background), row 0 on top.
    pub prim: Vec<u32>,
    /// GPU time of each draw (render pass begin to end), nanoseconds.
    pub times_ns: Vec<f64>,
}

/// The graphics pipeline and render pass of the comparison.
pub struct DriverRaster<'c> {
    ctx: &'c Context,
    render_pass: vk::RenderPass,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    modules: [vk::ShaderModule; 2],
}

/// An image with its memory and view.
struct Target<'c> {
    ctx: &'c Context,
    image: vk::Image,
    view: vk::ImageView,
    allocation: Option<Allocation>,
}

impl<'c> Target<'c> {
    fn new(
        ctx: &'c Context,
        name: &str,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
        extent: vk::Extent2D,
    ) -> Result<Self> {
        let device = ctx.device();
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info.
        let image = unsafe { device.create_image(&info, None) }.vk("vkCreateImage")?;
        let mut this = Self {
            ctx,
            image,
            view: vk::ImageView::null(),
            allocation: None,
        };
        // SAFETY: the image was just created on this device.
        let requirements = unsafe { device.get_image_memory_requirements(image) };
        let allocation = ctx
            .allocator()
            .lock()
            .map_err(|_| VkError::BufferUse {
                name: name.into(),
                reason: "allocator lock poisoned".into(),
            })?
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|source| VkError::Allocation {
                name: name.into(),
                size: requirements.size,
                source,
            })?;
        // SAFETY: memory from the allocator for these requirements.
        unsafe { device.bind_image_memory(image, allocation.memory(), allocation.offset()) }
            .vk("vkBindImageMemory")?;
        this.allocation = Some(allocation);
        let range = vk::ImageSubresourceRange::default()
            .aspect_mask(aspect)
            .level_count(1)
            .layer_count(1);
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(range);
        // SAFETY: the image is bound to memory.
        this.view =
            unsafe { device.create_image_view(&view_info, None) }.vk("vkCreateImageView")?;
        ctx.set_name(image, name);
        ctx.set_name(this.view, name);
        Ok(this)
    }
}

impl Drop for Target<'_> {
    fn drop(&mut self) {
        if self.ctx.is_abandoned() {
            // The device may still use the image (Context::abandon): leak it.
            return;
        }
        let device = self.ctx.device();
        // SAFETY: the work using the image has completed (run waits on its fence).
        unsafe {
            device.destroy_image_view(self.view, None);
            device.destroy_image(self.image, None);
        }
        if let (Some(a), Ok(mut allocator)) = (self.allocation.take(), self.ctx.allocator().lock())
        {
            let _ = allocator.free(a);
        }
    }
}

fn shader_module(ctx: &Context, name: &str, bytes: &[u8]) -> Result<vk::ShaderModule> {
    let words =
        ash::util::read_spv(&mut std::io::Cursor::new(bytes)).map_err(|e| VkError::Shader {
            name: name.into(),
            reason: e.to_string(),
        })?;
    // SAFETY: valid device; SPIR-V words correctly aligned.
    let module = unsafe {
        ctx.device()
            .create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None)
    }
    .vk("vkCreateShaderModule")?;
    ctx.set_name(module, name);
    Ok(module)
}

impl<'c> DriverRaster<'c> {
    /// Builds the render pass and graphics pipeline.
    ///
    /// # Errors
    /// [`VkError::MissingFeature`] without `geometryShader`, or a failed Vulkan call.
    pub fn new(ctx: &'c Context) -> Result<Self> {
        if !ctx.info().geometry_shader {
            return Err(VkError::MissingFeature {
                device: ctx.info().name.clone(),
                feature: "geometryShader (gl_PrimitiveID in the benchmark's fragment shader)",
            });
        }
        let device = ctx.device();
        let mut this = Self {
            ctx,
            render_pass: vk::RenderPass::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
            modules: [vk::ShaderModule::null(); 2],
        };
        this.modules = [
            shader_module(ctx, "bench.driver.vert", VERT)?,
            shader_module(ctx, "bench.driver.frag", FRAG)?,
        ];
        let attachments = [
            vk::AttachmentDescription::default()
                .format(ID_FORMAT)
                .samples(vk::SampleCountFlags::TYPE_1)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
                .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
                .initial_layout(vk::ImageLayout::UNDEFINED)
                .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            vk::AttachmentDescription::default()
                .format(DEPTH_FORMAT)
                .samples(vk::SampleCountFlags::TYPE_1)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
                .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
                .initial_layout(vk::ImageLayout::UNDEFINED)
                .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL),
        ];
        let color_ref = [vk::AttachmentReference {
            attachment: 0,
            layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        }];
        let depth_ref = vk::AttachmentReference {
            attachment: 1,
            layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        };
        let subpass = [vk::SubpassDescription::default()
            .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
            .color_attachments(&color_ref)
            .depth_stencil_attachment(&depth_ref)];
        let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
            | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
        let attachment_access = vk::AccessFlags::COLOR_ATTACHMENT_WRITE
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE;
        let dependencies = [
            vk::SubpassDependency::default()
                .src_subpass(vk::SUBPASS_EXTERNAL)
                .dst_subpass(0)
                .src_stage_mask(attachment_stages | vk::PipelineStageFlags::TRANSFER)
                .src_access_mask(attachment_access | vk::AccessFlags::TRANSFER_READ)
                .dst_stage_mask(attachment_stages)
                .dst_access_mask(attachment_access),
            vk::SubpassDependency::default()
                .src_subpass(0)
                .dst_subpass(vk::SUBPASS_EXTERNAL)
                .src_stage_mask(attachment_stages)
                .src_access_mask(attachment_access)
                .dst_stage_mask(vk::PipelineStageFlags::TRANSFER | attachment_stages)
                .dst_access_mask(vk::AccessFlags::TRANSFER_READ | attachment_access),
        ];
        let rp_info = vk::RenderPassCreateInfo::default()
            .attachments(&attachments)
            .subpasses(&subpass)
            .dependencies(&dependencies);
        // SAFETY: valid device and create infos throughout.
        this.render_pass =
            unsafe { device.create_render_pass(&rp_info, None) }.vk("vkCreateRenderPass")?;
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::VERTEX)
            .size(64)];
        // SAFETY: as above.
        this.layout = unsafe {
            device.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&push),
                None,
            )
        }
        .vk("vkCreatePipelineLayout")?;
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(this.modules[0])
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(this.modules[1])
                .name(c"main"),
        ];
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: 12,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attributes = [vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 0,
        }];
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(true)
            .depth_compare_op(vk::CompareOp::LESS);
        let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::R)];
        let blend =
            vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(this.layout)
            .render_pass(this.render_pass)
            .subpass(0)];
        // SAFETY: as above.
        this.pipeline =
            unsafe { device.create_graphics_pipelines(vk::PipelineCache::null(), &info, None) }
                .map_err(|(_, r)| VkError::call("vkCreateGraphicsPipelines", r))?[0];
        ctx.set_name(this.pipeline, "bench.driver_raster");
        Ok(this)
    }

    /// Draws `indices` over the world-space `positions` (xyz packed) `runs` times at
    /// `width` x `height`, timing each draw, and reads back the triangle ids of the last.
    ///
    /// # Errors
    /// Limits, allocation, timeout or a failed Vulkan call.
    pub fn run(
        &self,
        positions: &[f32],
        indices: &[u32],
        view_proj: &Mat4Columns,
        width: u32,
        height: u32,
        runs: u32,
    ) -> Result<DriverRun> {
        let ctx = self.ctx;
        let device = ctx.device();
        let extent = vk::Extent2D { width, height };
        let id = Target::new(
            ctx,
            "bench.driver.id",
            ID_FORMAT,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            vk::ImageAspectFlags::COLOR,
            extent,
        )?;
        let depth = Target::new(
            ctx,
            "bench.driver.depth",
            DEPTH_FORMAT,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            vk::ImageAspectFlags::DEPTH,
            extent,
        )?;
        let vb = upload(
            ctx,
            "bench.driver.vertices",
            positions,
            vk::BufferUsageFlags::VERTEX_BUFFER,
        )?;
        let ib = upload(
            ctx,
            "bench.driver.indices",
            indices,
            vk::BufferUsageFlags::INDEX_BUFFER,
        )?;
        let pixels = u64::from(width) * u64::from(height);
        let readback = Buffer::new(
            ctx,
            "bench.driver.readback",
            pixels * 4,
            MemoryLocation::GpuToCpu,
        )?;
        let views = [id.view, depth.view];
        let fb_info = vk::FramebufferCreateInfo::default()
            .render_pass(self.render_pass)
            .attachments(&views)
            .width(width)
            .height(height)
            .layers(1);
        let mut res = Resources {
            ctx,
            framebuffer: vk::Framebuffer::null(),
            query_pool: vk::QueryPool::null(),
            fence: vk::Fence::null(),
            cmd: vk::CommandBuffer::null(),
            submitted: false,
        };
        let runs = runs.max(1);
        // SAFETY: every create info is valid and every handle is owned by `res`, destroyed after
        // the fence wait.
        unsafe {
            res.framebuffer = device
                .create_framebuffer(&fb_info, None)
                .vk("vkCreateFramebuffer")?;
            res.query_pool = device
                .create_query_pool(
                    &vk::QueryPoolCreateInfo::default()
                        .query_type(vk::QueryType::TIMESTAMP)
                        .query_count(2 * runs),
                    None,
                )
                .vk("vkCreateQueryPool")?;
            res.fence = device
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .vk("vkCreateFence")?;
            res.cmd = device
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(ctx.command_pool())
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(1),
                )
                .vk("vkAllocateCommandBuffers")?[0];
            let cmd = res.cmd;
            device
                .begin_command_buffer(
                    cmd,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .vk("vkBeginCommandBuffer")?;
            device.cmd_reset_query_pool(cmd, res.query_pool, 0, 2 * runs);
            ctx.begin_label(cmd, "bench.driver_raster");
            let clears = [
                vk::ClearValue {
                    color: vk::ClearColorValue { uint32: [0; 4] },
                },
                vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: 0,
                    },
                },
            ];
            let area = vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent,
            };
            let count = u32::try_from(indices.len()).map_err(|_| VkError::Limit {
                what: "index count".into(),
                value: indices.len() as u64,
                limit: u64::from(u32::MAX),
                limit_name: "u32 draw count",
            })?;
            for r in 0..runs {
                device.cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    res.query_pool,
                    2 * r,
                );
                let begin = vk::RenderPassBeginInfo::default()
                    .render_pass(self.render_pass)
                    .framebuffer(res.framebuffer)
                    .render_area(area)
                    .clear_values(&clears);
                device.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
                device.cmd_set_viewport(
                    cmd,
                    0,
                    &[vk::Viewport {
                        x: 0.0,
                        y: 0.0,
                        width: width as f32,
                        height: height as f32,
                        min_depth: 0.0,
                        max_depth: 1.0,
                    }],
                );
                device.cmd_set_scissor(cmd, 0, &[area]);
                device.cmd_bind_vertex_buffers(cmd, 0, &[vb.handle()], &[0]);
                device.cmd_bind_index_buffer(cmd, ib.handle(), 0, vk::IndexType::UINT32);
                device.cmd_push_constants(
                    cmd,
                    self.layout,
                    vk::ShaderStageFlags::VERTEX,
                    0,
                    bytemuck::bytes_of(view_proj),
                );
                device.cmd_draw_indexed(cmd, count, 1, 0, 0, 0);
                device.cmd_end_render_pass(cmd);
                device.cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    res.query_pool,
                    2 * r + 1,
                );
            }
            let region = vk::BufferImageCopy::default()
                .image_subresource(
                    vk::ImageSubresourceLayers::default()
                        .aspect_mask(vk::ImageAspectFlags::COLOR)
                        .layer_count(1),
                )
                .image_extent(vk::Extent3D {
                    width,
                    height,
                    depth: 1,
                });
            device.cmd_copy_image_to_buffer(
                cmd,
                id.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                readback.handle(),
                &[region],
            );
            let to_host = [vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ)];
            device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &to_host,
                &[],
                &[],
            );
            ctx.end_label(cmd);
            device.end_command_buffer(cmd).vk("vkEndCommandBuffer")?;
            let cmds = [cmd];
            device
                .queue_submit(
                    ctx.queue().0,
                    &[vk::SubmitInfo::default().command_buffers(&cmds)],
                    res.fence,
                )
                .vk("vkQueueSubmit")?;
            res.submitted = true;
            let nanos = u64::try_from(ctx.timeout().as_nanos()).unwrap_or(u64::MAX);
            match device.wait_for_fences(&[res.fence], true, nanos) {
                Ok(()) => {}
                Err(vk::Result::TIMEOUT) => {
                    return Err(VkError::Timeout {
                        what: "bench.driver_raster".into(),
                        seconds: ctx.timeout().as_secs_f64(),
                    })
                }
                Err(r) => return Err(VkError::call("vkWaitForFences", r)),
            }
            let mut ticks = vec![0_u64; 2 * runs as usize];
            device
                .get_query_pool_results(
                    res.query_pool,
                    0,
                    &mut ticks,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
                .vk("vkGetQueryPoolResults")?;
            let period = f64::from(ctx.info().timestamp_period_ns);
            let times_ns = ticks
                .chunks_exact(2)
                .map(|t| t[1].wrapping_sub(t[0]) as f64 * period)
                .collect();
            Ok(DriverRun {
                prim: readback.read(pixels as usize)?,
                times_ns,
            })
        }
    }
}

fn upload<'c, T: bytemuck::Pod>(
    ctx: &'c Context,
    name: &str,
    data: &[T],
    usage: vk::BufferUsageFlags,
) -> Result<Buffer<'c>> {
    let bytes: &[u8] = bytemuck::cast_slice(data);
    let mut b = Buffer::with_usage(
        ctx,
        name,
        bytes.len() as u64,
        MemoryLocation::CpuToGpu,
        usage,
    )?;
    b.write(bytes)?;
    Ok(b)
}

/// Per-run Vulkan objects, destroyed after the GPU is done with them.
struct Resources<'c> {
    ctx: &'c Context,
    framebuffer: vk::Framebuffer,
    query_pool: vk::QueryPool,
    fence: vk::Fence,
    cmd: vk::CommandBuffer,
    /// Whether `cmd` was submitted with `fence`.
    submitted: bool,
}

impl Drop for Resources<'_> {
    fn drop(&mut self) {
        // After a timeout or an error the GPU may still run the work: then leak (Context::settle).
        if !self.ctx.settle(self.fence, self.submitted) {
            return;
        }
        let device = self.ctx.device();
        // SAFETY: the work is finished or was never submitted; null handles are ignored.
        unsafe {
            if self.cmd != vk::CommandBuffer::null() {
                device.free_command_buffers(self.ctx.command_pool(), &[self.cmd]);
            }
            device.destroy_fence(self.fence, None);
            device.destroy_query_pool(self.query_pool, None);
            device.destroy_framebuffer(self.framebuffer, None);
        }
    }
}

impl Drop for DriverRaster<'_> {
    fn drop(&mut self) {
        if self.ctx.is_abandoned() {
            // The device may still run the pipeline (Context::abandon): leak it.
            return;
        }
        let device = self.ctx.device();
        // SAFETY: work using these objects has completed (run waits on its fence).
        unsafe {
            device.destroy_pipeline(self.pipeline, None);
            device.destroy_pipeline_layout(self.layout, None);
            device.destroy_render_pass(self.render_pass, None);
            for m in self.modules {
                device.destroy_shader_module(m, None);
            }
        }
    }
}
