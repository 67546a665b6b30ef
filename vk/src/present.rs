//! Presentation to a window (`imsynth view`, docs/viewer.md): the window's surface, a swapchain
//! built from the surface's queried capabilities, formats and present modes, and the frames in
//! flight (a fence, an acquire semaphore, a command buffer and a staging buffer each, and one
//! "copied" semaphore per swapchain image).
//!
//! There is no graphics pipeline. A frame's pixels ([`Picture`]: 8-bit RGBA, sRGB-encoded on
//! the host) are written into a host-visible staging buffer and copied into the acquired
//! swapchain image with `vkCmdCopyBufferToImage` on the compute queue. This first version goes
//! through the host because the renderers read their output back into a `Framebuffer`; a copy
//! straight from the renderers' output buffers would save the round trip.
//!
//! sRGB: a buffer-to-image copy converts nothing, so the encoded bytes land as they are. In an
//! `*_SRGB` image the stored values are sRGB-encoded by definition, and a `*_UNORM` image in the
//! `SRGB_NONLINEAR` colour space is shown as sRGB-encoded by the presentation engine: the same
//! bytes are right for both. Only the channel order (RGBA or BGRA) is adapted to the format.

use std::ffi::{c_char, CStr};

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use crate::error::{Result, VkError, VkResultExt};
use crate::{Buffer, Context, MemoryLocation};

/// How many frames the host may record ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// The swapchain's present mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PresentMode {
    /// Wait for vertical blank, queue every frame (always supported; the default).
    Fifo,
    /// Wait for vertical blank, replace the queued frame.
    Mailbox,
    /// No waiting (may tear).
    Immediate,
}

impl PresentMode {
    /// The name on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Fifo => "fifo",
            Self::Mailbox => "mailbox",
            Self::Immediate => "immediate",
        }
    }

    fn vk(self) -> vk::PresentModeKHR {
        match self {
            Self::Fifo => vk::PresentModeKHR::FIFO,
            Self::Mailbox => vk::PresentModeKHR::MAILBOX,
            Self::Immediate => vk::PresentModeKHR::IMMEDIATE,
        }
    }
}

/// The instance extensions a surface on `display` needs (for
/// [`crate::ContextOptions::surface_extensions`]).
///
/// # Errors
/// [`VkError::NoSurface`] for a window system Vulkan has no surface for.
pub fn surface_extensions(display: RawDisplayHandle) -> Result<Vec<&'static CStr>> {
    let names: &'static [*const c_char] = ash_window::enumerate_required_extensions(display)
        .map_err(|r| {
            VkError::NoSurface(format!(
                "Vulkan has no surface for this window system ({r:?})"
            ))
        })?;
    Ok(names
        .iter()
        // SAFETY: ash-window returns pointers to its static, NUL-terminated extension names.
        .map(|&p| unsafe { CStr::from_ptr(p) })
        .collect())
}

/// The pixels of one frame: `width * height` RGBA texels of 8-bit sRGB-encoded values, row 0
/// (the top) first.
#[derive(Clone, Copy, Debug)]
pub struct Picture<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: &'a [u8],
}

/// What [`Presenter::present`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shown {
    /// The picture was queued for presentation.
    Presented,
    /// Nothing was shown: the window has no area (minimised), or the swapchain was out of date
    /// and is rebuilt on the next call.
    Skipped,
}

struct Frame<'c> {
    cmd: vk::CommandBuffer,
    acquired: vk::Semaphore,
    in_flight: vk::Fence,
    staging: Option<Buffer<'c>>,
}

/// A window's surface and swapchain on a context made with
/// [`crate::ContextOptions::surface_extensions`]. Dropping it waits for the device and
/// destroys everything in reverse order (frames, swapchain, surface).
pub struct Presenter<'c> {
    ctx: &'c Context,
    surface_loader: ash::khr::surface::Instance,
    swapchain_loader: ash::khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    mode: vk::PresentModeKHR,
    swapchain: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    copied: Vec<vk::Semaphore>,
    format: vk::Format,
    extent: vk::Extent2D,
    window_size: [u32; 2],
    stale: bool,
    frames: Vec<Frame<'c>>,
    current: usize,
}

