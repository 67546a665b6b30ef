//! Storage buffers allocated with gpu-allocator, each with a debug name, bound to the lifetime of
//! the [`Context`] so none can outlive the device.

use crate::context::Context;
use crate::error::{Result, VkError, VkResultExt};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
pub use gpu_allocator::MemoryLocation;

/// A storage buffer and its memory.
pub struct Buffer<'c> {
    ctx: &'c Context,
    buffer: vk::Buffer,
    allocation: Option<Allocation>,
    size: u64,
    name: String,
}

impl<'c> Buffer<'c> {
    /// Creates a storage buffer of `size` bytes (at least 4) usable as a transfer source and
    /// destination, in `location` (`CpuToGpu` for inputs, `GpuToCpu` for read-back,
    /// `GpuOnly` for intermediates).
    ///
    /// # Errors
    /// A size over `maxMemoryAllocationSize` or the heap ([`VkError::Limit`]), or a failed
    /// creation or allocation.
    pub fn new(ctx: &'c Context, name: &str, size: u64, location: MemoryLocation) -> Result<Self> {
        Self::with_usage(ctx, name, size, location, vk::BufferUsageFlags::empty())
    }

    /// As [`Buffer::new`] with `extra` usage flags (vertex or index buffers of the benchmark's
    /// graphics pipeline).
    ///
    /// # Errors
    /// As [`Buffer::new`].
    pub fn with_usage(
        ctx: &'c Context,
        name: &str,
        size: u64,
        location: MemoryLocation,
        extra: vk::BufferUsageFlags,
    ) -> Result<Self> {
        let size = size.max(4).next_multiple_of(4);
        ctx.check_allocation(&format!("buffer '{name}'"), size)?;
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(
                vk::BufferUsageFlags::STORAGE_BUFFER
                    | vk::BufferUsageFlags::TRANSFER_SRC
                    | vk::BufferUsageFlags::TRANSFER_DST
                    | extra,
            )
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        let device = ctx.device();
        // SAFETY: valid device and create info.
        let buffer = unsafe { device.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        // SAFETY: buffer was just created on this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(buffer) };
        let allocation = ctx
            .allocator()
            .lock()
            .map_err(|_| VkError::BufferUse {
                name: name.into(),
                reason: "allocator lock poisoned".into(),
            })
            .and_then(|mut a| {
                a.allocate(&AllocationCreateDesc {
                    name,
                    requirements,
                    location,
                    linear: true,
                    allocation_scheme: AllocationScheme::GpuAllocatorManaged,
                })
                .map_err(|source| VkError::Allocation {
                    name: name.into(),
                    size,
                    source,
                })
            });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the buffer is unused and unbound.
                unsafe { device.destroy_buffer(buffer, None) };
                return Err(e);
            }
        };
        let mut this = Self {
            ctx,
            buffer,
            allocation: Some(allocation),
            size,
            name: name.into(),
        };
        let alloc = this.allocation.as_ref().expect("set above");
        // SAFETY: memory and offset come from the allocator for these requirements.
        unsafe { device.bind_buffer_memory(buffer, alloc.memory(), alloc.offset()) }
            .vk("vkBindBufferMemory")?;
        ctx.set_name(buffer, name);
        this.name = name.into();
        Ok(this)
    }

    /// Creates a host-visible buffer holding `data`.
    ///
    /// # Errors
    /// As [`Buffer::new`].
    pub fn from_slice<T: bytemuck::Pod>(ctx: &'c Context, name: &str, data: &[T]) -> Result<Self> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let mut buffer = Self::new(ctx, name, bytes.len() as u64, MemoryLocation::CpuToGpu)?;
        buffer.write(bytes)?;
        Ok(buffer)
    }

    /// Copies `bytes` to the start of a host-visible buffer.
    ///
    /// # Errors
    /// The buffer is not mapped or too small.
    pub fn write(&mut self, bytes: &[u8]) -> Result<()> {
        let name = self.name.clone();
        let slice = self
            .allocation
            .as_mut()
            .and_then(Allocation::mapped_slice_mut)
            .ok_or_else(|| VkError::BufferUse {
                name: name.clone(),
                reason: "not host-visible".into(),
            })?;
        let target = slice
            .get_mut(..bytes.len())
            .ok_or_else(|| VkError::BufferUse {
                name,
                reason: format!("{} bytes do not fit in {}", bytes.len(), self.size),
            })?;
        target.copy_from_slice(bytes);
        Ok(())
    }

    /// Reads the first `count` elements of a host-visible buffer.
    ///
    /// # Errors
    /// The buffer is not mapped or holds fewer than `count` elements.
    pub fn read<T: bytemuck::Pod>(&self, count: usize) -> Result<Vec<T>> {
        let slice = self
            .allocation
            .as_ref()
            .and_then(Allocation::mapped_slice)
            .ok_or_else(|| VkError::BufferUse {
                name: self.name.clone(),
                reason: "not host-visible".into(),
            })?;
        let bytes = count * std::mem::size_of::<T>();
        let src = slice.get(..bytes).ok_or_else(|| VkError::BufferUse {
            name: self.name.clone(),
            reason: format!("{bytes} bytes asked, {} held", self.size),
        })?;
        Ok(bytemuck::pod_collect_to_vec(src))
    }

    /// The Vulkan handle.
    #[must_use]
    pub fn handle(&self) -> vk::Buffer {
        self.buffer
    }

    /// Size in bytes.
    #[must_use]
    pub fn size(&self) -> u64 {
        self.size
    }

    /// Debug name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl Drop for Buffer<'_> {
    fn drop(&mut self) {
        if self.ctx.is_abandoned() {
            // The device may still use the buffer (Context::abandon): leak it.
            return;
        }
        // SAFETY: callers wait for the GPU work using this buffer before dropping it
        // (Batch::submit waits on its fence); the buffer belongs to this device.
        unsafe { self.ctx.device().destroy_buffer(self.buffer, None) };
        if let (Some(allocation), Ok(mut allocator)) =
            (self.allocation.take(), self.ctx.allocator().lock())
        {
            let _ = allocator.free(allocation);
        }
    }
}
