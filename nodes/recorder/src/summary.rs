//! The run summary: rms values after the settling time, counts and events.

use serde::{Deserialize, Serialize};

/// rms values at one carbody point.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PointStats {
    /// rms vertical acceleration [m/s^2].
    pub rms_acc_vertical: f64,
    /// rms lateral acceleration [m/s^2].
    pub rms_acc_lateral: f64,
    /// rms vertical displacement [m].
    pub rms_disp_vertical: f64,
    /// rms lateral displacement [m].
    pub rms_disp_lateral: f64,
    /// Peak |vertical acceleration| [m/s^2].
    pub peak_acc_vertical: f64,
}

/// A detected gap in one input.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gap {
    /// First tick without (fresh) input.
    pub from_tick: u64,
    /// Ticks without it.
    pub ticks: u64,
}

/// One contiguous interval in which the damper node applied its fail-safe command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// First tick [-].
    pub from_tick: u64,
    /// Last tick [-].
    pub to_tick: u64,
    /// Start [s].
    pub from_s: f64,
    /// End [s].
    pub to_s: f64,
}

/// Summary of one run (`summary.json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Software version that wrote it.
    pub version: String,
    /// Ticks recorded.
    pub ticks_recorded: u64,
    /// Tick length [s].
    pub dt: f64,
    /// Settling time discarded before the statistics [s].
    pub settle_s: f64,
    /// Statistics at the CG, above the front bogie and above the rear bogie.
    pub points: [PointStats; 3],
    /// Gaps per input port.
    pub gaps: std::collections::BTreeMap<String, Vec<Gap>>,
    /// Ticks with a stale (held) input.
    pub stale_ticks: u64,
    /// Fail-safe intervals reported by the damper node's status bits.
    pub failsafe: Vec<Interval>,
    /// Ticks in fail-safe.
    pub failsafe_ticks: u64,
    /// Controllers that were active, with the first tick of each.
    pub active_controllers: Vec<(String, u64)>,
    /// Events received from every node.
    pub events: Vec<serde_json::Value>,
    /// Run metadata from the launcher (launch file, seed, speed, ...).
    pub meta: serde_json::Value,
}
