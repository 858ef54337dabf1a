//! CPU time the hypervisor took from this machine (`steal` in `/proc/stat`): on a virtual
//! machine the host can stop every vCPU for milliseconds at a time, and a realtime run's
//! deadline misses then come from the host, not from the run. The launcher reports the
//! steal during a realtime run beside the nodes' misses (README, Benchmarks, shows how
//! closely they follow each other on our machine).

/// Steal time of all CPUs so far [ms], or `None` where `/proc/stat` has no steal column
/// (not Linux, or a kernel too old).
pub fn total_ms() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    // SAFETY: sysconf only reads a configuration value.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    parse_ms(&stat, if hz > 0 { hz as f64 } else { 100.0 })
}

/// The steal column of `/proc/stat`'s `cpu` line (the 8th number, in clock ticks of
/// `hz` per second) in milliseconds.
fn parse_ms(stat: &str, hz: f64) -> Option<f64> {
    let line = stat.lines().find(|l| l.starts_with("cpu "))?;
    let ticks: u64 = line.split_whitespace().nth(8)?.parse().ok()?;
    Some(ticks as f64 * 1e3 / hz)
}

/// Steal between two readings of [`total_ms`] [ms].
pub fn since(start: Option<f64>) -> Option<f64> {
    Some(total_ms()? - start?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_steal_column_is_read_in_milliseconds() {
        let stat = "cpu  4660450 254255 686095 1802255 13192 0 35277 18153 0 0\n\
                    cpu0 2330225 127127 343047 901127 6596 0 17638 9076 0 0\n";
        assert_eq!(parse_ms(stat, 100.0), Some(181_530.0));
        assert_eq!(parse_ms(stat, 250.0), Some(72_612.0));
        // A kernel without the column, or no aggregate line: nothing to report.
        assert_eq!(parse_ms("cpu  1 2 3 4 5 6 7\n", 100.0), None);
        assert_eq!(parse_ms("cpu0 1 2 3 4 5 6 7 8\n", 100.0), None);
    }

    #[test]
    fn this_machine_reports_a_steal_that_does_not_go_back() {
        let (a, b) = (total_ms(), total_ms());
        if let (Some(a), Some(b)) = (a, b) {
            assert!(b >= a && a >= 0.0, "{a} then {b}");
        }
    }
}
