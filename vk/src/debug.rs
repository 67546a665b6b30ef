//! The debug messenger: logs every message by severity to stderr and counts the
//! VALIDATION-type warnings and errors so tests can assert there were none (DESIGN §6).
//!
//! It never panics across FFI (`catch_unwind`) and returns early while the thread panics.
//! GENERAL-type messages are not counted: lavapipe prints ERROR-level GENERAL messages about
//! itself (e.g. "not a conformant Vulkan implementation"), which are no validation findings.

use ash::vk;
use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// Counts of validation findings, shared with the messenger callback.
#[derive(Debug, Default)]
pub struct ValidationCounters {
    errors: AtomicU64,
    warnings: AtomicU64,
    first: Mutex<Option<String>>,
}

impl ValidationCounters {
    /// Number of VALIDATION or PERFORMANCE messages of severity ERROR so far.
    #[must_use]
    pub fn errors(&self) -> u64 {
        self.errors.load(Ordering::SeqCst)
    }

    /// Number of VALIDATION or PERFORMANCE messages of severity WARNING so far.
    #[must_use]
    pub fn warnings(&self) -> u64 {
        self.warnings.load(Ordering::SeqCst)
    }

    /// The first counted message, if any, for error reports.
    #[must_use]
    pub fn first_message(&self) -> Option<String> {
        self.first.lock().ok().and_then(|g| g.clone())
    }

    fn record(&self, severity: vk::DebugUtilsMessageSeverityFlagsEXT, text: &str) {
        if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            self.errors.fetch_add(1, Ordering::SeqCst);
        } else {
            self.warnings.fetch_add(1, Ordering::SeqCst);
        }
        if let Ok(mut first) = self.first.lock() {
            first.get_or_insert_with(|| text.to_string());
        }
    }
}

/// Debug-utils callback. `user_data` points at the context's [`ValidationCounters`].
///
/// # Safety
/// Called by the Vulkan loader with valid pointers for the duration of the call.
pub(crate) unsafe extern "system" fn messenger_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    if std::thread::panicking() {
        return vk::FALSE;
    }
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the loader passes a valid callback-data pointer (or null) for this call.
        let message = unsafe { data.as_ref() }
            .and_then(|d| (!d.p_message.is_null()).then_some(d.p_message))
            // SAFETY: p_message is a NUL-terminated string owned by the layer for this call.
            .map(|p| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
            .unwrap_or_default();
        let counted = types.intersects(
            vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        ) && severity.intersects(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        );
        if counted {
            // SAFETY: user_data is the Box<ValidationCounters> the context keeps alive until
            // after it destroys the messenger.
            if let Some(counters) = unsafe { (user_data as *const ValidationCounters).as_ref() } {
                counters.record(severity, &message);
            }
            eprintln!("[vulkan {severity:?} {types:?}] {message}");
        } else if std::env::var_os("IMSYNTH_VK_VERBOSE").is_some() {
            eprintln!("[vulkan {severity:?} {types:?}] {message}");
        }
    });
    vk::FALSE
}
