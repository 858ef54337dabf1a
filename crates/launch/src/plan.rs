//! A validated launch file: every check happens here, before anything is spawned.

use crate::error::{locate_bad_key, LaunchError};
use crate::file::{DataPlane, LaunchFile, RunSection};
use crate::kinds::NodeKind;
use crate::overrides;
use railcosim_msgs::{MsgKind, SenderId};
use railcosim_runtime::kind::ConfigError;
use railcosim_runtime::plane::RingSpec;
use railcosim_runtime::ClockMode;
use railcosim_track::node::ProfileConfig;
use std::path::Path;

/// Recorder options (`settle_s`, `window_s`, `sperling_classic`, `en12299_wb`, `iso_wb`,
/// `weighting`, `mcap`, `plots`, `linger_s`), defined by the recorder crate.
pub use railcosim_recorder::RecorderOptions;

/// Damper model and options (`[nodes.<damper>.config]`), defined by the damper crate.
pub use railcosim_damper::{DamperOptions, DamperOptionsFile};

/// A node's parsed configuration, one variant per registered kind.
pub use crate::kinds::NodeConfig;

/// One validated node.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedNode {
    /// Name (also its sender id).
    pub name: String,
    /// Kind.
    pub kind: NodeKind,
    /// Wired inputs: kind and source node.
    pub inputs: Vec<(MsgKind, String)>,
    /// Parsed configuration.
    pub config: NodeConfig,
}

impl PlannedNode {
    /// Sender id (validated in [`LaunchPlan::load`]).
    pub fn sender(&self) -> SenderId {
        SenderId::new(&self.name).unwrap_or_default()
    }
}

/// A launch file after overrides and validation.
#[derive(Debug, Clone, PartialEq)]
pub struct LaunchPlan {
    /// Path as given.
    pub file: String,
    /// The file after `--set` overrides, as TOML text (what node processes load).
    pub resolved_toml: String,
    /// Parsed file.
    pub launch: LaunchFile,
    /// Nodes in name order.
    pub nodes: Vec<PlannedNode>,
}

/// The planner's error for a config table that did not parse: the key inside `config`
/// (located in the table when serde lost the path), else the table itself.
fn config_error(file: &str, node: &str, table: &toml::Table, e: ConfigError) -> LaunchError {
    let key = e
        .key
        .or_else(|| locate_bad_key(table, &e.message))
        .map_or_else(|| "config".to_owned(), |k| format!("config.{k}"));
    LaunchError::node(file, node, Some(&key), e.message)
}

