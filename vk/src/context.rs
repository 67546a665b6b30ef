//! The Vulkan context: entry, instance, debug messenger, physical device, device, compute queue,
//! command pool and allocator, created in that order and destroyed in reverse order in `Drop`
//! after `device_wait_idle` (DESIGN §6). The allocator is dropped before the device.

use crate::debug::{messenger_callback, ValidationCounters};
use crate::error::{Result, VkError, VkResultExt};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{c_char, CStr};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Duration;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Which validation the instance enables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    /// No layer.
    Off,
    /// `VK_LAYER_KHRONOS_validation` with its default checks.
    Standard,
    /// Standard checks plus synchronization validation.
    Sync,
    /// Standard checks plus GPU-assisted validation (out-of-bounds access), about 6x slower.
    GpuAssisted,
}

impl Validation {
    /// Parses `IMSYNTH_VALIDATION`: unset or `0` off, `1` standard, `sync`, `gpu`.
    #[must_use]
    pub fn parse(value: &str) -> Option<Self> {
        match value.trim().to_ascii_lowercase().as_str() {
            "" | "0" | "off" => Some(Self::Off),
            "1" | "on" | "standard" => Some(Self::Standard),
            "sync" => Some(Self::Sync),
            "gpu" | "gpu-assisted" => Some(Self::GpuAssisted),
            _ => None,
        }
    }
}

/// How to create a [`Context`].
#[derive(Clone, Debug)]
pub struct ContextOptions {
    /// Validation layer settings.
    pub validation: Validation,
    /// Device choice: an index into the device list or a name substring; `None` picks
    /// discrete, then integrated, then virtual, then CPU.
    pub device: Option<String>,
    /// Limit for every fence wait.
    pub timeout: Duration,
    /// Instance extensions a window surface needs (`crate::present::surface_extensions`);
    /// empty, the default, for headless work. When not empty the device is created with
    /// `VK_KHR_swapchain` as well where it offers it ([`Context::swapchain`]), so a
    /// [`crate::present::Presenter`] can be made on it.
    pub surface_extensions: Vec<&'static CStr>,
}

impl Default for ContextOptions {
    fn default() -> Self {
        Self {
            validation: Validation::Off,
            device: None,
            timeout: Duration::from_secs(60),
            surface_extensions: Vec::new(),
        }
    }
}

/// How long [`Context::settle`] waits for a fence that did not signal in time (after a timeout
/// or a failed call) before giving the work up: a process that hits `IMSYNTH_TIMEOUT_S` exits
/// within the timeout plus this grace, even on a hung device.
pub const ABANDON_GRACE: Duration = Duration::from_secs(1);

/// Largest accepted `IMSYNTH_TIMEOUT_S`: one day.
pub const MAX_TIMEOUT_S: f64 = 86_400.0;

/// Parses an `IMSYNTH_TIMEOUT_S` value: a finite number of seconds in `(0, MAX_TIMEOUT_S]`.
///
/// # Errors
/// [`VkError::Config`] naming the variable, the value and the accepted range.
pub fn parse_timeout(value: &str) -> Result<Duration> {
    value
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|s| s.is_finite() && *s > 0.0 && *s <= MAX_TIMEOUT_S)
        .and_then(|s| Duration::try_from_secs_f64(s).ok())
        .filter(|d| !d.is_zero())
        .ok_or_else(|| VkError::Config {
            variable: "IMSYNTH_TIMEOUT_S",
            value: value.to_string(),
            accepted: format!("a number of seconds in (0, {MAX_TIMEOUT_S}]"),
        })
}

/// Parses an `IMSYNTH_VALIDATION` value ([`Validation::parse`]).
///
/// # Errors
/// [`VkError::Config`] naming the variable, the value and the accepted values.
pub fn parse_validation(value: &str) -> Result<Validation> {
    Validation::parse(value).ok_or_else(|| VkError::Config {
        variable: "IMSYNTH_VALIDATION",
        value: value.to_string(),
        accepted: "one of 0 (or off), 1 (on, standard), sync, gpu (gpu-assisted)".into(),
    })
}

