//! A batch of GPU commands: dispatches and copies into images (each with a debug label and a
//! pair of timestamps), fills and barriers, submitted once and waited for with a finite
//! timeout (DESIGN §6); [`Batch::submit_with`] also waits for and signals semaphores (the
//! viewer's frames, `crate::present`) and leaves the wait to the caller ([`Pending`]).

use crate::buffer::Buffer;
use crate::context::Context;
use crate::error::{Result, VkError, VkResultExt};
use crate::pipeline::ComputePipeline;
use ash::vk;

/// Upper bound on dispatches per batch (timestamp queries are two per dispatch).
pub const MAX_DISPATCHES: u32 = 256;

/// GPU time of one labelled dispatch.
#[derive(Clone, Debug, PartialEq)]
pub struct DispatchTime {
    /// Debug label of the dispatch.
    pub label: String,
    /// Start, in nanoseconds from the batch's first timestamp.
    pub start_ns: f64,
    /// Duration in nanoseconds.
    pub duration_ns: f64,
}

/// A command buffer being recorded, with its descriptor pool and timestamp queries.
pub struct Batch<'c> {
    ctx: &'c Context,
    cmd: vk::CommandBuffer,
    descriptor_pool: vk::DescriptorPool,
    query_pool: vk::QueryPool,
    fence: vk::Fence,
    labels: Vec<String>,
    name: String,
    submitted: bool,
}

fn barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) {
    let mb = [vk::MemoryBarrier::default()
        .src_access_mask(src.1)
        .dst_access_mask(dst.1)];
    // SAFETY: cmd is recording.
    unsafe {
        ctx.device().cmd_pipeline_barrier(
            cmd,
            src.0,
            dst.0,
            vk::DependencyFlags::empty(),
            &mb,
            &[],
            &[],
        )
    };
}

const COMPUTE_RW: (vk::PipelineStageFlags, vk::AccessFlags) = (
    vk::PipelineStageFlags::COMPUTE_SHADER,
    vk::AccessFlags::from_raw(
        vk::AccessFlags::SHADER_READ.as_raw() | vk::AccessFlags::SHADER_WRITE.as_raw(),
    ),
);

/// Later compute dispatches, and the indirect arguments of later dispatches.
const COMPUTE_RW_INDIRECT: (vk::PipelineStageFlags, vk::AccessFlags) = (
    vk::PipelineStageFlags::from_raw(
        vk::PipelineStageFlags::COMPUTE_SHADER.as_raw()
            | vk::PipelineStageFlags::DRAW_INDIRECT.as_raw(),
    ),
    vk::AccessFlags::from_raw(
        vk::AccessFlags::SHADER_READ.as_raw()
            | vk::AccessFlags::SHADER_WRITE.as_raw()
            | vk::AccessFlags::INDIRECT_COMMAND_READ.as_raw(),
    ),
);

/// The workgroups for `invocations` invocations of `workgroup` each: one row when it holds at
/// most `row_limit` workgroups, else a 2D grid of rows of `row_limit` (a kernel finds its index
/// as `x + y * grid[0] * workgroup`).
#[must_use]
pub fn row_grid(invocations: u32, workgroup: u32, row_limit: u32) -> [u32; 3] {
    let groups = invocations.div_ceil(workgroup.max(1));
    let max_x = row_limit.max(1);
    if groups <= max_x {
        [groups, 1, 1]
    } else {
        [max_x, groups.div_ceil(max_x), 1]
    }
}

/// The workgroup counts of a dispatch.
#[derive(Clone, Copy)]
enum Groups {
    /// Given.
    Direct([u32; 3]),
    /// Read from a buffer, at most the counts given.
    Indirect(vk::Buffer, [u32; 3]),
}