/// Formats the copy can fill, best first; each is 4 bytes per texel, RGBA or BGRA.
const FORMATS: [vk::Format; 4] = [
    vk::Format::B8G8R8A8_SRGB,
    vk::Format::R8G8B8A8_SRGB,
    vk::Format::B8G8R8A8_UNORM,
    vk::Format::R8G8B8A8_UNORM,
];

impl<'c> Presenter<'c> {
    /// A surface on the window and a swapchain of `size` pixels presenting with `mode`, or FIFO
    /// where the surface does not support `mode` (see [`Presenter::present_mode`]).
    ///
    /// # Safety
    /// `display` and `window` must stay valid until the presenter is dropped.
    ///
    /// # Errors
    /// [`VkError::NoSurface`] when the context was made without the surface extensions or the
    /// compute queue cannot present to the surface, [`VkError::MissingFeature`] when the surface
    /// offers no usable format or usage, or a failed call.
    pub unsafe fn new(
        ctx: &'c Context,
        display: RawDisplayHandle,
        window: RawWindowHandle,
        size: [u32; 2],
        mode: PresentMode,
    ) -> Result<Self> {
        if !ctx.presentation() {
            return Err(VkError::NoSurface(
                "the Vulkan context was made without the surface extensions".into(),
            ));
        }
        let surface_loader = ash::khr::surface::Instance::new(ctx.entry(), ctx.instance());
        let swapchain_loader = ash::khr::swapchain::Device::new(ctx.instance(), ctx.device());
        // SAFETY: the caller keeps the handles valid; the instance has the surface extensions.
        let surface = unsafe {
            ash_window::create_surface(ctx.entry(), ctx.instance(), display, window, None)
        }
        .vk("vkCreateSurfaceKHR")?;
        let mut presenter = Self {
            ctx,
            surface_loader,
            swapchain_loader,
            surface,
            mode: vk::PresentModeKHR::FIFO,
            swapchain: vk::SwapchainKHR::null(),
            images: Vec::new(),
            copied: Vec::new(),
            format: vk::Format::UNDEFINED,
            extent: vk::Extent2D::default(),
            window_size: size,
            stale: true,
            frames: Vec::new(),
            current: 0,
        };
        // From here on `presenter`'s Drop destroys whatever was made if a step fails.
        let (pd, (_, family)) = (ctx.physical_device(), ctx.queue());
        // SAFETY: valid physical device, family and surface.
        let supported = unsafe {
            presenter
                .surface_loader
                .get_physical_device_surface_support(pd, family, surface)
        }
        .vk("vkGetPhysicalDeviceSurfaceSupportKHR")?;
        if !supported {
            return Err(VkError::NoSurface(format!(
                "the compute queue of '{}' cannot present to this window",
                ctx.info().name
            )));
        }
        // SAFETY: as above.
        let modes = unsafe {
            presenter
                .surface_loader
                .get_physical_device_surface_present_modes(pd, surface)
        }
        .vk("vkGetPhysicalDeviceSurfacePresentModesKHR")?;
        if modes.contains(&mode.vk()) {
            presenter.mode = mode.vk();
        }
        for i in 0..FRAMES_IN_FLIGHT {
            let frame = presenter.make_frame(i)?;
            presenter.frames.push(frame);
        }
        presenter.rebuild()?;
        Ok(presenter)
    }

