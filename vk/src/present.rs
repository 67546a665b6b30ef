//! Presentation to a window (`imsynth view`, docs/viewer.md): the window's surface, a swapchain
//! built from the surface's queried capabilities, formats and present modes, and the frames in
//! flight (an acquire semaphore, a texel buffer and the submitted batch each, and one "copied"
//! semaphore per swapchain image).
//!
//! There is no graphics pipeline and no read-back. A frame is a render left in the renderer's
//! output buffers ([`DeviceImage`]); one batch on the compute queue converts the channel shown
//! to 8-bit texels in the swapchain's byte order ([`ChannelPass`], `shaders/present/`) and copies
//! them into the acquired swapchain image with `vkCmdCopyBufferToImage`, waiting for the
//! acquire semaphore and signalling the image's "copied" semaphore, which its present waits on.
//!
//! sRGB: a buffer-to-image copy converts nothing, so the encoded bytes land as they are. In an
//! `*_SRGB` image the stored values are sRGB-encoded by definition, and a `*_UNORM` image in the
//! `SRGB_NONLINEAR` colour space is shown as sRGB-encoded by the presentation engine: the same
//! bytes are right for both. Only the byte order (RGBA or BGRA) is adapted to the format.

use std::ffi::{c_char, CStr};
use std::rc::Rc;

use ash::vk;
use imsynth_kernel::framebuffer::{Channel, ID_SPREAD};
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use crate::batch::Pending;
use crate::error::{Result, VkError, VkResultExt};
use crate::output::DeviceImage;
use crate::{Batch, Buffer, ComputePipeline, Context, DispatchTime, MemoryLocation};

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

/// The byte order of a 4-byte texel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexelOrder {
    /// Red in the first byte.
    Rgba,
    /// Blue in the first byte (`B8G8R8A8_*` formats).
    Bgra,
}

/// Push constants of `shaders/present/` (`present.glsl`'s `Push`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ChannelPush {
    width: u32,
    height: u32,
    channel: u32,
    bgra: u32,
    id_spread: u32,
}

/// Workgroup side of the channel kernels (8 x 8 pixels).
const CHANNEL_GROUP: u32 = 8;

/// The GPU conversion of a rendered image's channel to 8-bit texels:
/// `shaders/present/depth_range.comp` (the depth channel's range) and `channel.comp`. CPU twin:
/// `imsynth_scene::view::channel::channel_rgba8`.
pub struct ChannelPass<'c> {
    depth_range: ComputePipeline<'c>,
    channel: ComputePipeline<'c>,
}

impl<'c> ChannelPass<'c> {
    /// Builds both pipelines.
    ///
    /// # Errors
    /// A failed Vulkan call.
    pub fn new(ctx: &'c Context) -> Result<Self> {
        let push = std::mem::size_of::<ChannelPush>() as u32;
        Ok(Self {
            depth_range: ComputePipeline::new(
                ctx,
                "present.depth_range",
                spirv!("present_depth_range"),
                2,
                push,
            )?,
            channel: ComputePipeline::new(
                ctx,
                "present.channel",
                spirv!("present_channel"),
                5,
                push,
            )?,
        })
    }

