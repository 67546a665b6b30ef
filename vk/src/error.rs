//! The one error type of `imsynth-vk`: every variant says which call or limit failed and with
//! what value, so the CLI can print one clear line and pick its exit code (DESIGN §8).

use ash::vk;

/// Errors of the Vulkan layer and the GPU kernels.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    /// The Vulkan loader (`libvulkan.so.1`) could not be loaded.
    #[error("cannot load the Vulkan loader: {0} (install libvulkan1 and a driver, e.g. mesa-vulkan-drivers)")]
    Loader(String),
    /// A Vulkan call returned an error code.
    #[error("{call} failed: {result:?}")]
    Call {
        /// The Vulkan entry point.
        call: &'static str,
        /// Its result code.
        result: vk::Result,
    },
    /// The device was lost during `call`.
    #[error("device lost during {call}")]
    DeviceLost {
        /// The Vulkan entry point that reported the loss.
        call: &'static str,
    },
    /// A fence wait ran past its limit.
    #[error("GPU work '{what}' did not finish within {seconds} s (IMSYNTH_TIMEOUT_S)")]
    Timeout {
        /// The work that was waited for.
        what: String,
        /// The limit in seconds.
        seconds: f64,
    },
    /// An `IMSYNTH_*` environment variable holds a value that is not accepted (a usage error:
    /// the CLI exits 2).
    #[error("{variable}={value:?} is not accepted: {accepted}")]
    Config {
        /// The variable's name.
        variable: &'static str,
        /// The value found.
        value: String,
        /// What is accepted.
        accepted: String,
    },
    /// No Vulkan device fits the request.
    #[error("no Vulkan device: {0}")]
    NoDevice(String),
    /// The loader found no driver that works: no ICD, a malformed ICD file, or an ICD whose
    /// hardware is absent (the same class as [`VkError::NoDevice`]: no usable device).
    #[error("no usable Vulkan driver: {call} returned {result:?} (check the ICD files, VK_DRIVER_FILES or VK_ICD_FILENAMES, and that the driver's hardware is present)")]
    NoDriver {
        /// The Vulkan entry point.
        call: &'static str,
        /// Its result code.
        result: vk::Result,
    },
    /// The chosen device lacks a feature imsynth needs.
    #[error("device '{device}' lacks the required feature {feature}")]
    MissingFeature {
        /// Device name.
        device: String,
        /// The missing feature, as Vulkan names it.
        feature: &'static str,
    },
    /// A request exceeds a device limit; nothing was clipped silently.
    #[error("{what} needs {value} but the device allows at most {limit} ({limit_name})")]
    Limit {
        /// What was requested.
        what: String,
        /// The requested amount.
        value: u64,
        /// The device's limit.
        limit: u64,
        /// The Vulkan name of the limit.
        limit_name: &'static str,
    },
    /// gpu-allocator refused an allocation.
    #[error("allocating '{name}' ({size} bytes) failed: {source}")]
    Allocation {
        /// Debug name of the resource.
        name: String,
        /// Requested size in bytes.
        size: u64,
        /// The allocator's error.
        source: gpu_allocator::AllocationError,
    },
    /// A shader module's SPIR-V was malformed.
    #[error("shader '{name}': {reason}")]
    Shader {
        /// Shader name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] imsynth_kernel::scene::SceneError),
    /// The scene cannot be ray traced (materials, camera, BVH capacity, depth).
    #[error(transparent)]
    Trace(#[from] imsynth_kernel::raytrace::TraceError),
    /// Host-side data did not fit the buffer it was meant for.
    #[error("buffer '{name}': {reason}")]
    BufferUse {
        /// Buffer debug name.
        name: String,
        /// What went wrong.
        reason: String,
    },
}

impl VkError {
    /// Wraps a `vk::Result` from `call`, turning `ERROR_DEVICE_LOST` into [`VkError::DeviceLost`].
    #[must_use]
    pub fn call(call: &'static str, result: vk::Result) -> Self {
        if result == vk::Result::ERROR_DEVICE_LOST {
            Self::DeviceLost { call }
        } else {
            Self::Call { call, result }
        }
    }

    /// As [`VkError::call`] for the calls that find a driver and its device (instance creation,
    /// device enumeration, device creation): the results that mean the driver or its hardware
    /// is missing or unusable become [`VkError::NoDriver`].
    #[must_use]
    pub fn driver_call(call: &'static str, result: vk::Result) -> Self {
        use vk::Result as R;
        match result {
            R::ERROR_INCOMPATIBLE_DRIVER
            | R::ERROR_INITIALIZATION_FAILED
            | R::ERROR_LAYER_NOT_PRESENT
            | R::ERROR_EXTENSION_NOT_PRESENT
            | R::ERROR_FEATURE_NOT_PRESENT
            | R::ERROR_DEVICE_LOST => Self::NoDriver { call, result },
            _ => Self::call(call, result),
        }
    }
}

/// Short alias used throughout the crate.
pub type Result<T> = std::result::Result<T, VkError>;

/// Adds the call name to an ash result: `unsafe { device.create_x(..) }.vk("vkCreateX")?`.
pub(crate) trait VkResultExt<T> {
    fn vk(self, call: &'static str) -> Result<T>;
}

impl<T> VkResultExt<T> for std::result::Result<T, vk::Result> {
    fn vk(self, call: &'static str) -> Result<T> {
        self.map_err(|r| VkError::call(call, r))
    }
}
