//! Compute pipelines: a shader module, a descriptor-set layout of N storage buffers (bindings
//! 0..N in set 0) and an optional push-constant block, all named for debuggers.

use crate::context::Context;
use crate::error::{Result, VkError, VkResultExt};
use ash::vk;

/// One compute kernel ready to dispatch.
pub struct ComputePipeline<'c> {
    ctx: &'c Context,
    name: String,
    module: vk::ShaderModule,
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    bindings: u32,
    push_bytes: u32,
}

impl<'c> ComputePipeline<'c> {
    /// Builds a pipeline from SPIR-V bytes with `bindings` storage buffers and a push-constant
    /// block of `push_bytes` bytes (0 for none).
    ///
    /// # Errors
    /// Malformed SPIR-V ([`VkError::Shader`]) or a failed Vulkan call.
    pub fn new(
        ctx: &'c Context,
        name: &str,
        spirv: &[u8],
        bindings: u32,
        push_bytes: u32,
    ) -> Result<Self> {
        let words =
            ash::util::read_spv(&mut std::io::Cursor::new(spirv)).map_err(|e| VkError::Shader {
                name: name.into(),
                reason: e.to_string(),
            })?;
        let device = ctx.device();
        let mut this = Self {
            ctx,
            name: name.into(),
            module: vk::ShaderModule::null(),
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
            bindings,
            push_bytes,
        };
        // SAFETY: valid device; `words` is SPIR-V read with the right alignment.
        this.module = unsafe {
            device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None)
        }
        .vk("vkCreateShaderModule")?;
        let binding_list: Vec<_> = (0..bindings)
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        // SAFETY: as above.
        this.set_layout = unsafe {
            device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&binding_list),
                None,
            )
        }
        .vk("vkCreateDescriptorSetLayout")?;
        let ranges = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .offset(0)
            .size(push_bytes)];
        let set_layouts = [this.set_layout];
        let mut layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        if push_bytes > 0 {
            layout_info = layout_info.push_constant_ranges(&ranges);
        }
        // SAFETY: as above.
        this.layout = unsafe { device.create_pipeline_layout(&layout_info, None) }
            .vk("vkCreatePipelineLayout")?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(this.module)
            .name(c"main");
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(this.layout)];
        // SAFETY: as above.
        this.pipeline =
            unsafe { device.create_compute_pipelines(vk::PipelineCache::null(), &info, None) }
                .map_err(|(_, r)| VkError::call("vkCreateComputePipelines", r))?[0];
        ctx.set_name(this.module, name);
        ctx.set_name(this.set_layout, name);
        ctx.set_name(this.layout, name);
        ctx.set_name(this.pipeline, name);
        Ok(this)
    }

    /// Kernel name (used for debug labels and timings).
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    pub(crate) fn handles(&self) -> (vk::Pipeline, vk::PipelineLayout, vk::DescriptorSetLayout) {
        (self.pipeline, self.layout, self.set_layout)
    }

    /// Number of storage-buffer bindings.
    #[must_use]
    pub fn bindings(&self) -> u32 {
        self.bindings
    }

    /// Size of the push-constant block in bytes.
    #[must_use]
    pub fn push_bytes(&self) -> u32 {
        self.push_bytes
    }
}

impl Drop for ComputePipeline<'_> {
    fn drop(&mut self) {
        if self.ctx.is_abandoned() {
            // The device may still run it (Context::abandon): leak it.
            return;
        }
        let device = self.ctx.device();
        // SAFETY: null handles are ignored by Vulkan; work using the pipeline has completed
        // (batches wait on their fence before returning).
        unsafe {
            device.destroy_pipeline(self.pipeline, None);
            device.destroy_pipeline_layout(self.layout, None);
            device.destroy_descriptor_set_layout(self.set_layout, None);
            device.destroy_shader_module(self.module, None);
        }
    }
}