    /// Records into `batch` the conversion of `channel` of `image` into `texels` (one 4-byte
    /// texel per pixel, row 0 first, in `order`); `range` (8 bytes) holds the depth range.
    ///
    /// # Errors
    /// `texels` or `range` too small ([`VkError::BufferUse`]), or a dispatch error.
    pub fn record(
        &self,
        batch: &mut Batch<'_>,
        image: &DeviceImage<'_>,
        channel: Channel,
        order: TexelOrder,
        range: &Buffer<'_>,
        texels: &Buffer<'_>,
    ) -> Result<()> {
        let pixels = u64::from(image.width) * u64::from(image.height);
        for (buffer, bytes) in [(texels, pixels * 4), (range, 8)] {
            if buffer.size() < bytes {
                return Err(VkError::BufferUse {
                    name: buffer.name().into(),
                    reason: format!(
                        "{} bytes, a {}x{} picture needs {bytes}",
                        buffer.size(),
                        image.width,
                        image.height
                    ),
                });
            }
        }
        let push = ChannelPush {
            width: image.width,
            height: image.height,
            // CHANNEL_* of shaders/present/present.glsl.
            channel: match channel {
                Channel::Colour => 0,
                Channel::Depth => 1,
                Channel::Normal => 2,
                Channel::Id => 3,
                Channel::Prim => 4,
            },
            bgra: u32::from(order == TexelOrder::Bgra),
            id_spread: ID_SPREAD,
        };
        let push = bytemuck::bytes_of(&push);
        let groups = [
            image.width.div_ceil(CHANNEL_GROUP),
            image.height.div_ceil(CHANNEL_GROUP),
            1,
        ];
        let out = &image.outputs;
        if channel == Channel::Depth {
            batch.fill(range, u32::MAX);
            batch.dispatch(
                &self.depth_range,
                &[&out.normal_depth, range],
                push,
                groups,
                "present.depth_range",
            )?;
        }
        batch.dispatch(
            &self.channel,
            &[&out.color, &out.normal_depth, &out.ids, range, texels],
            push,
            groups,
            "present.channel",
        )
    }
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

/// The swapchain extent for a window of `window` pixels on a surface with `caps`: the
/// surface's current extent, or the window's size within the surface's limits where the
/// surface leaves it to the swapchain (`0xFFFFFFFF`). `None` while the window or the surface
/// has no area (minimised): then no frame is drawn and the swapchain is left as it is until
/// the window has an area again.
#[must_use]
pub fn swapchain_extent(
    window: [u32; 2],
    caps: &vk::SurfaceCapabilitiesKHR,
) -> Option<vk::Extent2D> {
    let extent = if caps.current_extent.width == u32::MAX {
        vk::Extent2D {
            width: window[0].clamp(caps.min_image_extent.width, caps.max_image_extent.width),
            height: window[1].clamp(caps.min_image_extent.height, caps.max_image_extent.height),
        }
    } else {
        caps.current_extent
    };
    let empty = extent.width == 0 || extent.height == 0 || window.contains(&0);
    (!empty).then_some(extent)
}

/// What a device offers for presenting to a window's surface, as queried.
#[derive(Clone, Copy, Debug)]
pub struct PresentSupport<'a> {
    /// The device's name, for messages.
    pub device: &'a str,
    /// Whether the device was created with `VK_KHR_swapchain` ([`Context::swapchain`]).
    pub swapchain: bool,
    /// The queue family the context computes on (and presents from).
    pub queue_family: u32,
    /// `vkGetPhysicalDeviceSurfaceSupportKHR` of each queue family, in order.
    pub presenting: &'a [bool],
}

/// The queue family that presents: the context's own, which must be able to present to the
/// surface, on a device with `VK_KHR_swapchain`.
///
/// # Errors
/// [`VkError::NoSurface`] (exit 69) with a one-line reason: no `VK_KHR_swapchain`, or the
/// compute queue family cannot present (naming a family that can, if any).
pub fn present_queue_family(support: &PresentSupport<'_>) -> Result<u32> {
    let device = support.device;
    if !support.swapchain {
        return Err(VkError::NoSurface(format!(
            "'{device}' does not offer VK_KHR_swapchain, so it cannot present to a window"
        )));
    }
    let family = support.queue_family;
    if support.presenting.get(family as usize) == Some(&true) {
        return Ok(family);
    }
    let other = support.presenting.iter().position(|&p| p);
    Err(VkError::NoSurface(match other {
        Some(o) => format!(
            "the compute queue (family {family}) of '{device}' cannot present to this window, \
             only family {o} can (imsynth presents from its compute queue)"
        ),
        None => format!("no queue of '{device}' can present to this window"),
    }))
}

