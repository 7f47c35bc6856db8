//! What the operating system says about memory: the one place that reads
//! `/proc`, so the CLI, the library's default limit and xtask agree.

/// Total memory of the machine, bytes (`MemTotal` in `/proc/meminfo`);
/// `None` where it cannot be read.
pub fn total_memory_bytes() -> Option<u64> {
    let kib = proc_field("/proc/meminfo", "MemTotal:")?;
    (kib > 0).then(|| kib.saturating_mul(1024))
}

/// Memory available to new programs (`MemAvailable`), bytes; `None` where
/// it cannot be read.
pub fn available_memory_bytes() -> Option<u64> {
    proc_field("/proc/meminfo", "MemAvailable:").map(|kib| kib.saturating_mul(1024))
}

/// Peak resident memory of this process so far (`VmHWM`), bytes; `None`
/// where `/proc` is not available.
pub fn peak_rss_bytes() -> Option<u64> {
    proc_field("/proc/self/status", "VmHWM:").map(|kib| kib.saturating_mul(1024))
}

/// The memory limit of a run when none is given: three quarters of the
/// machine's memory, leaving room for the system and other programs; 8 GiB
/// where that cannot be read.
pub fn default_memory_limit() -> u64 {
    // Read once: a dataset run or the fuzzer asks per input.
    static BYTES: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *BYTES.get_or_init(|| total_memory_bytes().map_or(8 << 30, |b| b / 4 * 3))
}

/// The number after `key` in a `/proc` file of `key value kB` lines.
fn proc_field(path: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
