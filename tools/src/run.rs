//! What every command that runs a kernel shares: the stage spinner on stderr, the Vulkan
//! context on the chosen device, and the validation check after the work.

use std::time::Duration;

use imsynth_scene::Error;
use imsynth_vk::{Context, ContextOptions};
use indicatif::{ProgressBar, ProgressStyle};

/// The stage spinner on stderr.
pub struct Progress(ProgressBar);

impl Progress {
    /// A spinner ticking every 100 ms (drawn only when stderr is a terminal).
    #[must_use]
    pub fn new() -> Self {
        let bar = ProgressBar::new_spinner();
        if let Ok(style) = ProgressStyle::with_template("{spinner} [{elapsed}] {msg}") {
            bar.set_style(style);
        }
        bar.enable_steady_tick(Duration::from_millis(100));
        Self(bar)
    }

    /// Shows what is being done.
    pub fn stage(&self, message: String) {
        self.0.set_message(message);
    }

    /// Prints a line on stderr without garbling the spinner.
    pub fn note(&self, line: &str) {
        self.0.suspend(|| eprintln!("imsynth: {line}"));
    }

    /// Prints a line on stdout without garbling the spinner.
    pub fn println(&self, line: &str) {
        self.0.suspend(|| println!("{line}"));
    }
}

impl Default for Progress {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

/// A Vulkan context on `device` (index or name substring), else `IMSYNTH_DEVICE`, else the
/// best device; validation as `IMSYNTH_VALIDATION` says.
///
/// # Errors
/// A bad environment variable, no loader or device (69), a failed Vulkan call.
pub fn gpu_context(device: Option<&str>) -> Result<Context, Error> {
    let mut options = ContextOptions::from_env()?;
    if let Some(d) = device {
        options.device = Some(d.to_string());
    }
    Ok(Context::new(&options)?)
}

/// Fails (70) when the validation layer reported an error on `ctx`; reports warnings.
///
/// # Errors
/// A validation error.
pub fn check_validation(ctx: &Context, progress: &Progress) -> Result<(), Error> {
    let counters = ctx.validation();
    let first = || counters.first_message().unwrap_or_default();
    if counters.errors() > 0 {
        return Err(Error::Internal(format!(
            "the Vulkan validation layer reported {} error(s); first: {}",
            counters.errors(),
            first()
        )));
    }
    if counters.warnings() > 0 {
        progress.note(&format!(
            "warning: the Vulkan validation layer reported {} warning(s); first: {}",
            counters.warnings(),
            first()
        ));
    }
    Ok(())
}
