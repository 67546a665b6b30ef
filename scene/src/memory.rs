//! Where the host memory budget comes from (issue 11 item 5): `IMSYNTH_MEMORY_BUDGET` when
//! set, else the memory the machine has available (Linux: `MemAvailable` in `/proc/meminfo`),
//! else no limit. The rule itself and the estimates live in `imsynth_kernel::memory`; the
//! variable is documented in docs/cli.md ("Environment", "Limits").

use imsynth_kernel::framebuffer::BYTES_PER_PIXEL;
use imsynth_kernel::memory;

use crate::Error;

/// The variable that sets the budget.
pub const BUDGET_VARIABLE: &str = "IMSYNTH_MEMORY_BUDGET";

/// Parses an `IMSYNTH_MEMORY_BUDGET` value: a whole number of bytes, at least 1, with an
/// optional suffix `K`, `M`, `G` or `T` (powers of 1024, either case; `KiB`.. also accepted).
///
/// # Errors
/// [`Error::Request`] (exit 2) naming the variable, the value and what is accepted.
pub fn parse_budget(value: &str) -> Result<u64, Error> {
    let text = value.trim();
    let digits = text
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(text.len());
    let (number, suffix) = text.split_at(digits);
    let shift = match suffix.to_ascii_lowercase().as_str() {
        "" | "b" => Some(0),
        "k" | "kib" => Some(10),
        "m" | "mib" => Some(20),
        "g" | "gib" => Some(30),
        "t" | "tib" => Some(40),
        _ => None,
    };
    shift
        .zip(number.parse::<u64>().ok())
        .and_then(|(shift, n)| n.checked_mul(1 << shift))
        .filter(|&bytes| bytes >= 1)
        .ok_or_else(|| {
            Error::Request(format!(
                "{BUDGET_VARIABLE}={value:?} is not accepted: a whole number of bytes, at least 1, \
                 with an optional K, M, G or T suffix (powers of 1024), below 2^64 bytes"
            ))
        })
}

/// `MemAvailable` of a `/proc/meminfo` text, in bytes.
#[must_use]
pub fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut words = line.split_whitespace().skip(1);
    let kib: u64 = words.next()?.parse().ok()?;
    (words.next() == Some("kB")).then_some(())?;
    kib.checked_mul(1024)
}

/// The budget: `IMSYNTH_MEMORY_BUDGET`, else `MemAvailable`, else `u64::MAX` (no limit: not
/// Linux, or no `/proc`).
///
/// # Errors
/// As [`parse_budget`] for a value that is not accepted (an empty value is not accepted
/// either).
pub fn budget_from_environment() -> Result<u64, Error> {
    match std::env::var_os(BUDGET_VARIABLE) {
        Some(value) => parse_budget(&value.to_string_lossy()),
        None => Ok(std::fs::read_to_string("/proc/meminfo")
            .ok()
            .and_then(|text| mem_available(&text))
            .unwrap_or(u64::MAX)),
    }
}

/// Sets the process's budget ([`memory::set_budget`]) from [`budget_from_environment`] and
/// returns it.
///
/// # Errors
/// As [`budget_from_environment`].
pub fn apply_budget_from_environment() -> Result<u64, Error> {
    let budget = budget_from_environment()?;
    memory::set_budget(budget);
    Ok(budget)
}

/// Host bytes a pixel of `imsynth render` needs at its peak: the framebuffer
/// ([`BYTES_PER_PIXEL`], 40) while the EXR is encoded (its channels copied, 40, and the file's
/// bytes, at most 40 with the offset table's share) and, with `--png`, the PNG preview (its RGBA
/// bytes and the file's, 8). The renderers' own working sets come before the writers and are
/// smaller (the CPU z-buffer's visibility buffer, 8; the GPU read-back, at most 72).
#[must_use]
pub const fn render_bytes_per_pixel(png: bool) -> u64 {
    BYTES_PER_PIXEL + 80 + if png { 8 } else { 0 }
}

/// Refuses a `width x height` render (with or without its PNG) whose
/// [`render_bytes_per_pixel`] estimate exceeds the budget, before anything is rendered.
///
/// # Errors
/// [`Error::Memory`] with the bytes needed and the budget.
pub fn check_render_memory(width: u32, height: u32, png: bool) -> Result<(), Error> {
    let pixels = u128::from(width) * u128::from(height);
    Ok(memory::check(
        || {
            format!(
                "a {width}x{height} render (framebuffer and EXR{} encoding)",
                if png { " and PNG" } else { "" }
            )
        },
        pixels * u128::from(render_bytes_per_pixel(png)),
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budget_values_parse_with_binary_suffixes() {
        assert_eq!(parse_budget("1").unwrap(), 1);
        assert_eq!(parse_budget(" 512 ").unwrap(), 512);
        assert_eq!(parse_budget("64K").unwrap(), 64 << 10);
        assert_eq!(parse_budget("3m").unwrap(), 3 << 20);
        assert_eq!(parse_budget("2GiB").unwrap(), 2 << 30);
        assert_eq!(parse_budget("1T").unwrap(), 1 << 40);
        for bad in [
            "",
            "0",
            "-1",
            "1.5G",
            "G",
            "12X",
            "1 G",
            "16777216T",
            "99999999999999999999",
        ] {
            let e = parse_budget(bad).unwrap_err();
            assert!(matches!(e, Error::Request(_)), "{bad}");
            assert!(
                e.to_string()
                    .starts_with(&format!("IMSYNTH_MEMORY_BUDGET={bad:?} is not accepted")),
                "{e}"
            );
        }
    }

    #[test]
    fn mem_available_reads_kib() {
        let text = "MemTotal:       16318412 kB\nMemFree:         1215932 kB\nMemAvailable:    9823544 kB\n";
        assert_eq!(mem_available(text), Some(9_823_544 * 1024));
        assert_eq!(mem_available("MemTotal: 1 kB\n"), None);
        assert_eq!(mem_available("MemAvailable: x kB\n"), None);
    }

    #[test]
    fn render_estimate_counts_framebuffer_and_writers() {
        // 16384 x 16384 (the largest side, docs/cli.md) with --png: 128 bytes a pixel, 32 GiB.
        assert_eq!(render_bytes_per_pixel(true), 128);
        assert_eq!(render_bytes_per_pixel(false), 120);
        let needed = 16384u128 * 16384 * 128;
        assert_eq!(needed, 32 << 30);
        assert!(memory::check_within(String::new, needed, u64::MAX).is_ok());
    }
}
