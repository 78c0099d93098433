//! Memory bounds: what a run would record is estimated from its configuration and checked
//! against the machine's memory before anything is allocated, so a configuration that would
//! record gigabytes is refused with the figure and the limit instead of aborting in the
//! allocator.

/// The memory available to a new allocation, bytes: `MemAvailable` of `/proc/meminfo` (Linux).
/// `None` where it cannot be read (no check is then made).
pub fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// The most one run may record, bytes: half the available memory (the rest is for the copies
/// the tables and figures make), or `None` if unknown.
pub fn limit_bytes() -> Option<u64> {
    available_bytes().map(|b| b / 2)
}

/// Bytes as a figure with a unit (`12.8 GB`).
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}

/// `Ok` if `bytes` (what `what` would record) fits under [`limit_bytes`]; the message names the
/// estimate and the limit.
pub fn fits(what: &str, bytes: u64) -> Result<(), String> {
    match limit_bytes() {
        Some(limit) if bytes > limit => Err(format!(
            "{what} would take {} of memory; the limit is {} (half of the {} available): \
             shorten the duration or lengthen the time step",
            human(bytes),
            human(limit),
            human(limit.saturating_mul(2))
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_recording_does_not_fit() {
        if available_bytes().is_some() {
            assert!(fits("x", u64::MAX).unwrap_err().contains("limit"));
            assert!(fits("x", 1000).is_ok());
        }
        assert_eq!(human(12_800_000_000), "12.8 GB");
    }
}