impl<'c> Batch<'c> {
    /// Starts recording a batch named `name`.
    ///
    /// # Errors
    /// A failed Vulkan call.
    pub fn new(ctx: &'c Context, name: &str) -> Result<Self> {
        let device = ctx.device();
        let mut this = Self {
            ctx,
            cmd: vk::CommandBuffer::null(),
            descriptor_pool: vk::DescriptorPool::null(),
            query_pool: vk::QueryPool::null(),
            fence: vk::Fence::null(),
            labels: Vec::new(),
            name: name.into(),
            submitted: false,
        };
        let sizes = [vk::DescriptorPoolSize::default()
            .ty(vk::DescriptorType::STORAGE_BUFFER)
            .descriptor_count(MAX_DISPATCHES * 16)];
        // SAFETY: valid device and create infos throughout.
        unsafe {
            this.descriptor_pool = device
                .create_descriptor_pool(
                    &vk::DescriptorPoolCreateInfo::default()
                        .max_sets(MAX_DISPATCHES)
                        .pool_sizes(&sizes),
                    None,
                )
                .vk("vkCreateDescriptorPool")?;
            this.query_pool = device
                .create_query_pool(
                    &vk::QueryPoolCreateInfo::default()
                        .query_type(vk::QueryType::TIMESTAMP)
                        .query_count(2 * MAX_DISPATCHES),
                    None,
                )
                .vk("vkCreateQueryPool")?;
            this.fence = device
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .vk("vkCreateFence")?;
            this.cmd = device
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(ctx.command_pool())
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(1),
                )
                .vk("vkAllocateCommandBuffers")?[0];
            device
                .begin_command_buffer(
                    this.cmd,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .vk("vkBeginCommandBuffer")?;
            device.cmd_reset_query_pool(this.cmd, this.query_pool, 0, 2 * MAX_DISPATCHES);
        }
        ctx.set_name(this.cmd, name);
        ctx.set_name(this.query_pool, name);
        ctx.begin_label(this.cmd, name);
        Ok(this)
    }

    /// Fills `buffer` with the 32-bit `value`, then makes it visible to later dispatches.
    pub fn fill(&mut self, buffer: &Buffer<'_>, value: u32) {
        // SAFETY: cmd is recording; the buffer has TRANSFER_DST usage.
        unsafe {
            self.ctx
                .device()
                .cmd_fill_buffer(self.cmd, buffer.handle(), 0, vk::WHOLE_SIZE, value)
        };
        barrier(
            self.ctx,
            self.cmd,
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            COMPUTE_RW,
        );
    }

