//! The memory a command may allocate for results sized by its input (a workspace grid),
//! checked against an estimate before anything is allocated.
//!
//! The limit is the memory the system says is available (`MemAvailable` in
//! `/proc/meminfo`), or the process's address-space limit (`ulimit -v`, in
//! `/proc/self/limits`) when that is lower; where neither can be read (not Linux),
//! [`DEFAULT_LIMIT`]. An allocation that still fails (the estimate leaves out the
//! program's own memory) is an error of the library, not an abort.

use super::{CliError, CliResult};

/// The limit where the system does not say (bytes): 4 GiB.
pub const DEFAULT_LIMIT: u64 = 4 << 30;

/// The memory limit (bytes) and where it comes from.
pub fn limit() -> (u64, &'static str) {
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|text| {
        let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kib.saturating_mul(1024))
    });
    let address_space = std::fs::read_to_string("/proc/self/limits").ok().and_then(|text| {
        let line = text.lines().find(|l| l.starts_with("Max address space"))?;
        // "Max address space  <soft> <hard> bytes": the soft limit, or "unlimited".
        line.trim_start_matches("Max address space").split_whitespace().next()?.parse().ok()
    });
    match (available, address_space) {
        (_, Some(a)) if available.is_none_or(|m| a < m) => {
            (a, "the address-space limit, ulimit -v")
        }
        (Some(m), _) => (m, "the memory available, MemAvailable in /proc/meminfo"),
        _ => (DEFAULT_LIMIT, "the default where the system does not say"),
    }
}

/// Refuses `what` when its estimate `bytes` exceeds the [`limit`].
///
/// # Errors
/// [`CliError::Memory`] with the estimate and the limit.
pub fn check(what: &'static str, bytes: u64) -> CliResult<()> {
    let (limit, limit_source) = limit();
    if bytes > limit {
        return Err(CliError::Memory { what, bytes, limit, limit_source });
    }
    Ok(())
}
