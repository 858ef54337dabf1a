//! Realtime monitoring of one node: release jitter in a histogram (O(1) memory whatever the
//! run's length), deadline misses and shed ticks, written into the [`DoneReport`].

use super::DoneReport;
use hdrhistogram::Histogram;
use std::time::Duration;

/// Release-jitter statistics [us].
///
/// An HDR histogram with 3 significant digits over 1 us .. 1 h: a few tens of kB whatever
/// the run's length (a `Vec` of every tick's jitter grew by 4 bytes a tick, 14 MB an hour),
/// percentiles within 0.1 %, and the largest value and its tick kept exactly.
pub struct Jitter {
    hist: Histogram<u64>,
    max_us: u64,
    max_tick: u64,
}

/// Largest jitter the histogram resolves [us]; larger values are clamped to it.
const JITTER_HIGH_US: u64 = 3_600_000_000;

impl Default for Jitter {
    fn default() -> Self {
        Self {
            // 1..=JITTER_HIGH_US with 3 digits is a valid range: `new_with_bounds` only
            // fails for low = 0, high < 2 low or digits > 5.
            hist: Histogram::new_with_bounds(1, JITTER_HIGH_US, 3).expect("valid histogram bounds"),
            max_us: 0,
            max_tick: 0,
        }
    }
}

impl Jitter {
    /// Notes the release jitter of tick `tick`.
    pub fn record(&mut self, tick: u64, late: Duration) {
        let us = (late.as_micros() as u64).min(JITTER_HIGH_US);
        self.hist.saturating_record(us);
        if us > self.max_us || self.hist.len() == 1 {
            self.max_us = us;
            self.max_tick = tick;
        }
    }

    /// Ticks recorded.
    pub fn len(&self) -> u64 {
        self.hist.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.hist.is_empty()
    }

    /// Percentile `q` (0..=100) [us] (0 when empty).
    pub fn percentile_us(&self, q: f64) -> u32 {
        if self.hist.is_empty() {
            return 0;
        }
        self.hist.value_at_percentile(q).min(u32::MAX as u64) as u32
    }

    /// Writes p50 / p99 / p99.9 / max and the tick of the max into `report`.
    pub fn write(&self, report: &mut DoneReport) {
        report.jitter_p50_us = self.percentile_us(50.0);
        report.jitter_p99_us = self.percentile_us(99.0);
        report.jitter_p999_us = self.percentile_us(99.9);
        report.jitter_max_us = self.max_us.min(u32::MAX as u64) as u32;
        report.jitter_max_tick = self.max_tick;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_set() {
        let mut j = Jitter::default();
        // 1000 ticks: 0..=989 us at 10 us, ten outliers at 5 ms .. 9.5 ms.
        for k in 0..990u64 {
            j.record(k + 1, Duration::from_micros(k % 100));
        }
        for i in 0..10u64 {
            j.record(991 + i, Duration::from_micros(5000 + 500 * i));
        }
        let mut r = DoneReport::default();
        j.write(&mut r);
        assert_eq!(j.len(), 1000);
        assert!((49..=50).contains(&r.jitter_p50_us), "{}", r.jitter_p50_us);
        assert!((98..=99).contains(&r.jitter_p99_us), "{}", r.jitter_p99_us);
        // p99.9 falls among the two largest outliers (9000 or 9500 us within the
        // histogram's 0.1 % resolution), not in the bulk.
        assert!(
            (8990..=9510).contains(&r.jitter_p999_us),
            "{}",
            r.jitter_p999_us
        );
        assert_eq!(r.jitter_max_us, 9500);
        assert_eq!(r.jitter_max_tick, 1000);
    }

    #[test]
    fn empty_reports_zero() {
        let mut r = DoneReport::default();
        Jitter::default().write(&mut r);
        assert_eq!(
            (r.jitter_p50_us, r.jitter_p99_us, r.jitter_max_us),
            (0, 0, 0)
        );
    }

    #[test]
    fn memory_does_not_grow_with_ticks() {
        let mut j = Jitter::default();
        let before = j.hist.distinct_values();
        for k in 0..1_000_000u64 {
            j.record(k, Duration::from_micros(k % 2000));
        }
        assert_eq!(j.hist.distinct_values(), before);
        assert_eq!(j.len(), 1_000_000);
    }
}