    /// Copies `regions` of `src` into `dst`, after every earlier command of the batch has
    /// finished with them, then makes the copies visible to later dispatches.
    ///
    /// # Errors
    /// A region past the end of either buffer.
    pub fn copy(
        &mut self,
        src: &Buffer<'_>,
        dst: &Buffer<'_>,
        regions: &[vk::BufferCopy],
    ) -> Result<()> {
        if let Some(r) = regions.iter().find(|r| {
            r.src_offset
                .checked_add(r.size)
                .is_none_or(|end| end > src.size())
                || r.dst_offset
                    .checked_add(r.size)
                    .is_none_or(|end| end > dst.size())
        }) {
            return Err(VkError::BufferUse {
                name: dst.name().into(),
                reason: format!(
                    "copy of {} bytes from '{}' at {} to {} exceeds a buffer ({} and {} bytes)",
                    r.size,
                    src.name(),
                    r.src_offset,
                    r.dst_offset,
                    src.size(),
                    dst.size()
                ),
            });
        }
        let regions: Vec<vk::BufferCopy> = regions.iter().copied().filter(|r| r.size > 0).collect();
        if regions.is_empty() {
            return Ok(());
        }
        barrier(
            self.ctx,
            self.cmd,
            COMPUTE_RW,
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::from_raw(
                    vk::AccessFlags::TRANSFER_READ.as_raw()
                        | vk::AccessFlags::TRANSFER_WRITE.as_raw(),
                ),
            ),
        );
        // SAFETY: cmd is recording; both buffers have TRANSFER usage and the regions lie inside
        // them (checked above).
        unsafe {
            self.ctx
                .device()
                .cmd_copy_buffer(self.cmd, src.handle(), dst.handle(), &regions)
        };
        barrier(
            self.ctx,
            self.cmd,
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            COMPUTE_RW,
        );
        Ok(())
    }

    /// Records one dispatch of `pipeline` over `groups` workgroups with `buffers` bound to
    /// bindings 0.. in order and `push` as push constants, labelled and timed, followed by a
    /// compute-to-compute barrier.
    ///
    /// # Errors
    /// Wrong binding or push-constant count, a dispatch or binding over the device limits,
    /// too many dispatches in one batch, or a failed Vulkan call.
    pub fn dispatch(
        &mut self,
        pipeline: &ComputePipeline<'_>,
        buffers: &[&Buffer<'_>],
        push: &[u8],
        groups: [u32; 3],
        label: &str,
    ) -> Result<()> {
        self.record(pipeline, buffers, push, Groups::Direct(groups), label)
    }

    /// As [`Batch::dispatch`], with the workgroup counts read by the device from the first 12
    /// bytes of `args` (three `u32`, written by an earlier dispatch of the batch; the buffer
    /// needs `INDIRECT_BUFFER` usage). `at_most` is the largest count the arguments may hold,
    /// checked against the device limits here.
    ///
    /// # Errors
    /// As [`Batch::dispatch`]; an `args` buffer shorter than 12 bytes.
    pub fn dispatch_indirect(
        &mut self,
        pipeline: &ComputePipeline<'_>,
        buffers: &[&Buffer<'_>],
        args: &Buffer<'_>,
        at_most: [u32; 3],
        label: &str,
    ) -> Result<()> {
        if args.size() < 12 {
            return Err(VkError::BufferUse {
                name: label.into(),
                reason: format!("indirect arguments '{}' shorter than 12 bytes", args.name()),
            });
        }
        self.record(
            pipeline,
            buffers,
            &[],
            Groups::Indirect(args.handle(), at_most),
            label,
        )
    }

    fn record(
        &mut self,
        pipeline: &ComputePipeline<'_>,
        buffers: &[&Buffer<'_>],
        push: &[u8],
        groups: Groups,
        label: &str,
    ) -> Result<()> {
        let ctx = self.ctx;
        let misuse = |reason: String| VkError::BufferUse {
            name: label.into(),
            reason,
        };
        if buffers.len() != pipeline.bindings() as usize {
            return Err(misuse(format!(
                "{} buffers for {} bindings of {}",
                buffers.len(),
                pipeline.bindings(),
                pipeline.name()
            )));
        }
        if push.len() != pipeline.push_bytes() as usize {
            return Err(misuse(format!(
                "{} push-constant bytes for {}",
                push.len(),
                pipeline.push_bytes()
            )));
        }
        if self.labels.len() as u32 >= MAX_DISPATCHES {
            return Err(misuse(format!(
                "more than {MAX_DISPATCHES} dispatches in batch '{}'",
                self.name
            )));
        }
        let most = match groups {
            Groups::Direct(g) | Groups::Indirect(_, g) => g,
        };
        ctx.check_dispatch(label, most)?;
        for b in buffers {
            ctx.check_storage_range(
                &format!("binding of buffer '{}' in {label}", b.name()),
                b.size(),
            )?;
        }
        let (handle, layout, set_layout) = pipeline.handles();
        let device = ctx.device();
        let layouts = [set_layout];
        // SAFETY: the pool has room for MAX_DISPATCHES sets (checked above).
        let set = unsafe {
            device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default()
                    .descriptor_pool(self.descriptor_pool)
                    .set_layouts(&layouts),
            )
        }
        .vk("vkAllocateDescriptorSets")?[0];
        let infos: Vec<[vk::DescriptorBufferInfo; 1]> = buffers
            .iter()
            .map(|b| {
                [vk::DescriptorBufferInfo::default()
                    .buffer(b.handle())
                    .offset(0)
                    .range(vk::WHOLE_SIZE)]
            })
            .collect();
        let writes: Vec<_> = infos
            .iter()
            .enumerate()
            .map(|(i, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(i as u32)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(info)
            })
            .collect();
        // SAFETY: every handle belongs to this device and outlives the batch.
        unsafe { device.update_descriptor_sets(&writes, &[]) };
        self.timed(label, |device, cmd| {
            // SAFETY: cmd is recording; the set was written above.
            unsafe {
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, handle);
                device.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    layout,
                    0,
                    &[set],
                    &[],
                );
                if !push.is_empty() {
                    device.cmd_push_constants(cmd, layout, vk::ShaderStageFlags::COMPUTE, 0, push);
                }
                match groups {
                    Groups::Direct(g) if g.iter().all(|&n| n > 0) => {
                        device.cmd_dispatch(cmd, g[0], g[1], g[2]);
                    }
                    Groups::Direct(_) => {}
                    Groups::Indirect(args, _) => device.cmd_dispatch_indirect(cmd, args, 0),
                }
            }
        });
        barrier(ctx, self.cmd, COMPUTE_RW, COMPUTE_RW_INDIRECT);
        Ok(())
    }

    /// Records `commands` between a pair of timestamps under the debug label `label` (checked
    /// against [`MAX_DISPATCHES`] by the caller).
    fn timed(&mut self, label: &str, commands: impl FnOnce(&ash::Device, vk::CommandBuffer)) {
        let query = 2 * self.labels.len() as u32;
        let device = self.ctx.device();
        self.ctx.begin_label(self.cmd, label);
        // SAFETY: cmd is recording; the query pool has 2 * MAX_DISPATCHES queries.
        unsafe {
            device.cmd_write_timestamp(
                self.cmd,
                vk::PipelineStageFlags::TOP_OF_PIPE,
                self.query_pool,
                query,
            );
        }
        commands(device, self.cmd);
        // SAFETY: as above.
        unsafe {
            device.cmd_write_timestamp(
                self.cmd,
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                self.query_pool,
                query + 1,
            );
        }
        self.ctx.end_label(self.cmd);
        self.labels.push(label.into());
    }

    /// Copies 4-byte texels of `src` into the colour image `image` as `region` says, after
    /// every earlier dispatch of the batch has written them, labelled and timed: the image goes
    /// from `UNDEFINED` (its contents discarded) to `TRANSFER_DST_OPTIMAL`, is cleared to
    /// `clear` first when given (the parts the region leaves out), and ends in `final_layout`
    /// (`PRESENT_SRC_KHR` for a swapchain image; later use is ordered by the caller's
    /// semaphores). The image must have `TRANSFER_DST` usage and contain the region.
    ///
    /// # Errors
    /// A region reading past the end of `src`, or too many timed commands in the batch.
    pub fn copy_to_image(
        &mut self,
        src: &Buffer<'_>,
        image: vk::Image,
        region: &vk::BufferImageCopy,
        clear: Option<[f32; 4]>,
        final_layout: vk::ImageLayout,
        label: &str,
    ) -> Result<()> {
        let e = region.image_extent;
        let row = u64::from(region.buffer_row_length.max(e.width));
        let rows = u64::from(region.buffer_image_height.max(e.height));
        let end = (e.width > 0 && e.height > 0 && e.depth > 0).then(|| {
            region.buffer_offset
                + 4 * ((u64::from(e.depth) - 1) * rows * row
                    + (u64::from(e.height) - 1) * row
                    + u64::from(e.width))
        });
        if end.is_some_and(|end| end > src.size()) {
            return Err(VkError::BufferUse {
                name: src.name().into(),
                reason: format!(
                    "a {}x{} copy into an image reads past its {} bytes",
                    e.width,
                    e.height,
                    src.size()
                ),
            });
        }
        if self.labels.len() as u32 >= MAX_DISPATCHES {
            return Err(VkError::BufferUse {
                name: label.into(),
                reason: format!(
                    "more than {MAX_DISPATCHES} timed commands in batch '{}'",
                    self.name
                ),
            });
        }
        let range = vk::ImageSubresourceRange::default()
            .aspect_mask(vk::ImageAspectFlags::COLOR)
            .level_count(1)
            .layer_count(1);
        let layout = |old, new, src_access, dst_access| {
            [vk::ImageMemoryBarrier::default()
                .old_layout(old)
                .new_layout(new)
                .src_access_mask(src_access)
                .dst_access_mask(dst_access)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(image)
                .subresource_range(range)]
        };
        let transfer = vk::PipelineStageFlags::TRANSFER;
        let dst = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
        let src_texels = [vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ)];
        let region = *region;
        let src = src.handle();
        self.timed(label, |device, cmd| {
            // SAFETY: cmd is recording; the image and buffer belong to this device, the
            // region lies in the buffer (checked above) and, as the caller promises, the image.
            unsafe {
                device.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::COMPUTE_SHADER | transfer,
                    transfer,
                    vk::DependencyFlags::empty(),
                    &src_texels,
                    &[],
                    &layout(
                        vk::ImageLayout::UNDEFINED,
                        dst,
                        vk::AccessFlags::empty(),
                        vk::AccessFlags::TRANSFER_WRITE,
                    ),
                );
                if let Some(float32) = clear {
                    let colour = vk::ClearColorValue { float32 };
                    device.cmd_clear_color_image(cmd, image, dst, &colour, &[range]);
                    device.cmd_pipeline_barrier(
                        cmd,
                        transfer,
                        transfer,
                        vk::DependencyFlags::empty(),
                        &[],
                        &[],
                        &layout(
                            dst,
                            dst,
                            vk::AccessFlags::TRANSFER_WRITE,
                            vk::AccessFlags::TRANSFER_WRITE,
                        ),
                    );
                }
                device.cmd_copy_buffer_to_image(cmd, src, image, dst, &[region]);
                device.cmd_pipeline_barrier(
                    cmd,
                    transfer,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &layout(
                        dst,
                        final_layout,
                        vk::AccessFlags::TRANSFER_WRITE,
                        vk::AccessFlags::empty(),
                    ),
                );
            }
        });
        Ok(())
    }

    /// Ends recording, submits, waits (at most the context's timeout) and returns the GPU time of
    /// every dispatch in order.
    ///
    /// # Errors
    /// [`VkError::Timeout`] past the limit, [`VkError::DeviceLost`], or a failed call.
    pub fn submit(self) -> Result<Vec<DispatchTime>> {
        self.submit_with(&[], &[])?.wait()
    }

    /// Ends recording and submits, the commands waiting for each of `waits` at its stage and
    /// signalling `signals` when done; [`Pending::wait`] waits for the batch.
    ///
    /// # Errors
    /// A failed call.
    pub fn submit_with(
        mut self,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
    ) -> Result<Pending<'c>> {
        let ctx = self.ctx;
        let device = ctx.device();
        barrier(
            ctx,
            self.cmd,
            COMPUTE_RW,
            (vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ),
        );
        ctx.end_label(self.cmd);
        let (queue, _) = ctx.queue();
        let cmds = [self.cmd];
        let (semaphores, stages): (Vec<_>, Vec<_>) = waits.iter().copied().unzip();
        let submit = vk::SubmitInfo::default()
            .wait_semaphores(&semaphores)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cmds)
            .signal_semaphores(signals);
        // SAFETY: cmd is fully recorded; the fence is unsignalled.
        unsafe {
            device
                .end_command_buffer(self.cmd)
                .vk("vkEndCommandBuffer")?;
            device
                .queue_submit(queue, &[submit], self.fence)
                .vk("vkQueueSubmit")?;
        }
        self.submitted = true;
        Ok(Pending { batch: self })
    }
}

