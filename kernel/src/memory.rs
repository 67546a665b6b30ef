//! The host memory budget (issue 11 item 5): the one rule by which a request too large for the
//! machine is refused with the figure it needs, instead of aborting half-way through an
//! allocation.
//!
//! Every allocation-heavy path estimates, from its parameters alone and before allocating,
//! the bytes it will hold at its peak, and calls [`check`]: primitive and surface meshes
//! ([`crate::mesh::check_mesh_memory`]), terrain, images ([`crate::image::Image::filled`]),
//! and in the scene library the render command's framebuffer and writers and every input file
//! read. Sizes are `u128` so no estimate can overflow (`u32::MAX^2` times a few dozen bytes
//! fits easily).
//!
//! The budget is process-wide: [`u64::MAX`] (no limit) until [`set_budget`] is called, which
//! the `imsynth` command line does at start from `IMSYNTH_MEMORY_BUDGET` or the machine's
//! available memory (`imsynth_scene::memory`, docs/cli.md). The kernel reads no environment
//! and no files.

use std::sync::atomic::{AtomicU64, Ordering};

/// The budget in bytes; `u64::MAX` when none was set.
static BUDGET: AtomicU64 = AtomicU64::new(u64::MAX);

/// Sets the process's host memory budget in bytes.
pub fn set_budget(bytes: u64) {
    BUDGET.store(bytes, Ordering::Relaxed);
}

/// The process's host memory budget in bytes (`u64::MAX`: none set).
#[must_use]
pub fn budget() -> u64 {
    BUDGET.load(Ordering::Relaxed)
}

/// A request whose estimated host memory exceeds the budget.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "{what} needs {needed} bytes ({}) of host memory, over the budget of {budget} bytes ({}; \
     IMSYNTH_MEMORY_BUDGET sets it)",
    human(*needed),
    human(u128::from(*budget))
)]
pub struct MemoryError {
    /// What was asked, with its size (`"a sphere mesh of 1000000 vertices"`).
    pub what: String,
    /// The estimated peak bytes.
    pub needed: u128,
    /// The budget in bytes.
    pub budget: u64,
}

/// `bytes` in binary units with one decimal (`1.5 GiB`), for messages.
#[must_use]
pub fn human(bytes: u128) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut value = bytes as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// Refuses `needed` bytes for `what` over `budget`.
///
/// # Errors
/// [`MemoryError`] when `needed > budget`; `what` is only formatted then.
pub fn check_within(
    what: impl FnOnce() -> String,
    needed: u128,
    budget: u64,
) -> Result<(), MemoryError> {
    if needed <= u128::from(budget) {
        Ok(())
    } else {
        Err(MemoryError {
            what: what(),
            needed,
            budget,
        })
    }
}

/// Refuses `needed` bytes for `what` over the process's [`budget`].
///
/// # Errors
/// As [`check_within`].
pub fn check(what: impl FnOnce() -> String, needed: u128) -> Result<(), MemoryError> {
    check_within(what, needed, budget())
}

/// The bytes of `count` items of `T` (`count * size_of::<T>()`, exact in `u128`).
#[must_use]
pub fn bytes_of<T>(count: u128) -> u128 {
    count * std::mem::size_of::<T>() as u128
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_refuses_only_above_the_budget_and_names_both_figures() {
        assert_eq!(check_within(|| unreachable!(), 100, 100), Ok(()));
        let e = check_within(|| "a 16384x16384 render".into(), 101, 100).unwrap_err();
        assert_eq!(
            e,
            MemoryError {
                what: "a 16384x16384 render".into(),
                needed: 101,
                budget: 100
            }
        );
        assert_eq!(
            e.to_string(),
            "a 16384x16384 render needs 101 bytes (101 B) of host memory, over the budget of \
             100 bytes (100 B; IMSYNTH_MEMORY_BUDGET sets it)"
        );
        // u32::MAX squared times 64 bytes does not overflow the estimate.
        let huge = bytes_of::<[u64; 8]>(u128::from(u32::MAX) * u128::from(u32::MAX));
        assert_eq!(huge, (u128::from(u32::MAX).pow(2)) * 64);
        assert!(check_within(String::new, huge, u64::MAX).is_err());
    }

    #[test]
    fn human_sizes() {
        assert_eq!(human(0), "0 B");
        assert_eq!(human(1536), "1.5 KiB");
        assert_eq!(human(19 << 30), "19.0 GiB");
        assert_eq!(
            human(u128::MAX),
            format!("{:.1} EiB", u128::MAX as f64 / 2f64.powi(60))
        );
    }
}