impl LaunchPlan {
    /// Reads `path`, applies `sets`, validates.
    pub fn load(path: &Path, sets: &[String]) -> Result<Self, LaunchError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| LaunchError::file(&file, format!("cannot read: {e}")))?;
        Self::from_text(&file, &text, sets)
    }

    /// Validates launch-file `text` (named `file` in errors).
    pub fn from_text(file: &str, text: &str, sets: &[String]) -> Result<Self, LaunchError> {
        let mut doc: toml::Table = toml::from_str(text)
            .map_err(|e| LaunchError::file(file, format!("not valid TOML: {e}")))?;
        for s in sets {
            overrides::apply(&mut doc, file, s)?;
        }
        let resolved_toml = toml::to_string(&doc)
            .map_err(|e| LaunchError::file(file, format!("cannot re-serialise: {e}")))?;
        let launch: LaunchFile = serde_path_to_error::deserialize(toml::Value::Table(doc.clone()))
            .map_err(|e| {
                let path = e.path().to_string();
                let msg = e.inner().to_string();
                let mut parts = path.splitn(3, '.');
                match (parts.next(), parts.next(), parts.next()) {
                    (Some("nodes"), Some(node), rest) => LaunchError::node(file, node, rest, msg),
                    _ => LaunchError {
                        file: file.to_owned(),
                        node: None,
                        key: (path != ".").then_some(path),
                        message: msg,
                    },
                }
            })?;
        check_run(file, &launch.run)?;
        if launch.nodes.is_empty() {
            return Err(LaunchError::file(
                file,
                "no [nodes.*] table: a run needs at least one node",
            ));
        }
        let mut nodes = Vec::new();
        for (name, sec) in &launch.nodes {
            SenderId::new(name).map_err(|e| LaunchError::node(file, name, None, e.to_string()))?;
            let kind: NodeKind = sec
                .kind
                .parse()
                .map_err(|m: String| LaunchError::node(file, name, Some("kind"), m))?;
            let mut inputs = Vec::new();
            for (port, src) in &sec.inputs {
                let key = format!("inputs.{port}");
                let input_kind = MsgKind::from_port(port)
                    .filter(|k| kind.inputs().contains(k))
                    .ok_or_else(|| {
                        let ok: Vec<_> = kind.inputs().iter().map(|k| k.port()).collect();
                        LaunchError::node(
                            file,
                            name,
                            Some(&key),
                            format!(
                                "a {} node has no input port '{port}' (it accepts: {})",
                                kind.name(),
                                ok.join(", ")
                            ),
                        )
                    })?;
                let (src_node, src_port) = src.split_once('/').ok_or_else(|| {
                    LaunchError::node(
                        file,
                        name,
                        Some(&key),
                        format!("{src:?} is not of the form node/port"),
                    )
                })?;
                let src_sec = launch.nodes.get(src_node).ok_or_else(|| {
                    LaunchError::node(
                        file,
                        name,
                        Some(&key),
                        format!("dangling input: there is no node '{src_node}'"),
                    )
                })?;
                let src_kind: NodeKind = src_sec
                    .kind
                    .parse()
                    .map_err(|m: String| LaunchError::node(file, src_node, Some("kind"), m))?;
                let out_kind = MsgKind::from_port(src_port)
                    .filter(|k| src_kind.outputs().contains(k))
                    .ok_or_else(|| {
                        let ok: Vec<_> = src_kind.outputs().iter().map(|k| format!("{src_node}/{}", k.port())).collect();
                        LaunchError::node(
                            file,
                            name,
                            Some(&key),
                            format!(
                                "dangling input: {} node '{src_node}' has no output '{src_port}' (it has: {})",
                                src_kind.name(),
                                if ok.is_empty() { "none".to_string() } else { ok.join(", ") }
                            ),
                        )
                    })?;
                if out_kind != input_kind {
                    return Err(LaunchError::node(
                        file,
                        name,
                        Some(&key),
                        format!("type mismatch: input '{port}' takes {input_kind} messages but {src} carries {out_kind}"),
                    ));
                }
                inputs.push((input_kind, src_node.to_owned()));
            }
            for req in kind.required_inputs() {
                if !inputs.iter().any(|(k, _)| k == req) {
                    return Err(LaunchError::node(
                        file,
                        name,
                        Some(&format!("inputs.{}", req.port())),
                        format!("missing input: a {} node needs its '{}' input wired (e.g. {} = \"plant/state\")", kind.name(), req.port(), req.port()),
                    ));
                }
            }
            let config = kind
                .parse(&sec.config)
                .map_err(|e| config_error(file, name, &sec.config, e))?;
            nodes.push(PlannedNode {
                name: name.clone(),
                kind,
                inputs,
                config,
            });
        }
        // The damper's active controller must be a node that publishes commands.
        for n in &nodes {
            if let NodeConfig::Damper(d) = &n.config {
                if let Some(a) = &d.options.active {
                    let ok = nodes
                        .iter()
                        .any(|m| &m.name == a && m.kind.outputs().contains(&MsgKind::Command));
                    if !ok {
                        return Err(LaunchError::node(
                            file,
                            &n.name,
                            Some("config.active"),
                            format!("'{a}' is not a controller node of this file"),
                        ));
                    }
                }
            }
        }
        crate::command_maps::check_command_maps(file, &nodes)?;
        check_settle(file, &launch.run, &nodes)?;
        check_plane(file, &launch, &nodes)?;
        Ok(Self {
            file: file.to_owned(),
            resolved_toml,
            launch,
            nodes,
        })
    }

    /// The node named `name`.
    pub fn node(&self, name: &str) -> Option<&PlannedNode> {
        self.nodes.iter().find(|n| n.name == name)
    }

    /// Index of node `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// Ticks of the run.
    pub fn clock(&self) -> railcosim_runtime::RunClock {
        railcosim_runtime::RunClock::new(self.launch.run.dt, self.launch.run.duration)
    }

    /// Settling time [s]: the recorder's, else `run.settle_s`, else the track fade-in at
    /// the run speed (0 for a bump or no track).
    pub fn settle_s(&self) -> f64 {
        let rec = self.nodes.iter().find_map(|n| match &n.config {
            NodeConfig::Recorder(r) => r.settle_s,
            _ => None,
        });
        rec.or(self.launch.run.settle_s).unwrap_or_else(|| {
            let v = self.launch.run.speed_mps();
            let fade = self.nodes.iter().find_map(|n| match &n.config {
                NodeConfig::Track(
                    ProfileConfig::Eq19 { fade_in, .. }
                    | ProfileConfig::Random { fade_in, .. }
                    | ProfileConfig::Csv { fade_in, .. },
                ) => Some(*fade_in),
                _ => None,
            });
            match fade {
                Some(f) if v > 0.0 => f / v,
                _ => 0.0,
            }
        })
    }

    /// Whether this launcher runs the plan on the shared-memory plane when it starts every
    /// node itself (`local`): `data_plane = "shared-memory"`, or `"auto"` where the plane
    /// can carry the run.
    pub fn on_plane(&self, local: bool) -> bool {
        let r = &self.launch.run;
        match r.data_plane {
            DataPlane::Zenoh => false,
            DataPlane::SharedMemory => true,
            DataPlane::Auto => local && plane_obstacle(&self.launch, &self.nodes).is_none(),
        }
    }

    /// The rings of the shared-memory plane ([`railcosim_runtime::plane`]): one per output
    /// port some node reads (as a wired input, or as the pacing source of a node without
    /// inputs), its readers in the plan's node order (by name).
    pub fn plane_rings(&self) -> Vec<RingSpec> {
        let mut rings: Vec<RingSpec> = Vec::new();
        let mut read = |source: &str, kind: MsgKind, reader: &str| match rings
            .iter_mut()
            .find(|r| r.source == source && r.kind == kind)
        {
            Some(r) => r.readers.push(reader.to_owned()),
            None => rings.push(RingSpec {
                source: source.to_owned(),
                kind,
                readers: vec![reader.to_owned()],
            }),
        };
        for n in &self.nodes {
            for (kind, source) in &n.inputs {
                read(source, *kind, &n.name);
            }
            let paced = self.launch.run.mode == ClockMode::Lockstep;
            if let Some((source, kind)) = self.pace_source(&n.name).filter(|_| paced) {
                read(&source, kind, &n.name);
            }
        }
        rings
    }

    /// For a node without inputs (the track), the first consumer's output it is paced on
    /// (sinks have none) in lockstep, so that it cannot run unboundedly ahead.
    pub fn pace_source(&self, name: &str) -> Option<(String, MsgKind)> {
        let n = self.node(name)?;
        if !n.inputs.is_empty() {
            return None;
        }
        self.nodes
            .iter()
            .filter(|m| m.inputs.iter().any(|(_, s)| s == name))
            .find_map(|m| m.kind.outputs().first().map(|k| (m.name.clone(), *k)))
    }
}