impl ContextOptions {
    /// Reads `IMSYNTH_VALIDATION`, `IMSYNTH_DEVICE` and `IMSYNTH_TIMEOUT_S`.
    ///
    /// # Errors
    /// [`VkError::Config`] for a value that is not accepted, naming the variable.
    pub fn from_env() -> Result<Self> {
        let mut options = Self::default();
        if let Ok(v) = std::env::var("IMSYNTH_VALIDATION") {
            options.validation = parse_validation(&v)?;
        }
        options.device = std::env::var("IMSYNTH_DEVICE")
            .ok()
            .filter(|s| !s.is_empty());
        if let Ok(v) = std::env::var("IMSYNTH_TIMEOUT_S") {
            options.timeout = parse_timeout(&v)?;
        }
        Ok(options)
    }
}

/// What we know about a physical device, for listing and for every result we print.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    /// Index in the instance's device list.
    pub index: usize,
    /// `deviceName`.
    pub name: String,
    /// Device type (discrete, integrated, cpu, ...).
    pub kind: String,
    /// `driverName` and `driverInfo`.
    pub driver: String,
    /// Vulkan API version as `major.minor.patch`.
    pub api_version: String,
    /// `maxStorageBufferRange` in bytes.
    pub max_storage_buffer_range: u64,
    /// `maxMemoryAllocationSize` in bytes.
    pub max_memory_allocation_size: u64,
    /// Size of the largest device-local heap in bytes.
    pub device_local_heap: u64,
    /// `maxComputeWorkGroupCount`.
    pub max_compute_work_group_count: [u32; 3],
    /// `timestampPeriod` in nanoseconds per tick.
    pub timestamp_period_ns: f32,
    /// Whether 64-bit integer atomics on storage buffers are supported.
    pub buffer_int64_atomics: bool,
    /// Whether `geometryShader` is supported (enabled when present; the benchmark's
    /// driver-rasterizer reference needs it for `gl_PrimitiveID` in fragment shaders).
    pub geometry_shader: bool,
    /// Whether compute shaders have basic, arithmetic and ballot subgroup operations (the
    /// clip stage reserves output slots with one atomic per subgroup).
    pub subgroup_append: bool,
}

impl std::fmt::Display for DeviceInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}, driver {}, Vulkan {})",
            self.name, self.kind, self.driver, self.api_version
        )
    }
}

/// The single owner of every Vulkan object the process uses.
pub struct Context {
    entry: ash::Entry,
    instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    debug_device: Option<ash::ext::debug_utils::Device>,
    counters: Box<ValidationCounters>,
    physical_device: vk::PhysicalDevice,
    info: DeviceInfo,
    device: ash::Device,
    queue: vk::Queue,
    queue_family: u32,
    command_pool: vk::CommandPool,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    timeout: Duration,
    abandoned: AtomicBool,
    presentation: bool,
    swapchain: bool,
}