struct Frame<'c> {
    acquired: vk::Semaphore,
    range: Buffer<'c>,
    texels: Option<Buffer<'c>>,
    in_flight: Option<InFlight<'c>>,
}

/// A frame's submitted batch, the image it reads (kept alive until the batch is done) and the
/// caller's tag for its timings.
struct InFlight<'c> {
    batch: Pending<'c>,
    _image: Rc<DeviceImage<'c>>,
    tag: u64,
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
    pass: ChannelPass<'c>,
    swapchain: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    copied: Vec<vk::Semaphore>,
    format: vk::Format,
    extent: vk::Extent2D,
    window_size: [u32; 2],
    stale: bool,
    frames: Vec<Frame<'c>>,
    current: usize,
    finished: Vec<(u64, Vec<DispatchTime>)>,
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
    /// [`VkError::NoSurface`] when the context was made without the surface extensions or
    /// cannot present to the surface ([`present_queue_family`]), [`VkError::MissingFeature`]
    /// when the surface offers no usable format or usage, or a failed call.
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
        let pass = ChannelPass::new(ctx)?;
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
            pass,
            swapchain: vk::SwapchainKHR::null(),
            images: Vec::new(),
            copied: Vec::new(),
            format: vk::Format::UNDEFINED,
            extent: vk::Extent2D::default(),
            window_size: size,
            stale: true,
            frames: Vec::new(),
            current: 0,
            finished: Vec::new(),
        };
        // From here on `presenter`'s Drop destroys whatever was made if a step fails.
        let pd = ctx.physical_device();
        // SAFETY: valid physical device.
        let families = unsafe {
            ctx.instance()
                .get_physical_device_queue_family_properties(pd)
        }
        .len();
        let mut presenting = Vec::with_capacity(families);
        for family in 0..families as u32 {
            // SAFETY: valid physical device, family and surface.
            let supported = unsafe {
                presenter
                    .surface_loader
                    .get_physical_device_surface_support(pd, family, surface)
            }
            .vk("vkGetPhysicalDeviceSurfaceSupportKHR")?;
            presenting.push(supported);
        }
        present_queue_family(&PresentSupport {
            device: &ctx.info().name,
            swapchain: ctx.swapchain(),
            queue_family: ctx.queue().1,
            presenting: &presenting,
        })?;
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
        let caps = presenter.capabilities()?;
        if let Some(extent) = swapchain_extent(size, &caps) {
            presenter.rebuild(&caps, extent)?;
        }
        Ok(presenter)
    }

    fn make_frame(&self, i: usize) -> Result<Frame<'c>> {
        let range = Buffer::new(
            self.ctx,
            &format!("present.frame{i}.depth_range"),
            8,
            MemoryLocation::GpuOnly,
        )?;
        // SAFETY: valid device; destroyed in Drop.
        let acquired = unsafe {
            self.ctx
                .device()
                .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
        }
        .vk("vkCreateSemaphore")?;
        self.ctx
            .set_name(acquired, &format!("present.frame{i}.acquired"));
        Ok(Frame {
            acquired,
            range,
            texels: None,
            in_flight: None,
        })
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

    /// The swapchain's size in pixels (zero before the window first had an area; while it has
    /// none, the size of the swapchain kept meanwhile).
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

    fn capabilities(&self) -> Result<vk::SurfaceCapabilitiesKHR> {
        // SAFETY: valid physical device and surface.
        unsafe {
            self.surface_loader
                .get_physical_device_surface_capabilities(self.ctx.physical_device(), self.surface)
        }
        .vk("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")
    }

    /// Builds a swapchain of `extent` from the surface's capabilities and formats, replacing
    /// the old one.
    fn rebuild(&mut self, caps: &vk::SurfaceCapabilitiesKHR, extent: vk::Extent2D) -> Result<()> {
        self.wait_idle()?;
        let pd = self.ctx.physical_device();
        let old = std::mem::replace(&mut self.swapchain, vk::SwapchainKHR::null());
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

    /// Shows `channel` of `image`, centred in the window (cropped when larger, on black when
    /// smaller), after rebuilding the swapchain if the window changed; skips a window with no
    /// area. The GPU times of the frame's conversion and copy come later from
    /// [`Presenter::take_timings`] under `tag`. `image` is kept until its frame is done.
    ///
    /// # Errors
    /// A swapchain the surface cannot give ([`VkError::MissingFeature`]), an earlier frame's
    /// wait past the context's timeout, device lost, or a failed call.
    pub fn present(
        &mut self,
        image: Rc<DeviceImage<'c>>,
        channel: Channel,
        tag: u64,
    ) -> Result<Shown> {
        if self.stale {
            let caps = self.capabilities()?;
            match swapchain_extent(self.window_size, &caps) {
                Some(extent) => self.rebuild(&caps, extent)?,
                None => return Ok(Shown::Skipped),
            }
        }
        let ctx = self.ctx;
        let timeout = ctx.timeout();
        let nanos = u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX);
        let frame = &mut self.frames[self.current];
        if let Some(done) = frame.in_flight.take() {
            self.finished.push((done.tag, done.batch.wait()?));
        }
        // SAFETY: valid swapchain and unsignalled semaphore (its last wait has completed: the
        // frame's batch is done).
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
                index as usize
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
        let size = u64::from(image.width) * u64::from(image.height) * 4;
        if frame.texels.as_ref().is_none_or(|b| b.size() < size) {
            let name = format!("present.frame{}.texels", self.current);
            frame.texels = Some(Buffer::new(ctx, &name, size, MemoryLocation::GpuOnly)?);
        }
        let texels = frame.texels.as_ref().ok_or_else(|| VkError::BufferUse {
            name: "present.texels".into(),
            reason: "no texel buffer".into(),
        })?;
        let order = if matches!(
            self.format,
            vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM
        ) {
            TexelOrder::Bgra
        } else {
            TexelOrder::Rgba
        };
        let (ew, eh) = (self.extent.width, self.extent.height);
        let (pw, ph) = (image.width, image.height);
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
        let black = (w < ew || h < eh).then_some([0.0, 0.0, 0.0, 1.0]);
        let mut batch = Batch::new(ctx, "present")?;
        self.pass
            .record(&mut batch, &image, channel, order, &frame.range, texels)?;
        batch.copy_to_image(
            texels,
            self.images[index],
            &region,
            black,
            vk::ImageLayout::PRESENT_SRC_KHR,
            "present.copy",
        )?;
        let signals = [self.copied[index]];
        let batch = batch.submit_with(
            &[(frame.acquired, vk::PipelineStageFlags::TRANSFER)],
            &signals,
        )?;
        frame.in_flight = Some(InFlight {
            batch,
            _image: image,
            tag,
        });
        self.current = (self.current + 1) % FRAMES_IN_FLIGHT;
        let swapchains = [self.swapchain];
        let indices = [index as u32];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&signals)
            .swapchains(&swapchains)
            .image_indices(&indices);
        let (queue, _) = ctx.queue();
        // SAFETY: the image was acquired and its copy submitted, signalling `signals`.
        match unsafe { self.swapchain_loader.queue_present(queue, &present) } {
            Ok(suboptimal) => self.stale |= suboptimal,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.stale = true,
            Err(r) => return Err(VkError::call("vkQueuePresentKHR", r)),
        }
        Ok(Shown::Presented)
    }

    /// The GPU times (`present.depth_range` for the depth channel, `present.channel`,
    /// `present.copy`) of the frames whose batches finished since the last call, each with
    /// its `tag`, oldest first.
    pub fn take_timings(&mut self) -> Vec<(u64, Vec<DispatchTime>)> {
        std::mem::take(&mut self.finished)
    }

    /// Waits for every frame in flight; their timings join [`Presenter::take_timings`].
    ///
    /// # Errors
    /// A wait past the context's timeout, device lost, or a failed call.
    pub fn finish(&mut self) -> Result<()> {
        for frame in &mut self.frames {
            if let Some(done) = frame.in_flight.take() {
                self.finished.push((done.tag, done.batch.wait()?));
            }
        }
        self.finished.sort_by_key(|(tag, _)| *tag);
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
                drop(frame.in_flight);
                device.destroy_semaphore(frame.acquired, None);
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
    use super::{centre, present_queue_family, swapchain_extent, PresentSupport};
    use crate::VkError;
    use ash::vk;

    fn caps(current: [u32; 2], min: [u32; 2], max: [u32; 2]) -> vk::SurfaceCapabilitiesKHR {
        let e = |[width, height]: [u32; 2]| vk::Extent2D { width, height };
        vk::SurfaceCapabilitiesKHR {
            current_extent: e(current),
            min_image_extent: e(min),
            max_image_extent: e(max),
            ..Default::default()
        }
    }

    #[test]
    fn a_window_without_area_gets_no_swapchain_extent() {
        let e = |width, height| Some(vk::Extent2D { width, height });
        // X11: the surface's extent is the window's.
        let x11 = caps([640, 480], [640, 480], [640, 480]);
        assert_eq!(swapchain_extent([640, 480], &x11), e(640, 480));
        // The window was minimised (winit reports 0 x 0) before the surface noticed.
        assert_eq!(swapchain_extent([0, 0], &x11), None);
        assert_eq!(swapchain_extent([640, 0], &x11), None);
        // A minimised window on Windows: current and largest extent 0 x 0.
        let minimised = caps([0, 0], [0, 0], [0, 0]);
        assert_eq!(swapchain_extent([640, 480], &minimised), None);
        // Wayland: the swapchain decides, within the surface's limits.
        let free = caps([u32::MAX, u32::MAX], [1, 1], [4096, 4096]);
        assert_eq!(swapchain_extent([300, 200], &free), e(300, 200));
        assert_eq!(swapchain_extent([9000, 200], &free), e(4096, 200));
        assert_eq!(swapchain_extent([0, 200], &free), None);
    }

    /// A single line, and the error that exits 69 (`VkError::NoSurface`, tools/src/exit.rs).
    fn one_line_no_surface(r: crate::Result<u32>) -> String {
        match r {
            Err(VkError::NoSurface(m)) => {
                assert!(!m.contains('\n'), "one line: {m}");
                m
            }
            other => panic!("expected NoSurface, got {other:?}"),
        }
    }

    #[test]
    fn presenting_needs_the_swapchain_extension_and_a_compute_queue_that_presents() {
        let support = |swapchain, presenting| PresentSupport {
            device: "gpu",
            swapchain,
            queue_family: 1,
            presenting,
        };
        assert_eq!(
            present_queue_family(&support(true, &[false, true])).unwrap(),
            1
        );
        let m = one_line_no_surface(present_queue_family(&support(false, &[true, true])));
        assert!(m.contains("VK_KHR_swapchain") && m.contains("'gpu'"), "{m}");
        let m = one_line_no_surface(present_queue_family(&support(true, &[true, false])));
        assert!(m.contains("family 1") && m.contains("only family 0"), "{m}");
        let m = one_line_no_surface(present_queue_family(&support(true, &[false, false])));
        assert!(m.contains("no queue of 'gpu' can present"), "{m}");
        // A family list shorter than the queue family (a driver's inconsistent answer).
        one_line_no_surface(present_queue_family(&support(true, &[true])));
    }

    #[test]
    fn pictures_are_centred_and_cropped_symmetrically() {
        assert_eq!(centre(100, 100), (0, 0, 100));
        assert_eq!(centre(100, 150), (25, 0, 100));
        assert_eq!(centre(100, 151), (25, 0, 100));
        assert_eq!(centre(100, 60), (0, 20, 60));
        assert_eq!(centre(7, 0), (0, 3, 0));
    }
}
