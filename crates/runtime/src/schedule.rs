//! Run timing shared by every mode.

use serde::{Deserialize, Serialize};

/// How the tick loop is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ClockMode {
    /// A node steps as soon as it holds every input of k-1: deterministic, nothing dropped,
    /// as fast as the slowest node.
    #[default]
    Lockstep,
    /// Every node steps at absolute deadlines t0 + k dt; late inputs are held (zero-order
    /// hold) and counted as stale; deadline misses are counted.
    Realtime,
}

impl ClockMode {
    /// Name as written in launch files.
    pub fn name(self) -> &'static str {
        match self {
            ClockMode::Lockstep => "lockstep",
            ClockMode::Realtime => "realtime",
        }
    }
}

/// Tick length and end of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunClock {
    /// Tick length [s].
    pub dt: f64,
    /// Last tick stepped; ticks 0 (init) ..= end_tick are produced.
    pub end_tick: u64,
}

impl RunClock {
    /// Clock for `duration` seconds at tick `dt` (rounded to whole ticks).
    pub fn new(dt: f64, duration: f64) -> Self {
        Self {
            dt,
            end_tick: (duration / dt).round().max(0.0) as u64,
        }
    }
}

/// How far behind the others the realtime recorder (a sink) runs [s]
/// (`shell::pace::sink_lag_ticks`).
pub const SINK_LAG_S: f64 = 0.050;

/// Default catch-up window of a control-path node (`run.catch_up_s`) [s]: 30 ms. The
/// stalls of every node at once measured on the 2-core development VM lasted 2-8 ms on
/// the idle machine and up to 27 ms with other builds running (README, "Benchmarks");
/// catching up 30 ticks costs about 30 hops (~3 ms), and 30 ms stays inside the
/// recorder's [`SINK_LAG_S`].
pub const CONTROL_CATCH_UP_S: f64 = 0.030;