/// Shortest tick a run may have [s]: 10 us. The ride-index analyses hold buffers of a few
/// seconds of samples (5-s Sperling blocks, 10-s PSD segments, the live window), so their
/// memory scales with 1/dt; at 10 us that is about 100 MB, the most a recorder may need.
pub const DT_MIN_S: f64 = 1e-5;
/// Longest tick [s]: 0.1 s (10 Hz, below which no carbody mode is resolved).
pub const DT_MAX_S: f64 = 0.1;
/// Longest simulated duration [s]: 7 days, beyond any endurance or controller-in-the-loop
/// test; memory does not grow with it, output does (see README).
pub const DURATION_MAX_S: f64 = 7.0 * 86_400.0;
/// Most ticks of a run: 2^32, so that tick numbers stay exact in every f64 time, MCAP
/// sequence numbers (u32) stay unique and tick x dt in nanoseconds fits a u64.
pub const TICKS_MAX: u64 = 1 << 32;

/// Checks that a run of `duration` [s] at tick `dt` [s] can be run; the error names the
/// key, both values and the limit.
///
/// ```
/// use railcosim_launch::plan::check_duration;
/// assert!(check_duration(1e-3, 3600.0).is_ok());
/// let (key, msg) = check_duration(1e-3, 1e7).unwrap_err();
/// assert_eq!(key, "duration");
/// assert!(msg.contains("1e7") || msg.contains("10000000"));
/// assert!(check_duration(1e-9, 1e9).unwrap_err().1.contains("0.00001"));
/// ```
pub fn check_duration(dt: f64, duration: f64) -> Result<(), (&'static str, String)> {
    if !(dt.is_finite() && (DT_MIN_S..=DT_MAX_S).contains(&dt)) {
        return Err((
            "dt",
            format!(
                "tick must be in [{DT_MIN_S:.5}, {DT_MAX_S}] s, got dt = {dt} s (duration = {duration} s)"
            ),
        ));
    }
    if !(duration.is_finite() && duration > 0.0 && duration <= DURATION_MAX_S) {
        return Err((
            "duration",
            format!(
                "must be in (0, {DURATION_MAX_S}] s (7 days), got duration = {duration} s (dt = {dt} s)"
            ),
        ));
    }
    let ticks = (duration / dt).round();
    if ticks < 1.0 {
        return Err((
            "duration",
            format!("duration = {duration} s is shorter than one tick of dt = {dt} s"),
        ));
    }
    if ticks > TICKS_MAX as f64 {
        return Err((
            "duration",
            format!(
                "duration = {duration} s at dt = {dt} s is {ticks:e} ticks, more than the limit of \
                 {TICKS_MAX} (2^32) ticks: at most {:.0} s at this dt",
                TICKS_MAX as f64 * dt
            ),
        ));
    }
    Ok(())
}