/// A submitted batch ([`Batch::submit_with`]); dropping it without [`Pending::wait`] waits for
/// it as a dropped batch does.
pub struct Pending<'c> {
    batch: Batch<'c>,
}

impl Pending<'_> {
    /// Waits for the batch (at most the context's timeout) and returns the GPU time of every
    /// timed command in order.
    ///
    /// # Errors
    /// [`VkError::Timeout`] past the limit, [`VkError::DeviceLost`], or a failed call.
    pub fn wait(self) -> Result<Vec<DispatchTime>> {
        let batch = &self.batch;
        let ctx = batch.ctx;
        let device = ctx.device();
        let timeout = ctx.timeout();
        let nanos = u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX);
        // SAFETY: the fence was submitted with the batch.
        match unsafe { device.wait_for_fences(&[batch.fence], true, nanos) } {
            Ok(()) => {}
            Err(vk::Result::TIMEOUT) => {
                return Err(VkError::Timeout {
                    what: batch.name.clone(),
                    seconds: timeout.as_secs_f64(),
                });
            }
            Err(r) => return Err(VkError::call("vkWaitForFences", r)),
        }
        let count = 2 * batch.labels.len();
        let mut ticks = vec![0_u64; count];
        if count > 0 {
            // SAFETY: every query in 0..count was written by the finished command buffer.
            unsafe {
                device.get_query_pool_results(
                    batch.query_pool,
                    0,
                    &mut ticks,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
            }
            .vk("vkGetQueryPoolResults")?;
        }
        let period = f64::from(ctx.info().timestamp_period_ns);
        let origin = ticks.first().copied().unwrap_or(0);
        Ok(batch
            .labels
            .iter()
            .enumerate()
            .map(|(i, label)| DispatchTime {
                label: label.clone(),
                start_ns: ticks[2 * i].wrapping_sub(origin) as f64 * period,
                duration_ns: ticks[2 * i + 1].wrapping_sub(ticks[2 * i]) as f64 * period,
            })
            .collect())
    }
}

impl Drop for Batch<'_> {
    fn drop(&mut self) {
        // After a timeout or an error the GPU may still run the work: then nothing it may use
        // is freed (Context::settle abandons the context; the command buffer, fence and pools
        // leak).
        if !self.ctx.settle(self.fence, self.submitted) {
            return;
        }
        let device = self.ctx.device();
        // SAFETY: the work is finished or was never submitted; the objects belong to this device.
        unsafe {
            device.free_command_buffers(self.ctx.command_pool(), &[self.cmd]);
            device.destroy_fence(self.fence, None);
            device.destroy_query_pool(self.query_pool, None);
            device.destroy_descriptor_pool(self.descriptor_pool, None);
        }
    }
}
