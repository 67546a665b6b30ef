//! `imsynth devices`: every Vulkan physical device with its driver and the limits imsynth
//! depends on (DESIGN §6: storage buffer range, allocation size, heap, dispatch size,
//! timestamps, 64-bit buffer atomics).

use imsynth_vk::{list_devices, DeviceInfo, VkError};

use imsynth_scene::Error;

/// `bytes` with a binary unit, e.g. `2147483648 (2.0 GiB)`.
fn size(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{bytes} ({value:.1} {})", UNITS[unit])
}

/// The lines describing one device.
fn describe(d: &DeviceInfo) -> String {
    let [x, y, z] = d.max_compute_work_group_count;
    let atomics = if d.buffer_int64_atomics {
        "yes"
    } else {
        "NO (required)"
    };
    format!(
        "{}: {}\n    type: {}; driver: {}; Vulkan {}\n    maxStorageBufferRange: {}\n    \
         maxMemoryAllocationSize: {}\n    largest device-local heap: {}\n    \
         maxComputeWorkGroupCount: [{x}, {y}, {z}]\n    timestampPeriod: {} ns\n    \
         shaderBufferInt64Atomics: {atomics}",
        d.index,
        d.name,
        d.kind,
        d.driver,
        d.api_version,
        size(d.max_storage_buffer_range),
        size(d.max_memory_allocation_size),
        size(d.device_local_heap),
        d.timestamp_period_ns,
    )
}

/// Runs `imsynth devices`.
///
/// # Errors
/// No Vulkan loader, or no device at all (exit 69).
pub fn devices() -> Result<(), Error> {
    let list = list_devices()?;
    if list.is_empty() {
        return Err(VkError::NoDevice(
            "the loader reports no physical device (install mesa-vulkan-drivers for lavapipe)"
                .into(),
        )
        .into());
    }
    for d in &list {
        println!("{}", describe(d));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::size;

    #[test]
    fn sizes_print_bytes_and_binary_units() {
        assert_eq!(size(512), "512 (512.0 B)");
        assert_eq!(size(1 << 31), "2147483648 (2.0 GiB)");
    }
}