fn version_string(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

fn cstr_field(chars: &[c_char]) -> String {
    // SAFETY-free: Vulkan strings are NUL-terminated inside fixed arrays; stop at the NUL.
    let bytes: Vec<u8> = chars
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

fn describe(instance: &ash::Instance, index: usize, pd: vk::PhysicalDevice) -> DeviceInfo {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
    // SAFETY: pd comes from this instance; the chain holds valid structures.
    unsafe { instance.get_physical_device_properties2(pd, &mut props2) };
    let props = props2.properties;
    let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
    let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f12);
    // SAFETY: as above.
    unsafe { instance.get_physical_device_features2(pd, &mut features2) };
    let int64 = features2.features.shader_int64 == vk::TRUE;
    let geometry_shader = features2.features.geometry_shader == vk::TRUE;
    // SAFETY: as above.
    let memory = unsafe { instance.get_physical_device_memory_properties(pd) };
    let device_local_heap = memory.memory_heaps[..memory.memory_heap_count as usize]
        .iter()
        .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
        .map(|h| h.size)
        .max()
        .unwrap_or(0);
    let mut m3 = vk::PhysicalDeviceMaintenance3Properties::default();
    let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
    let mut p2 = vk::PhysicalDeviceProperties2::default()
        .push_next(&mut m3)
        .push_next(&mut subgroup);
    // SAFETY: as above.
    unsafe { instance.get_physical_device_properties2(pd, &mut p2) };
    let driver_name = cstr_field(&driver.driver_name);
    let driver_info = cstr_field(&driver.driver_info);
    DeviceInfo {
        index,
        name: cstr_field(&props.device_name),
        kind: format!("{:?}", props.device_type).to_lowercase(),
        driver: format!("{driver_name} {driver_info}").trim().to_string(),
        api_version: version_string(props.api_version),
        max_storage_buffer_range: u64::from(props.limits.max_storage_buffer_range),
        max_memory_allocation_size: m3.max_memory_allocation_size,
        device_local_heap,
        max_compute_work_group_count: props.limits.max_compute_work_group_count,
        timestamp_period_ns: props.limits.timestamp_period,
        buffer_int64_atomics: int64 && f12.shader_buffer_int64_atomics == vk::TRUE,
        geometry_shader,
        subgroup_append: subgroup
            .supported_stages
            .contains(vk::ShaderStageFlags::COMPUTE)
            && subgroup.supported_operations.contains(
                vk::SubgroupFeatureFlags::BASIC
                    | vk::SubgroupFeatureFlags::ARITHMETIC
                    | vk::SubgroupFeatureFlags::BALLOT,
            ),
    }
}

fn type_rank(kind: &str) -> u32 {
    match kind {
        "discrete_gpu" => 0,
        "integrated_gpu" => 1,
        "virtual_gpu" => 2,
        "cpu" => 3,
        _ => 4,
    }
}

fn load_entry() -> Result<ash::Entry> {
    // SAFETY: loading the system Vulkan loader; no Vulkan calls are in flight.
    unsafe { ash::Entry::load() }.map_err(|e| VkError::Loader(e.to_string()))
}

fn create_instance(
    entry: &ash::Entry,
    validation: Validation,
    surface_extensions: &[&'static CStr],
) -> Result<ash::Instance> {
    let app = vk::ApplicationInfo::default()
        .application_name(c"imsynth")
        .engine_name(c"imsynth")
        .api_version(vk::API_VERSION_1_2);
    let mut layers: Vec<*const c_char> = Vec::new();
    let mut extensions: Vec<*const c_char> = Vec::new();
    // The loader fails its own enumerations (with ERROR_OUT_OF_HOST_MEMORY, for one) when a
    // driver manifest is malformed: no usable driver, whatever the code.
    let loader_failed = |call| move |result| VkError::NoDriver { call, result };
    // SAFETY: plain enumeration calls on a loaded entry.
    let available_ext = unsafe { entry.enumerate_instance_extension_properties(None) }
        .map_err(loader_failed("vkEnumerateInstanceExtensionProperties"))?;
    let has_debug_utils = available_ext.iter().any(|e| {
        e.extension_name_as_c_str()
            .is_ok_and(|n| n == ash::ext::debug_utils::NAME)
    });
    if has_debug_utils {
        extensions.push(ash::ext::debug_utils::NAME.as_ptr());
    }
    for &name in surface_extensions {
        if !available_ext
            .iter()
            .any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == name))
        {
            return Err(VkError::NoDevice(format!(
                "the Vulkan loader does not offer the surface extension {}",
                name.to_string_lossy()
            )));
        }
        extensions.push(name.as_ptr());
    }
    if validation != Validation::Off {
        // SAFETY: as above.
        let available = unsafe { entry.enumerate_instance_layer_properties() }
            .map_err(loader_failed("vkEnumerateInstanceLayerProperties"))?;
        if !available
            .iter()
            .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER))
        {
            return Err(VkError::NoDevice(
                "validation was asked for but VK_LAYER_KHRONOS_validation is not installed \
                 (apt-get install vulkan-validationlayers)"
                    .into(),
            ));
        }
        if !has_debug_utils {
            return Err(VkError::NoDevice(
                "validation needs VK_EXT_debug_utils, which the loader does not offer".into(),
            ));
        }
        layers.push(VALIDATION_LAYER.as_ptr());
    }
    let enables: &[vk::ValidationFeatureEnableEXT] = match validation {
        Validation::Sync => &[vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION],
        Validation::GpuAssisted => &[vk::ValidationFeatureEnableEXT::GPU_ASSISTED],
        _ => &[],
    };
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(enables);
    let mut info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&extensions);
    if !enables.is_empty() {
        info = info.push_next(&mut features);
    }
    // SAFETY: every pointer in `info` outlives the call.
    unsafe { entry.create_instance(&info, None) }
        .map_err(|r| VkError::driver_call("vkCreateInstance", r))
}