    fn make_frame(&self, i: usize) -> Result<Frame<'c>> {
        let device = self.ctx.device();
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.ctx.command_pool())
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: valid device and pool; each object is destroyed in Drop (a frame made in
        // part is destroyed here).
        unsafe {
            let cmd = device
                .allocate_command_buffers(&alloc)
                .vk("vkAllocateCommandBuffers")?[0];
            let acquired = match device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            {
                Ok(s) => s,
                Err(r) => {
                    device.free_command_buffers(self.ctx.command_pool(), &[cmd]);
                    return Err(VkError::call("vkCreateSemaphore", r));
                }
            };
            let fence_info = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
            let in_flight = match device.create_fence(&fence_info, None) {
                Ok(f) => f,
                Err(r) => {
                    device.destroy_semaphore(acquired, None);
                    device.free_command_buffers(self.ctx.command_pool(), &[cmd]);
                    return Err(VkError::call("vkCreateFence", r));
                }
            };
            self.ctx.set_name(cmd, &format!("present.frame{i}.cmd"));
            self.ctx
                .set_name(in_flight, &format!("present.frame{i}.fence"));
            Ok(Frame {
                cmd,
                acquired,
                in_flight,
                staging: None,
            })
        }
    }

    /// The present mode in use (FIFO where the one asked for is not supported).
    #[must_use]
    pub fn present_mode(&self) -> PresentMode {
        match self.mode {
            vk::PresentModeKHR::MAILBOX => PresentMode::Mailbox,
            vk::PresentModeKHR::IMMEDIATE => PresentMode::Immediate,
            _ => PresentMode::Fifo,
        }
    }

    /// The swapchain's format (`UNDEFINED` before the first non-empty swapchain).
    #[must_use]
    pub fn format(&self) -> vk::Format {
        self.format
    }

    /// The swapchain's size in pixels (zero while the window has no area).
    #[must_use]
    pub fn extent(&self) -> [u32; 2] {
        [self.extent.width, self.extent.height]
    }

    /// Records the window's new size; the swapchain is rebuilt before the next frame.
    pub fn resize(&mut self, size: [u32; 2]) {
        if size != self.window_size {
            self.window_size = size;
            self.stale = true;
        }
    }

    /// Waits for every frame in flight.
    fn wait_idle(&self) -> Result<()> {
        // SAFETY: valid device; nothing is recorded concurrently.
        unsafe { self.ctx.device().device_wait_idle() }.vk("vkDeviceWaitIdle")
    }

    /// Builds the swapchain for the current window size from the surface's capabilities and
    /// formats, replacing the old one; leaves none while the window has no area.
    fn rebuild(&mut self) -> Result<()> {
        self.wait_idle()?;
        let pd = self.ctx.physical_device();
        // SAFETY: valid physical device and surface.
        let caps = unsafe {
            self.surface_loader
                .get_physical_device_surface_capabilities(pd, self.surface)
        }
        .vk("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?;
        let extent = if caps.current_extent.width == u32::MAX {
            vk::Extent2D {
                width: self.window_size[0]
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: self.window_size[1]
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        } else {
            caps.current_extent
        };
        let old = std::mem::replace(&mut self.swapchain, vk::SwapchainKHR::null());
        let empty = extent.width == 0 || extent.height == 0 || self.window_size.contains(&0);
        if empty {
            self.destroy_swapchain(old);
            self.extent = vk::Extent2D::default();
            return Ok(());
        }
        let need = vk::ImageUsageFlags::TRANSFER_DST;
        if !caps.supported_usage_flags.contains(need) {
            self.destroy_swapchain(old);
            return Err(VkError::MissingFeature {
                device: self.ctx.info().name.clone(),
                feature: "swapchain images usable as transfer destinations",
            });
        }
        // SAFETY: as above.
        let formats = unsafe {
            self.surface_loader
                .get_physical_device_surface_formats(pd, self.surface)
        }
        .vk("vkGetPhysicalDeviceSurfaceFormatsKHR")?;
        let Some(format) = FORMATS.iter().find_map(|&f| {
            formats
                .iter()
                .find(|s| s.format == f && s.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR)
        }) else {
            self.destroy_swapchain(old);
            return Err(VkError::MissingFeature {
                device: self.ctx.info().name.clone(),
                feature: "an 8-bit RGBA or BGRA swapchain format in the sRGB colour space",
            });
        };
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|&a| caps.supported_composite_alpha.contains(a))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(need)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(self.mode)
            .clipped(true)
            .old_swapchain(old);
        // SAFETY: valid create info; the old swapchain is retired by this call and destroyed
        // right after (the device is idle).
        let made = unsafe { self.swapchain_loader.create_swapchain(&info, None) };
        self.destroy_swapchain(old);
        self.swapchain = made.vk("vkCreateSwapchainKHR")?;
        // SAFETY: the swapchain was just made.
        self.images = unsafe { self.swapchain_loader.get_swapchain_images(self.swapchain) }
            .vk("vkGetSwapchainImagesKHR")?;
        for _ in 0..self.images.len() {
            // SAFETY: valid device; destroyed with the swapchain.
            let s = unsafe {
                self.ctx
                    .device()
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .vk("vkCreateSemaphore")?;
            self.copied.push(s);
        }
        self.format = format.format;
        self.extent = extent;
        self.stale = false;
        Ok(())
    }

    /// Destroys `old` (if any) and the per-image semaphores; the device must be idle.
    fn destroy_swapchain(&mut self, old: vk::SwapchainKHR) {
        // SAFETY: the device is idle, so nothing uses the semaphores or the swapchain.
        unsafe {
            for s in self.copied.drain(..) {
                self.ctx.device().destroy_semaphore(s, None);
            }
            if old != vk::SwapchainKHR::null() {
                self.swapchain_loader.destroy_swapchain(old, None);
            }
        }
        self.images.clear();
    }

    /// Shows `picture`, centred in the window (cropped when larger, on black when smaller),
    /// after rebuilding the swapchain if the window changed; skips a window with no area.
    ///
    /// # Errors
    /// A picture whose bytes do not match its size ([`VkError::BufferUse`]), a fence wait past
    /// the context's timeout, device lost, or a failed call.
    pub fn present(&mut self, picture: &Picture<'_>) -> Result<Shown> {
        let texels = picture.width as usize * picture.height as usize;
        if picture.rgba.len() != texels * 4 || texels == 0 {
            return Err(VkError::BufferUse {
                name: "present.staging".into(),
                reason: format!(
                    "a {}x{} picture needs {} bytes, got {}",
                    picture.width,
                    picture.height,
                    texels * 4,
                    picture.rgba.len()
                ),
            });
        }
        if self.stale {
            self.rebuild()?;
        }
        if self.swapchain == vk::SwapchainKHR::null() {
            return Ok(Shown::Skipped);
        }
        let ctx = self.ctx;
        let device = ctx.device();
        let timeout = ctx.timeout();
        let nanos = u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX);
        let frame = &self.frames[self.current];
        // SAFETY: the fence belongs to this device.
        match unsafe { device.wait_for_fences(&[frame.in_flight], true, nanos) } {
            Ok(()) => {}
            Err(vk::Result::TIMEOUT) => {
                return Err(VkError::Timeout {
                    what: "a presented frame".into(),
                    seconds: timeout.as_secs_f64(),
                })
            }
            Err(r) => return Err(VkError::call("vkWaitForFences", r)),
        }
        // SAFETY: valid swapchain and unsignalled semaphore (its last wait has completed, the
        // frame's fence says so).
        let acquired = unsafe {
            self.swapchain_loader.acquire_next_image(
                self.swapchain,
                nanos,
                frame.acquired,
                vk::Fence::null(),
            )
        };
        let index = match acquired {
            Ok((index, suboptimal)) => {
                self.stale |= suboptimal;
                index
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.stale = true;
                return Ok(Shown::Skipped);
            }
            Err(vk::Result::TIMEOUT | vk::Result::NOT_READY) => {
                return Err(VkError::Timeout {
                    what: "acquiring a swapchain image".into(),
                    seconds: timeout.as_secs_f64(),
                })
            }
            Err(r) => return Err(VkError::call("vkAcquireNextImageKHR", r)),
        };
        let bytes = self.staging_bytes(picture);
        let frame = &mut self.frames[self.current];
        let size = bytes.len() as u64;
        if frame.staging.as_ref().is_none_or(|b| b.size() < size) {
            let name = format!("present.frame{}.staging", self.current);
            frame.staging = Some(Buffer::new(ctx, &name, size, MemoryLocation::CpuToGpu)?);
        }
        let staging = frame.staging.as_mut().ok_or_else(|| VkError::BufferUse {
            name: "present.staging".into(),
            reason: "no staging buffer".into(),
        })?;
        staging.write(&bytes)?;
        let (cmd, staging) = (frame.cmd, staging.handle());
        let image = self.images[index as usize];
        self.record(cmd, staging, image, picture)?;
        let frame = &self.frames[self.current];
        let waits = [frame.acquired];
        let stages = [vk::PipelineStageFlags::TRANSFER];
        let signals = [self.copied[index as usize]];
        let cmds = [cmd];
        let submit = vk::SubmitInfo::default()
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cmds)
            .signal_semaphores(&signals);
        let (queue, _) = ctx.queue();
        // SAFETY: the fence is signalled (waited above) and reset just before its submit; the
        // command buffer is fully recorded.
        unsafe {
            device
                .reset_fences(&[frame.in_flight])
                .vk("vkResetFences")?;
            device
                .queue_submit(queue, &[submit], frame.in_flight)
                .vk("vkQueueSubmit")?;
        }
        self.current = (self.current + 1) % FRAMES_IN_FLIGHT;
        let swapchains = [self.swapchain];
        let indices = [index];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&signals)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the image was acquired and its copy submitted, signalling `signals`.
        match unsafe { self.swapchain_loader.queue_present(queue, &present) } {
            Ok(suboptimal) => self.stale |= suboptimal,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.stale = true,
            Err(r) => return Err(VkError::call("vkQueuePresentKHR", r)),
        }
        Ok(Shown::Presented)
    }

    /// `picture`'s bytes in the swapchain format's channel order.
    fn staging_bytes(&self, picture: &Picture<'_>) -> Vec<u8> {
        let bgra = matches!(
            self.format,
            vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM
        );
        if !bgra {
            return picture.rgba.to_vec();
        }
        picture
            .rgba
            .chunks_exact(4)
            .flat_map(|p| [p[2], p[1], p[0], p[3]])
            .collect()
    }

    /// Records the clear (when the picture does not cover the image), the copy and the layout
    /// transitions of one frame.
    fn record(
        &self,
        cmd: vk::CommandBuffer,
        staging: vk::Buffer,
        image: vk::Image,
        picture: &Picture<'_>,
    ) -> Result<()> {
        let device = self.ctx.device();
        let range = vk::ImageSubresourceRange::default()
            .aspect_mask(vk::ImageAspectFlags::COLOR)
            .level_count(1)
            .layer_count(1);
        let barrier = |old, new, src_access, dst_access| {
            vk::ImageMemoryBarrier::default()
                .old_layout(old)
                .new_layout(new)
                .src_access_mask(src_access)
                .dst_access_mask(dst_access)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(image)
                .subresource_range(range)
        };
        let (ew, eh) = (self.extent.width, self.extent.height);
        let (pw, ph) = (picture.width, picture.height);
        // Centred: where the picture starts in the image, and which part of it is copied.
        let (dx, sx, w) = centre(pw, ew);
        let (dy, sy, h) = centre(ph, eh);
        let region = vk::BufferImageCopy::default()
            .buffer_offset((u64::from(sy) * u64::from(pw) + u64::from(sx)) * 4)
            .buffer_row_length(pw)
            .buffer_image_height(ph)
            .image_subresource(
                vk::ImageSubresourceLayers::default()
                    .aspect_mask(vk::ImageAspectFlags::COLOR)
                    .layer_count(1),
            )
            .image_offset(vk::Offset3D {
                x: dx as i32,
                y: dy as i32,
                z: 0,
            })
            .image_extent(vk::Extent3D {
                width: w,
                height: h,
                depth: 1,
            });
        let transfer = vk::PipelineStageFlags::TRANSFER;
        // SAFETY: the frame's fence was waited, so its command buffer is free to re-record;
        // every handle belongs to this device.
        unsafe {
            device
                .reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .vk("vkResetCommandBuffer")?;
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            device
                .begin_command_buffer(cmd, &begin)
                .vk("vkBeginCommandBuffer")?;
            self.ctx.begin_label(cmd, "present.copy");
            device.cmd_pipeline_barrier(
                cmd,
                transfer,
                transfer,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[barrier(
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    vk::AccessFlags::empty(),
                    vk::AccessFlags::TRANSFER_WRITE,
                )],
            );
            if w < ew || h < eh {
                let black = vk::ClearColorValue {
                    float32: [0.0, 0.0, 0.0, 1.0],
                };
                device.cmd_clear_color_image(
                    cmd,
                    image,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &black,
                    &[range],
                );
                device.cmd_pipeline_barrier(
                    cmd,
                    transfer,
                    transfer,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[barrier(
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        vk::AccessFlags::TRANSFER_WRITE,
                        vk::AccessFlags::TRANSFER_WRITE,
                    )],
                );
            }
            device.cmd_copy_buffer_to_image(
                cmd,
                staging,
                image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            );
            device.cmd_pipeline_barrier(
                cmd,
                transfer,
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[barrier(
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    vk::ImageLayout::PRESENT_SRC_KHR,
                    vk::AccessFlags::TRANSFER_WRITE,
                    vk::AccessFlags::empty(),
                )],
            );
            self.ctx.end_label(cmd);
            device.end_command_buffer(cmd).vk("vkEndCommandBuffer")?;
        }
        Ok(())
    }
}

