//! The launch-file format (TOML).
//!
//! ```toml
//! [run]
//! name = "harmonic"      # run folder prefix
//! dt = 0.001             # tick [s]
//! duration = 20.0        # [s]
//! mode = "lockstep"      # or "realtime"
//! seed = 1
//! speed_kmh = 120.0
//!
//! [nodes.track]
//! kind = "track"
//! [nodes.track.config]
//! profile = "eq19"
//! amplitude = 0.01
//!
//! [nodes.plant]
//! kind = "plant"
//! inputs = { irregularity = "track/irregularity", force = "damper/force" }
//! ```

use railcosim_runtime::ClockMode;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `[run]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Name used as the run-folder prefix and in the summary.
    #[serde(default = "default_name")]
    pub name: String,
    /// Tick length [s] (the paper's step: 1 ms).
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Simulated duration [s].
    pub duration: f64,
    /// Clock mode.
    #[serde(default)]
    pub mode: ClockMode,
    /// Seed of every random process of the run.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Vehicle speed [km/h].
    pub speed_kmh: f64,
    /// Time discarded before statistics [s]; default: the track fade-in length at the run
    /// speed (0 for the bump).
    #[serde(default)]
    pub settle_s: Option<f64>,
    /// Lockstep watchdog [s]: a node that waits this long for an input ends the run with an
    /// error naming the node that stopped answering.
    #[serde(default = "default_watchdog")]
    pub watchdog_s: f64,
    /// `SCHED_FIFO` priority for realtime tick threads (needs root or CAP_SYS_NICE).
    #[serde(default)]
    pub rt_priority: Option<i32>,
    /// Realtime: how far behind the wall clock a control-path node may come back from a
    /// stall and still step the late ticks back to back instead of shedding them [s]
    /// (the realtime pacer's "Catch-up", docs/cosim-protocol.md §3); 0 sheds every tick
    /// whose release passed. Below the recorder's lag
    /// ([`railcosim_runtime::schedule::SINK_LAG_S`]), so that the caught-up ticks reach
    /// the recorder before it takes their row.
    #[serde(default = "default_catch_up")]
    pub catch_up_s: f64,
    /// Lockstep on one host: where the hot-path messages travel (`"auto"`, the default:
    /// `"shared-memory"` where it can carry the run, rings in shared files beside Zenoh,
    /// docs/cosim-protocol.md §5; else `"zenoh"`).
    #[serde(default)]
    pub data_plane: DataPlane,
    /// Reference suspension run in-process after the run, on the same track and seed, for
    /// the PRI table (`baseline = "passive"`; see [`crate::baseline`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline: Option<Baseline>,
}

/// `[run] data_plane`: how a run on one host moves its hot-path messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DataPlane {
    /// Shared memory where it can carry the run (every node started by this launcher, one
    /// command publisher, no `--respawn`), Zenoh otherwise.
    #[default]
    Auto,
    /// Zenoh publications only.
    Zenoh,
    /// Also a ring per output port in shared memory, which the nodes of the run read
    /// instead of subscribing ([`railcosim_runtime::plane`]); Zenoh still carries the
    /// outputs for monitors and everything else. A run it cannot carry is refused.
    SharedMemory,
}

/// The reference suspension of `[run] baseline`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Baseline {
    /// The passive secondary vertical dampers (`model = "passive"` in every damper node,
    /// `strategy = "passive"` in every controller node).
    Passive,
    /// No baseline (`--set run.baseline=none` switches off the one a file names).
    None,
}

impl Baseline {
    /// Name as written in a launch file.
    pub fn name(self) -> &'static str {
        match self {
            Baseline::Passive => "passive",
            Baseline::None => "none",
        }
    }
}

fn default_name() -> String {
    "run".into()
}
fn default_dt() -> f64 {
    1e-3
}
fn default_seed() -> u64 {
    1
}
fn default_watchdog() -> f64 {
    5.0
}
fn default_catch_up() -> f64 {
    railcosim_runtime::schedule::CONTROL_CATCH_UP_S
}

impl RunSection {
    /// Speed V [m/s].
    pub fn speed_mps(&self) -> f64 {
        self.speed_kmh / 3.6
    }
}

/// One `[nodes.<name>]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSection {
    /// Node kind.
    pub kind: String,
    /// Input port -> `node/port` of the output feeding it.
    #[serde(default)]
    pub inputs: BTreeMap<String, String>,
    /// Kind-specific configuration.
    #[serde(default)]
    pub config: toml::Table,
}

/// A whole launch file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaunchFile {
    /// Run parameters.
    pub run: RunSection,
    /// Nodes by name (the name is also the node's sender id).
    pub nodes: BTreeMap<String, NodeSection>,
    /// Identities beyond the nodes on the run's router (monitors, admins, foreign
    /// controllers): see [`crate::acl`].
    #[serde(default, skip_serializing_if = "crate::acl::AccessSection::is_empty")]
    pub access: crate::acl::AccessSection,
}