/// Lists every physical device with the facts imsynth depends on.
///
/// # Errors
/// The loader cannot be loaded or the instance cannot be created.
pub fn list_devices() -> Result<Vec<DeviceInfo>> {
    let entry = load_entry()?;
    let instance = create_instance(&entry, Validation::Off, &[])?;
    // SAFETY: the instance is valid; it is destroyed right after.
    let result = unsafe { instance.enumerate_physical_devices() }
        .map_err(|r| VkError::driver_call("vkEnumeratePhysicalDevices", r))
        .map(|pds| {
            pds.iter()
                .enumerate()
                .map(|(i, &pd)| describe(&instance, i, pd))
                .collect()
        });
    // SAFETY: no object created from this instance is alive.
    unsafe { instance.destroy_instance(None) };
    result
}

fn pick_device(
    instance: &ash::Instance,
    request: Option<&str>,
) -> Result<(vk::PhysicalDevice, DeviceInfo)> {
    // SAFETY: valid instance.
    let pds = unsafe { instance.enumerate_physical_devices() }
        .map_err(|r| VkError::driver_call("vkEnumeratePhysicalDevices", r))?;
    let infos: Vec<_> = pds
        .iter()
        .enumerate()
        .map(|(i, &pd)| (pd, describe(instance, i, pd)))
        .collect();
    if infos.is_empty() {
        return Err(VkError::NoDevice(
            "the loader reports no physical device (install mesa-vulkan-drivers for lavapipe)"
                .into(),
        ));
    }
    let names = || {
        infos
            .iter()
            .map(|(_, d)| format!("{}: {}", d.index, d.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match request {
        Some(req) => {
            let found = match req.parse::<usize>() {
                Ok(i) => infos.get(i).cloned(),
                Err(_) => {
                    let needle = req.to_lowercase();
                    infos
                        .iter()
                        .find(|(_, d)| d.name.to_lowercase().contains(&needle))
                        .cloned()
                }
            };
            found.ok_or_else(|| {
                VkError::NoDevice(format!("no device matches '{req}' (have {})", names()))
            })
        }
        None => Ok(infos
            .iter()
            .min_by_key(|(_, d)| (type_rank(&d.kind), d.index))
            .cloned()
            .expect("non-empty list has a minimum")),
    }
}

impl Context {
    /// Creates the context from `IMSYNTH_*` environment variables.
    ///
    /// # Errors
    /// See [`Context::new`].
    pub fn from_env() -> Result<Self> {
        Self::new(&ContextOptions::from_env()?)
    }

    /// Creates every Vulkan object imsynth needs, checking the features it requires.
    ///
    /// # Errors
    /// No loader, no device, a missing feature (named), or a failed Vulkan call (named).
    pub fn new(options: &ContextOptions) -> Result<Self> {
        let entry = load_entry()?;
        let instance = create_instance(&entry, options.validation, &options.surface_extensions)?;
        let counters = Box::<ValidationCounters>::default();
        let mut partial = Partial::default();
        partial.instance = Some(instance.clone());
        // SAFETY: the instance was created with debug utils when validation is on.
        let debug = if options.validation != Validation::Off {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                        | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                        | vk::DebugUtilsMessageSeverityFlagsEXT::INFO,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(messenger_callback))
                .user_data(std::ptr::from_ref::<ValidationCounters>(&counters) as *mut _);
            // SAFETY: `counters` is boxed and outlives the messenger (destroyed in Drop first).
            let messenger = unsafe { loader.create_debug_utils_messenger(&info, None) }
                .vk("vkCreateDebugUtilsMessengerEXT")?;
            partial.messenger = Some((loader.clone(), messenger));
            Some((loader, messenger))
        } else {
            None
        };
        let (physical_device, info) = pick_device(&instance, options.device.as_deref())?;
        if !info.subgroup_append {
            return Err(VkError::MissingFeature {
                device: info.name,
                feature: "subgroup basic, arithmetic and ballot operations in compute shaders",
            });
        }
        if !info.buffer_int64_atomics {
            return Err(VkError::MissingFeature {
                device: info.name,
                feature: "shaderBufferInt64Atomics (and shaderInt64)",
            });
        }
        // SAFETY: valid physical device.
        let families =
            unsafe { instance.get_physical_device_queue_family_properties(physical_device) };
        let queue_family = families
            .iter()
            .position(|f| {
                f.queue_flags.contains(vk::QueueFlags::COMPUTE) && f.timestamp_valid_bits > 0
            })
            .ok_or(VkError::MissingFeature {
                device: info.name.clone(),
                feature: "a compute queue with timestampValidBits > 0",
            })? as u32;
        let priorities = [1.0_f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default()
            .shader_buffer_int64_atomics(true)
            .host_query_reset(true);
        let base = vk::PhysicalDeviceFeatures::default()
            .shader_int64(true)
            .geometry_shader(info.geometry_shader);
        let mut f2 = vk::PhysicalDeviceFeatures2::default()
            .features(base)
            .push_next(&mut f12);
        // With the surface extensions, VK_KHR_swapchain where the device offers it; a device
        // without it fails when a presenter is made (crate::present::present_queue_family).
        let presentation = !options.surface_extensions.is_empty();
        let swapchain = presentation && {
            // SAFETY: valid physical device.
            let available =
                unsafe { instance.enumerate_device_extension_properties(physical_device) }
                    .vk("vkEnumerateDeviceExtensionProperties")?;
            available.iter().any(|e| {
                e.extension_name_as_c_str()
                    .is_ok_and(|n| n == ash::khr::swapchain::NAME)
            })
        };
        let device_extensions = if swapchain {
            vec![ash::khr::swapchain::NAME.as_ptr()]
        } else {
            Vec::new()
        };
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&device_extensions)
            .push_next(&mut f2);
        // SAFETY: the create info and its chain outlive the call.
        let device = unsafe { instance.create_device(physical_device, &device_info, None) }
            .map_err(|r| VkError::driver_call("vkCreateDevice", r))?;
        partial.device = Some(device.clone());
        // SAFETY: the family and index were requested above.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device.
        let command_pool =
            unsafe { device.create_command_pool(&pool_info, None) }.vk("vkCreateCommandPool")?;
        partial.pool = Some(command_pool);
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: gpu_allocator::AllocatorDebugSettings::default(),
            buffer_device_address: false,
            allocation_sizes: gpu_allocator::AllocationSizes::default(),
        })
        .map_err(|source| VkError::Allocation {
            name: "allocator".into(),
            size: 0,
            source,
        })?;
        let debug_device = debug
            .as_ref()
            .map(|_| ash::ext::debug_utils::Device::new(&instance, &device));
        partial.defuse();
        Ok(Self {
            entry,
            instance,
            debug,
            debug_device,
            counters,
            physical_device,
            info,
            device,
            queue,
            queue_family,
            command_pool,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            timeout: options.timeout,
            abandoned: AtomicBool::new(false),
            presentation,
            swapchain,
        })
    }

    /// The logical device.
    #[must_use]
    pub fn device(&self) -> &ash::Device {
        &self.device
    }

    /// The instance.
    #[must_use]
    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }

    /// The loader entry.
    #[must_use]
    pub fn entry(&self) -> &ash::Entry {
        &self.entry
    }

    /// The physical device.
    #[must_use]
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical_device
    }

    /// Facts about the chosen device.
    #[must_use]
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// The compute queue and its family.
    #[must_use]
    pub fn queue(&self) -> (vk::Queue, u32) {
        (self.queue, self.queue_family)
    }

    /// The command pool (resettable command buffers).
    #[must_use]
    pub fn command_pool(&self) -> vk::CommandPool {
        self.command_pool
    }

    /// The allocator, behind a mutex.
    #[must_use]
    pub fn allocator(&self) -> &Mutex<Allocator> {
        &self.allocator
    }

    /// Whether the instance was created with the surface extensions of
    /// [`ContextOptions::surface_extensions`].
    #[must_use]
    pub fn presentation(&self) -> bool {
        self.presentation
    }

    /// Whether the device was created with `VK_KHR_swapchain` (with the surface extensions,
    /// where the device offers it).
    #[must_use]
    pub fn swapchain(&self) -> bool {
        self.swapchain
    }

    /// The limit for every fence wait.
    #[must_use]
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Settles a fence before the objects its work uses are destroyed: `true` when the work is
    /// finished (the fence is signalled, or it was never `submitted`), so they may be destroyed.
    /// Otherwise (after a timeout or a failed call) it waits once more, at most
    /// [`ABANDON_GRACE`], and if the work still runs it abandons the context
    /// ([`Context::abandon`]) and returns `false`: the caller leaks its objects. Never waits
    /// longer than the grace, even on a hung device. Also `false` once the context is abandoned.
    #[must_use]
    pub fn settle(&self, fence: vk::Fence, submitted: bool) -> bool {
        if self.is_abandoned() {
            return false;
        }
        if !submitted || fence == vk::Fence::null() {
            return true;
        }
        let nanos = u64::try_from(ABANDON_GRACE.as_nanos()).unwrap_or(u64::MAX);
        // SAFETY: the fence belongs to this device and is alive (owned by the caller).
        let done = unsafe {
            self.device.get_fence_status(fence) == Ok(true)
                || self.device.wait_for_fences(&[fence], true, nanos) == Ok(())
        };
        if !done {
            self.abandon();
        }
        done
    }

    /// Records that GPU work was given up on (a fence wait timed out and the grace period
    /// passed): the device may still be using memory, pipelines and command buffers, so from now
    /// on they are leaked instead of destroyed ([`Context::is_abandoned`]), and dropping the
    /// context destroys nothing and waits for nothing. The process is expected to exit soon.
    pub fn abandon(&self) {
        self.abandoned.store(true, Ordering::SeqCst);
    }

    /// Whether [`Context::abandon`] was called: owners of device objects leak them instead of
    /// destroying them, since the GPU may still use them.
    #[must_use]
    pub fn is_abandoned(&self) -> bool {
        self.abandoned.load(Ordering::SeqCst)
    }

    /// Validation findings so far (zero when validation is off).
    #[must_use]
    pub fn validation(&self) -> &ValidationCounters {
        &self.counters
    }

    /// Whether validation (and so the debug messenger) is on.
    #[must_use]
    pub fn validation_enabled(&self) -> bool {
        self.debug.is_some()
    }

    /// Gives `handle` a debug name (shown by validation, RenderDoc, Nsight). No-op without
    /// debug utils.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(debug) = &self.debug_device else {
            return;
        };
        let Ok(cname) = std::ffi::CString::new(name.replace('\0', " ")) else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&cname);
        // SAFETY: the handle belongs to this device; naming failure is harmless and ignored.
        let _ = unsafe { debug.set_debug_utils_object_name(&info) };
    }

    /// Opens a debug label region on `cmd`.
    pub fn begin_label(&self, cmd: vk::CommandBuffer, name: &str) {
        let Some(debug) = &self.debug_device else {
            return;
        };
        let Ok(cname) = std::ffi::CString::new(name.replace('\0', " ")) else {
            return;
        };
        let label = vk::DebugUtilsLabelEXT::default().label_name(&cname);
        // SAFETY: cmd is recording on this device.
        unsafe { debug.cmd_begin_debug_utils_label(cmd, &label) };
    }

    /// Closes the innermost debug label region on `cmd`.
    pub fn end_label(&self, cmd: vk::CommandBuffer) {
        let Some(debug) = &self.debug_device else {
            return;
        };
        // SAFETY: paired with begin_label on the same command buffer.
        unsafe { debug.cmd_end_debug_utils_label(cmd) };
    }

    /// Checks a storage-buffer binding size against `maxStorageBufferRange`.
    ///
    /// # Errors
    /// [`VkError::Limit`] when `bytes` exceeds the limit.
    pub fn check_storage_range(&self, what: &str, bytes: u64) -> Result<()> {
        if bytes > self.info.max_storage_buffer_range {
            return Err(VkError::Limit {
                what: what.to_string(),
                value: bytes,
                limit: self.info.max_storage_buffer_range,
                limit_name: "maxStorageBufferRange",
            });
        }
        Ok(())
    }

    /// Checks one allocation against `maxMemoryAllocationSize` and the device-local heap.
    ///
    /// # Errors
    /// [`VkError::Limit`] naming the limit that `bytes` exceeds.
    pub fn check_allocation(&self, what: &str, bytes: u64) -> Result<()> {
        let checks = [
            (
                self.info.max_memory_allocation_size,
                "maxMemoryAllocationSize",
            ),
            (self.info.device_local_heap, "device-local heap size"),
        ];
        for (limit, limit_name) in checks {
            if limit > 0 && bytes > limit {
                return Err(VkError::Limit {
                    what: what.to_string(),
                    value: bytes,
                    limit,
                    limit_name,
                });
            }
        }
        Ok(())
    }

    /// Checks a dispatch's workgroup counts against `maxComputeWorkGroupCount`.
    ///
    /// # Errors
    /// [`VkError::Limit`] for the first dimension over the limit.
    pub fn check_dispatch(&self, what: &str, groups: [u32; 3]) -> Result<()> {
        for (axis, (&g, &limit)) in groups
            .iter()
            .zip(&self.info.max_compute_work_group_count)
            .enumerate()
        {
            if g > limit {
                return Err(VkError::Limit {
                    what: format!("{what} (workgroups along axis {axis})"),
                    value: u64::from(g),
                    limit: u64::from(limit),
                    limit_name: "maxComputeWorkGroupCount",
                });
            }
        }
        Ok(())
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        if self.is_abandoned() {
            // Work may still run on the device (a timed-out or hung submission): destroying
            // anything, or waiting for the device, could block forever or free memory in use.
            // Everything is leaked; the messenger keeps its counters (the box is leaked too).
            Box::leak(std::mem::take(&mut self.counters));
            return;
        }
        // SAFETY: destruction in reverse order of creation after the device is idle; every
        // object created from the device is owned by a value that borrows this context, so
        // none outlives it.
        unsafe {
            let _ = self.device.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_command_pool(self.command_pool, None);
            self.device.destroy_device(None);
            if let Some((loader, messenger)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// Objects made so far by [`Context::new`], destroyed in reverse order if it fails midway.
#[derive(Default)]
struct Partial {
    instance: Option<ash::Instance>,
    messenger: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    device: Option<ash::Device>,
    pool: Option<vk::CommandPool>,
}

impl Partial {
    /// Forgets the handles (ownership passes to the finished [`Context`]).
    fn defuse(&mut self) {
        self.instance = None;
        self.messenger = None;
        self.device = None;
        self.pool = None;
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        // SAFETY: each handle was created by the matching object and nothing else uses it.
        unsafe {
            if let (Some(device), Some(pool)) = (&self.device, self.pool) {
                device.destroy_command_pool(pool, None);
            }
            if let Some(device) = &self.device {
                device.destroy_device(None);
            }
            if let Some((loader, messenger)) = self.messenger.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            if let Some(instance) = &self.instance {
                instance.destroy_instance(None);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config_variable(r: Result<impl std::fmt::Debug>) -> &'static str {
        match r {
            Err(VkError::Config { variable, .. }) => variable,
            other => panic!("expected a configuration error, got {other:?}"),
        }
    }

    #[test]
    fn timeouts_are_finite_positive_and_at_most_a_day() {
        assert_eq!(parse_timeout("0.001").unwrap(), Duration::from_millis(1));
        assert_eq!(parse_timeout(" 60 ").unwrap(), Duration::from_secs(60));
        assert_eq!(parse_timeout("86400").unwrap(), Duration::from_secs(86_400));
        // 1e30 made Duration::from_secs_f64 panic before; 1e-12 s rounds to a zero Duration.
        for bad in [
            "1e30", "86400.5", "0", "-1", "nan", "inf", "-inf", "1e-12", "", "ten", "1s",
        ] {
            assert_eq!(
                config_variable(parse_timeout(bad)),
                "IMSYNTH_TIMEOUT_S",
                "{bad}"
            );
        }
    }

    #[test]
    fn validation_values_parse_or_name_the_variable() {
        assert_eq!(parse_validation("gpu").unwrap(), Validation::GpuAssisted);
        assert_eq!(parse_validation("Sync").unwrap(), Validation::Sync);
        assert_eq!(parse_validation("1").unwrap(), Validation::Standard);
        assert_eq!(parse_validation("0").unwrap(), Validation::Off);
        let e = parse_validation("bogus").unwrap_err();
        assert!(
            e.to_string().contains("IMSYNTH_VALIDATION") && e.to_string().contains("sync"),
            "{e}"
        );
        assert_eq!(config_variable(parse_validation("2")), "IMSYNTH_VALIDATION");
    }

    #[test]
    fn missing_drivers_are_no_driver_other_failures_stay_calls() {
        for r in [
            vk::Result::ERROR_INCOMPATIBLE_DRIVER,
            vk::Result::ERROR_INITIALIZATION_FAILED,
            vk::Result::ERROR_LAYER_NOT_PRESENT,
            vk::Result::ERROR_EXTENSION_NOT_PRESENT,
            vk::Result::ERROR_FEATURE_NOT_PRESENT,
            vk::Result::ERROR_DEVICE_LOST,
        ] {
            assert!(
                matches!(
                    VkError::driver_call("vkCreateInstance", r),
                    VkError::NoDriver { .. }
                ),
                "{r:?}"
            );
        }
        assert!(matches!(
            VkError::driver_call("vkCreateDevice", vk::Result::ERROR_OUT_OF_HOST_MEMORY),
            VkError::Call { .. }
        ));
    }
}