/// Centring `picture` texels in `target` along one axis: the target offset, the picture offset
/// and the length copied (the picture is cropped symmetrically when larger).
fn centre(picture: u32, target: u32) -> (u32, u32, u32) {
    if picture <= target {
        ((target - picture) / 2, 0, picture)
    } else {
        (0, (picture - target) / 2, target)
    }
}

impl Drop for Presenter<'_> {
    fn drop(&mut self) {
        let device = self.ctx.device();
        // SAFETY: after the device is idle nothing uses these objects; they are destroyed in
        // reverse order of creation: frames, swapchain (with its semaphores), surface.
        unsafe {
            let _ = device.device_wait_idle();
            for frame in self.frames.drain(..) {
                device.destroy_fence(frame.in_flight, None);
                device.destroy_semaphore(frame.acquired, None);
                device.free_command_buffers(self.ctx.command_pool(), &[frame.cmd]);
                drop(frame.staging);
            }
        }
        let old = std::mem::replace(&mut self.swapchain, vk::SwapchainKHR::null());
        self.destroy_swapchain(old);
        // SAFETY: the swapchain made from the surface is gone.
        unsafe { self.surface_loader.destroy_surface(self.surface, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::centre;

    #[test]
    fn pictures_are_centred_and_cropped_symmetrically() {
        assert_eq!(centre(100, 100), (0, 0, 100));
        assert_eq!(centre(100, 150), (25, 0, 100));
        assert_eq!(centre(100, 151), (25, 0, 100));
        assert_eq!(centre(100, 60), (0, 20, 60));
        assert_eq!(centre(7, 0), (0, 3, 0));
    }
}
