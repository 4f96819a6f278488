//! Memory of a process as Linux reports it in /proc/PID/status (0 where
//! there is no /proc): the storm's resident set, the fuzzer's peak.

/// Field `field` (`VmRSS`, `VmHWM`...) of process `pid` (`"self"` for this
/// one), KiB.
pub fn status_kib(pid: &str, field: &str) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    s.lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}