/// A settling time given in the file (the recorder's `settle_s`, else `run.settle_s`) must
/// leave part of the run to evaluate: with `settle_s >= duration` every statistic and ride
/// index would cover no sample, so the file is refused, naming both values. The default
/// settling time (the track fade-in at the run speed) is not checked here; a run shorter
/// than it gets its reason in the recorder's summary instead.
fn check_settle(file: &str, r: &RunSection, nodes: &[PlannedNode]) -> Result<(), LaunchError> {
    let rec = nodes.iter().find_map(|n| match &n.config {
        NodeConfig::Recorder(o) => o.settle_s.map(|s| (n.name.as_str(), s)),
        _ => None,
    });
    let (key, settle) = match (rec, r.settle_s) {
        (Some((name, s)), _) => (format!("nodes.{name}.config.settle_s"), s),
        (None, Some(s)) => ("run.settle_s".to_owned(), s),
        (None, None) => return Ok(()),
    };
    if settle >= r.duration {
        return Err(LaunchError {
            file: file.to_owned(),
            node: None,
            key: Some(key.clone()),
            message: format!(
                "{key} = {settle} s is not shorter than run.duration = {} s: the statistics and \
                 ride indices would cover no sample (shorten the settling time or lengthen the run)",
                r.duration
            ),
        });
    }
    Ok(())
}

/// Why the shared-memory plane cannot carry a run, if it cannot: it needs one writer per
/// consumed port kind (the damper reads the wired controller's ring, so a second command
/// publisher, a shadow controller or a foreign one named in `[access] controllers` for a
/// live swap, would not be heard). Lockstep and realtime runs both can use it.
fn plane_obstacle(launch: &LaunchFile, nodes: &[PlannedNode]) -> Option<String> {
    if !launch.access.controllers.is_empty() {
        return Some(format!(
            "the damper must hear the foreign controllers of [access] controllers ({}) on Zenoh",
            launch.access.controllers.join(", ")
        ));
    }
    let commands: Vec<&str> = nodes
        .iter()
        .filter(|n| n.kind.outputs().contains(&MsgKind::Command))
        .map(|n| n.name.as_str())
        .collect();
    (commands.len() > 1).then(|| {
        format!(
            "the shared-memory plane takes one command publisher, and {} publish commands (a \
             live swap between controllers needs \"zenoh\")",
            commands.join(", ")
        )
    })
}

/// `data_plane = "shared-memory"` is refused where the plane cannot carry the run.
fn check_plane(file: &str, launch: &LaunchFile, nodes: &[PlannedNode]) -> Result<(), LaunchError> {
    if launch.run.data_plane != DataPlane::SharedMemory {
        return Ok(());
    }
    match plane_obstacle(launch, nodes) {
        None => Ok(()),
        Some(message) => Err(LaunchError {
            file: file.to_owned(),
            node: None,
            key: Some("run.data_plane".into()),
            message: format!("\"shared-memory\": {message}"),
        }),
    }
}

fn check_run(file: &str, r: &RunSection) -> Result<(), LaunchError> {
    let bad = |key: &str, msg: String| LaunchError {
        file: file.to_owned(),
        node: None,
        key: Some(format!("run.{key}")),
        message: msg,
    };
    check_duration(r.dt, r.duration).map_err(|(key, msg)| bad(key, msg))?;
    if !(r.speed_kmh >= 0.0 && r.speed_kmh < 1000.0) {
        return Err(bad(
            "speed_kmh",
            format!("must be in [0, 1000) km/h, got {}", r.speed_kmh),
        ));
    }
    if r.watchdog_s.is_nan() || r.watchdog_s <= 0.0 {
        return Err(bad(
            "watchdog_s",
            format!("must be > 0 s, got {}", r.watchdog_s),
        ));
    }
    let lag = railcosim_runtime::schedule::SINK_LAG_S;
    if !(r.catch_up_s >= 0.0 && r.catch_up_s < lag) {
        return Err(bad(
            "catch_up_s",
            format!(
                "must be in [0, {lag}) s (below the recorder's lag), got {}",
                r.catch_up_s
            ),
        ));
    }
    if !railcosim_msgs::keys::valid_run_id(&r.name) {
        return Err(bad(
            "name",
            format!("{:?} may only hold [A-Za-z0-9_.-]", r.name),
        ));
    }
    Ok(())
}
