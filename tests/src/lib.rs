//! Shared helpers for the cross-crate tests: a GPU context with validation on that fails loudly
//! when no Vulkan device exists, and the zero-validation-messages assertion.

use imsynth_vk::{Context, ContextOptions, Validation};

/// Creates a context with `validation` (never `Off`: tests always validate). Honours
/// `IMSYNTH_DEVICE`. Panics with the reason when no device is usable: a GPU test must never
/// pass quietly without one.
#[must_use]
pub fn gpu_context_with(validation: Validation) -> Context {
    assert_ne!(validation, Validation::Off, "tests always run with validation");
    let options = ContextOptions {
        validation,
        device: std::env::var("IMSYNTH_DEVICE").ok().filter(|s| !s.is_empty()),
        ..ContextOptions::default()
    };
    match Context::new(&options) {
        Ok(ctx) => ctx,
        Err(e) => panic!("GPU test needs a Vulkan device with validation layers (run tools/setup.sh): {e}"),
    }
}

/// A context with the standard validation layer.
#[must_use]
pub fn gpu_context() -> Context {
    gpu_context_with(Validation::Standard)
}

/// Fails when the validation layer reported any warning or error on `ctx`.
pub fn assert_no_validation_messages(ctx: &Context) {
    let v = ctx.validation();
    assert!(ctx.validation_enabled(), "validation must be on in tests");
    assert_eq!(
        (v.errors(), v.warnings()),
        (0, 0),
        "validation reported messages; first: {}",
        v.first_message().unwrap_or_default()
    );
}
